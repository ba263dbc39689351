"""The benchmark's figure 9: what the live view and the recording cost the arm.

``live_view_cost(quick)`` returns the figure (the dict ``arm-async bench`` prints and writes to JSON).
Each case opens a fresh realtime arm that keeps moving (safe_move back and forth) for the same
sim time, and reports the stepping task's realtime lateness (``Arm.statistics()``). "A connected
client" is another process (``python -m arm_async.viz.wsclient``) subscribed to every channel, as
the Foxglove app would be; it is started before the arm and connects as soon as the view is up.
A second part runs fast mode, where the view's work shows as a lower real-time factor.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from typing import Any

import anyio

from ..arm import open_arm
from ..camera import CameraConfig

__all__ = ("live_view_cost",)

_MOVES = [(0.2, 0.3), (1.4, 1.2)]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


async def _drain(arm: Any) -> None:
    async with arm.frames() as frames:
        async for _ in frames:
            pass


async def _moving(arm: Any, seconds: float) -> None:
    with arm.move_on_after(seconds):
        k = 0
        while True:
            await arm.safe_move(*_MOVES[k % 2])
            k += 1


async def _case(seconds: float, camera: bool, view: str | None, image: str = "raw", port: int = 0,
                path: str | None = None) -> dict[str, Any]:
    from .live import foxglove
    from .recorder import record
    from .video_writer import video

    async with open_arm(realtime=True, camera=CameraConfig() if camera else False,
                        params={"max_joint_1_angle": 1.57, "max_joint_2_angle": 1.57}) as arm:
        async with anyio.create_task_group() as tg:
            if camera:
                tg.start_soon(_drain, arm)  # the camera renders at 30 Hz in every case
            start = time.perf_counter()
            if view == "live":
                async with foxglove(arm, port=port, image=image):
                    await _moving(arm, seconds)
            elif view == "record":
                assert path is not None
                async with record(arm, path, image=image):
                    await _moving(arm, seconds)
            elif view == "video":
                assert path is not None
                async with video(arm, path):
                    await _moving(arm, seconds)
            else:
                await _moving(arm, seconds)
            wall = time.perf_counter() - start
            tg.cancel_scope.cancel()
        s = arm.statistics()
    return {"rtf": seconds / wall, "lateness_p50_ms": s.lateness_p50 * 1e3, "lateness_p99_ms": s.lateness_p99 * 1e3,
            "lateness_max_ms": s.lateness_max * 1e3, "frames_rendered": s.frames_rendered}


def _with_client(seconds: float, camera: bool, image: str) -> dict[str, Any]:
    port = _free_port()
    client = subprocess.Popen(
        [sys.executable, "-m", "arm_async.viz.wsclient", f"ws://127.0.0.1:{port}", "--seconds", str(seconds + 2),
         "--wait", "30"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert client.stdout is not None and client.stderr is not None
        ready = client.stdout.readline()  # its imports done before the arm starts: only its work overlaps
        if '"ready"' not in ready:
            raise RuntimeError(f"the bench's WebSocket client did not start: {ready!r} {client.stderr.read()!r}")
        out = anyio.run(_case, seconds, camera, "live", image, port)
        rest, _ = client.communicate(timeout=60)
        stdout = ready + rest
    finally:
        if client.poll() is None:
            client.kill()
            client.wait()
    lines = [json.loads(line) for line in stdout.splitlines() if line.startswith("{")]
    done: dict[str, Any] = next((x for x in lines if x.get("event") == "done"), {"messages": {}, "bytes": {}})
    images = {t: n for t, n in done["messages"].items() if "image_raw" in t}
    out["client_messages"] = sum(done["messages"].values())
    out["client_images"] = sum(images.values())
    out["client_mb"] = sum(done["bytes"].values()) / 1e6
    return out


async def _fast(camera: bool, path: str | None, image: str = "raw") -> float:
    from .recorder import record

    async with open_arm(camera=CameraConfig() if camera else False) as arm:
        async with anyio.create_task_group() as tg:
            if camera:
                tg.start_soon(_drain, arm)
            start = time.perf_counter()
            if path is not None:
                async with record(arm, path, image=image):
                    for target in _MOVES * 4:
                        await arm.safe_move(*target)
            else:
                for target in _MOVES * 4:
                    await arm.safe_move(*target)
            wall = time.perf_counter() - start
            tg.cancel_scope.cancel()
        return arm.time / wall


def _median(runs: list[dict[str, Any]]) -> dict[str, Any]:
    return {k: statistics.median(r[k] for r in runs) for k in runs[0]}


def live_view_cost(quick: bool = False, camera: bool = True) -> dict[str, Any]:
    """Lateness of the stepping task with and without the live view and a connected client, and the
    fast-mode cost of a recording. ``quick``: short runs (rough figures)."""
    seconds, reps = (1.0, 1) if quick else (6.0, 3)
    out: dict[str, Any] = {"how": (
        f"realtime arm moving back and forth for {seconds:g} s of sim time per run, a fresh arm each, {reps} "
        "alternating repetitions of every case, medians; lateness of the stepping task's batches behind the wall "
        "clock (Arm.statistics); 'client' = another process (python -m arm_async.viz.wsclient) subscribed to every "
        "channel; camera cases render 640x480 at 30 Hz for a frame reader in every case, so only the view's work "
        "differs; fast: real-time factor of 8 safe_moves with and without recording")}
    tmp = tempfile.mkdtemp(prefix="arm_async_bench_")

    def mcap(image: str) -> str:
        return os.path.join(tmp, f"bench_{image}.mcap")

    plan: dict[str, Callable[[], dict[str, Any]]] = {
        "camera_off: no view": lambda: anyio.run(_case, seconds, False, None),
        "camera_off: view + client": lambda: _with_client(seconds, False, "raw"),
    }
    if camera and not quick:
        plan["camera_on: no view"] = lambda: anyio.run(_case, seconds, True, None)
        plan["camera_on: view, no client"] = lambda: anyio.run(_case, seconds, True, "live")
        plan["camera_on: view + client, raw"] = lambda: _with_client(seconds, True, "raw")
    if camera:
        for image in ("raw",) if quick else ("raw", "jpeg"):
            if image == "jpeg":
                plan["camera_on: view + client, jpeg"] = lambda: _with_client(seconds, True, "jpeg")

            def record(image: str = image) -> dict[str, Any]:
                return {**anyio.run(_case, seconds, True, "record", image, 0, mcap(image)),
                        "file_mb": os.path.getsize(mcap(image)) / 1e6}

            plan[f"camera_on: record, {image}"] = record
        if not quick:
            mp4 = os.path.join(tmp, "bench.mp4")
            plan["camera_on: video"] = lambda: {**anyio.run(_case, seconds, True, "video", "raw", 0, mp4),
                                                "file_mb": os.path.getsize(mp4) / 1e6}
    runs: dict[str, list[dict[str, Any]]] = {name: [] for name in plan}
    try:
        for _ in range(reps):
            for name, case in plan.items():
                runs[name].append(case())
        out["realtime"] = {name: _median(r) for name, r in runs.items()}
        fast: dict[str, Any] = {}
        for cam in (False, True) if camera and not quick else (False,):
            label = "camera_on" if cam else "camera_off"
            fast[f"{label}: no recording"] = statistics.median(anyio.run(_fast, cam, None) for _ in range(reps))
            fast[f"{label}: recording"] = statistics.median(
                anyio.run(_fast, cam, os.path.join(tmp, f"fast_{label}.mcap")) for _ in range(reps))
        out["fast_rtf"] = fast
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out


if __name__ == "__main__":  # pragma: no cover
    print(json.dumps(live_view_cost(quick="--quick" in sys.argv), indent=2))
