"""Figure 2b: the camera's render worker as a child process (the default) or as a thread
(``ThreadRenderer``, which exists for this figure only)."""

from __future__ import annotations

import statistics
from typing import Any

import anyio

from ..arm import open_arm
from ..camera import CameraConfig
from .fig_overhead import bare_loop, ours
from .fig_realtime import timer_baseline
from .render_thread import ThreadRenderer
from .workload import WORKLOAD, drain_frames

__all__ = ("camera_designs",)


async def _render_load(seconds: float) -> dict[str, float]:
    """Realtime, 640x480 at 30 Hz drained by a subscriber while the arm moves back and forth;
    the stepping task's lateness, then a bare sleep loop's right after (same run)."""
    async with open_arm(realtime=True) as arm:
        async with anyio.create_task_group() as tg:
            tg.start_soon(drain_frames, arm)

            async def mover() -> None:
                while True:
                    await arm.safe_move(1.57, 1.57)
                    await arm.safe_move(0.2, 0.3)

            tg.start_soon(mover)
            await arm.sleep(seconds)
            tg.cancel_scope.cancel()
        s = arm.statistics()
    bare = await timer_baseline(seconds / 2, 0.005)
    return {"lateness_p99_ms": s.lateness_p99 * 1e3, "bare_p99_ms": bare["p99_ms"],
            "minus_bare_p99_ms": s.lateness_p99 * 1e3 - bare["p99_ms"], "frames": s.frames_rendered,
            "late": s.frames_late, "skipped": s.frames_skipped}


def camera_designs(seconds: float, reps: int, goals: int = len(WORKLOAD)) -> dict[str, Any]:
    from .._core import camera_feed
    from .._core.render import make_renderer

    out: dict[str, Any] = {"how": (
        f"the render worker as a child process (the default) and as a thread: realtime for {seconds:g} s with "
        "640x480 frames at 30 Hz drained while the arm moves (lateness p99, and a bare sleep loop's p99 right "
        f"after), and the fast-mode camera-on RTF against the bare loop that renders serially ({reps} "
        "alternating repetitions of the 6-goal workload, medians)")}
    chosen = camera_feed.RENDERER
    try:
        for kind, worker in (("process", make_renderer), ("thread", ThreadRenderer)):
            camera_feed.RENDERER = worker
            figures = anyio.run(_render_load, seconds)
            bare, asynced = [], []
            for _ in range(reps):
                sim, wall = bare_loop(WORKLOAD[:goals], CameraConfig())
                bare.append(sim / wall)
                sim, wall = anyio.run(ours, WORKLOAD[:goals], CameraConfig())
                asynced.append(sim / wall)
            figures["fast_ratio"] = statistics.median(asynced) / statistics.median(bare)
            out[kind] = figures
    finally:
        camera_feed.RENDERER = chosen
    return out
