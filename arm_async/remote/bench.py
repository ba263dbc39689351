"""The remote figures of ``arm-async bench``: a realtime arm served over loopback, clients in other processes.

``remote_figures(quick)`` returns the figure dict (as the other figures of ``arm_async.bench``):

* goal round trip: ``start_move`` sent to accepted, p50/p99, from a client process;
* feedback latency: the server's Zenoh timestamp at publication to the sample's handling on the
  client's event loop, p50/p99;
* joint states at 50 Hz to 10 remote subscribers (10 sessions in one process): delivered, dropped;
* 640x480 frames at 30 Hz to 2 remote subscribers: rate delivered, latency p99;
* the served arm's realtime lateness: with no client, with the 10 joint-state subscribers and the goal
  client, and with the 2 frame subscribers as well (the camera then renders, in its worker process);
  beside it, in the same run, a bare event-loop sleep loop at the same 5 ms cadence;
* local acceptance: ``start_move`` to EXECUTING on the served arm, in this process, in wall ticks.

Each client role runs as ``python -m arm_async.remote.bench --role ROLE --connect EP --seconds S`` and
prints its figures as JSON.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from typing import Any

import anyio
import numpy as np

__all__ = ("remote_figures",)


def _pct(values: list[float], q: float) -> float | None:
    return float(np.percentile(values, q)) if values else None


def _ms(values: list[float], q: float) -> float | None:
    """Percentile ``q`` of ``values`` [s] in milliseconds; None without any value."""
    p = _pct(values, q)
    return None if p is None else p * 1e3


async def _subscribers(ep: str, key: str, n: int, seconds: float, decode: Any) -> list[dict[str, Any]]:
    """``n`` sessions subscribed to ``key`` through the client's bridge; per session: count, stamps, latency."""
    from . import _zenoh

    zenoh: Any = __import__("zenoh")
    bridge = _zenoh.LoopHandoff()
    sessions = [zenoh.open(_zenoh.session_config("client", connect=[ep])) for _ in range(n)]
    records: list[dict[str, Any]] = [{"stamps": [], "latency": []} for _ in range(n)]

    def handler(rec: dict[str, Any]) -> Any:
        def on(sample: Any) -> None:
            item = decode(sample.payload.to_bytes())
            rec["latency"].append(time.time() - sample.timestamp.get_time().timestamp())
            rec["stamps"].append(item.stamp)
        return bridge.handler(on)

    subs = [s.declare_subscriber(key, handler(r)) for s, r in zip(sessions, records, strict=True)]
    await anyio.sleep(seconds)
    for sub in subs:
        sub.undeclare()
    for s in sessions:
        _zenoh.close_session(s)
    return records


async def _role_states(ep: str, seconds: float) -> dict[str, Any]:
    from . import wire

    records = await _subscribers(ep, "simple_arm/joint_states", 10, seconds, wire.decode_joint_state)
    drops = 0
    for r in records:
        steps = np.round(np.diff(r["stamps"]) / 0.02) if len(r["stamps"]) > 1 else np.zeros(0)
        drops += int(np.sum(np.maximum(steps - 1, 0)))
    latency = [x for r in records for x in r["latency"]]
    return {"subscribers": len(records), "received": [len(r["stamps"]) for r in records], "dropped": drops,
            "latency_p50_ms": _ms(latency, 50), "latency_p99_ms": _ms(latency, 99)}


async def _role_frames(ep: str, seconds: float) -> dict[str, Any]:
    from . import wire

    records = await _subscribers(ep, "simple_arm/rgb_camera/image_raw", 2, seconds, wire.decode_frame)
    rates = []
    for r in records:
        s = r["stamps"][1:]  # the first may be a partial period
        rates.append((len(s) - 1) / (s[-1] - s[0]) if len(s) > 2 else 0.0)
    latency = [x for r in records[:] for x in r["latency"][1:]]
    return {"subscribers": len(records), "received": [len(r["stamps"]) for r in records],
            "rate_hz": rates, "latency_p50_ms": _ms(latency, 50), "latency_p99_ms": _ms(latency, 99)}


async def _role_goals(ep: str, seconds: float) -> dict[str, Any]:
    from . import wire
    from .client import connect

    zenoh: Any = __import__("zenoh")
    rtt: list[float] = []
    feedback: list[float] = []
    async with connect(ep) as arm:
        from . import _zenoh

        bridge = _zenoh.LoopHandoff()

        def on(sample: Any) -> None:
            wire.decode_feedback(sample.payload.to_bytes())
            feedback.append(time.time() - sample.timestamp.get_time().timestamp())

        sub = arm._session.declare_subscriber(arm._keys.feedback, bridge.handler(on))
        end = time.perf_counter() + seconds
        k = 0
        while time.perf_counter() < end:
            target = (0.3 + 0.2 * (k % 2), 0.3)
            k += 1
            t = time.perf_counter()
            handle = await arm.start_move(*target)  # preempts the one before
            rtt.append(time.perf_counter() - t)
            await arm.sleep(0.1)
        await handle.wait()
        sub.undeclare()
        del zenoh
    return {"goals": len(rtt), "rtt_p50_ms": _ms(rtt, 50), "rtt_p99_ms": _ms(rtt, 99),
            "feedback": len(feedback), "feedback_p50_ms": _ms(feedback, 50),
            "feedback_p99_ms": _ms(feedback, 99)}


async def _role_sleeper(ep: str, seconds: float) -> dict[str, Any]:
    """The bare event-loop sleep loop at the served arm's 5 ms cadence, in a process of its own
    beside the served phase (``ep`` unused): after the same 1.5 s of client start-up, ``seconds``
    of it, so it meets the same load at the same time."""
    from ..bench.fig_realtime import timer_baseline

    await anyio.sleep(1.5)
    return await timer_baseline(seconds, 0.005)


def _spawn(role: str, ep: str, seconds: float) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "arm_async.remote.bench", "--role", role, "--connect", ep,
                             "--seconds", str(seconds)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


async def _collect(proc: subprocess.Popen[str]) -> dict[str, Any]:
    out, err = await anyio.to_thread.run_sync(proc.communicate)  # once per client process
    if proc.returncode != 0:
        raise RuntimeError(f"bench client failed: {err.strip()[-400:]}")
    return json.loads(out)  # type: ignore[no-any-return]


def _lateness(arm: Any, since: int) -> dict[str, float]:
    late = arm.lateness(since) * 1e3
    return {"p50_ms": float(np.percentile(late, 50)), "p99_ms": float(np.percentile(late, 99)),
            "max_ms": float(late.max())}


async def _local_accept(arm: Any, n: int) -> dict[str, float]:
    """``start_move`` -> EXECUTING on ``arm`` (realtime), at wall instants spread over the batches:
    p50/p99/max in control ticks of wall time."""
    import random

    rng = random.Random(9)
    waits = []
    for k in range(n):
        await anyio.sleep(rng.uniform(0.0, 0.02))
        t = time.perf_counter()
        handle = await arm.start_move(0.3 + 0.001 * (k % 2), 0.3)
        waits.append((time.perf_counter() - t) / arm.dt)
        handle.cancel()
    await handle.wait()
    return {"p50_ticks": float(np.percentile(waits, 50)), "p99_ticks": float(np.percentile(waits, 99)),
            "max_ticks": float(max(waits))}


async def _bench(seconds: float, camera: bool) -> dict[str, Any]:
    import socket

    from ..arm import open_arm
    from ..bench.fig_realtime import timer_baseline
    from .server import serve

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        ep = f"tcp/127.0.0.1:{s.getsockname()[1]}"
    out: dict[str, Any] = {"bare_sleep_lateness": await timer_baseline(seconds, 0.005)}
    async with open_arm(realtime=True, camera=camera) as arm, serve(arm, listen=ep):
        mark = arm.lateness_mark()
        await arm.sleep(seconds)
        out["lateness_no_clients"] = _lateness(arm, mark)
        out["local_accept"] = await _local_accept(arm, 50 if seconds < 5 else 300)
        states, goals = _spawn("states", ep, seconds + 1.5), _spawn("goals", ep, seconds)
        sleeper = _spawn("sleeper", ep, seconds)
        await arm.sleep(1.5)  # the clients' start-up (imports, sessions) is not measured
        mark = arm.lateness_mark()
        await arm.sleep(seconds)
        out["lateness_states_and_goals"] = _lateness(arm, mark)
        out["joint_states"], out["goals"] = await _collect(states), await _collect(goals)
        out["bare_sleep_lateness_beside"] = await _collect(sleeper)
        if camera:
            frames, states = _spawn("frames", ep, seconds + 1.5), _spawn("states", ep, seconds + 1.5)
            await arm.sleep(1.5)
            mark = arm.lateness_mark()
            await arm.sleep(seconds)
            out["lateness_with_frames"] = _lateness(arm, mark)
            out["frames"], out["joint_states_with_frames"] = await _collect(frames), await _collect(states)
    return out


def remote_figures(quick: bool = False, camera: bool = True) -> dict[str, Any]:
    """The remote figures (see the module docstring); ``quick`` for a smoke run."""
    seconds = 1.0 if quick else 10.0
    figures = anyio.run(_bench, seconds, camera)
    figures["how"] = (
        f"a realtime simple_arm served over TCP loopback in this process, {seconds:g} s per phase; clients in other "
        "processes: 10 joint-state subscriber sessions in one, a goal client (start_move sent -> accepted, a new "
        "goal every 0.1 s of sim time, and every feedback sample), and with the camera 2 frame subscriber sessions "
        "(640x480 "
        "RGB8 at 30 Hz); latencies from the server's Zenoh timestamp at publication to the handling on the client's "
        "event loop; lateness of the served arm's stepping task (how late each batch starts) with no client, "
        "with the joint-state subscribers and the goal client, and with the frame subscribers as well (the camera "
        "then renders, in its worker process); beside them, first in the same run, a bare event-loop sleep loop "
        "at the same 5 ms cadence, and again in a process of its own during the subscribers-and-goals phase "
        "(the same load at the same time: the 0.5 ms goal compares with this one); local acceptance = "
        "start_move -> EXECUTING on the served arm in its own "
        "process, at random wall instants, in control ticks of wall time")
    return figures


def rows(figure: dict[str, Any]) -> list[tuple[str, Any, str]]:
    """(name, value, goal) rows of the bench table."""
    out: list[tuple[str, Any, str]] = []
    g, js = figure["goals"], figure["joint_states"]
    out += [("goal round trip p50 [ms]", g["rtt_p50_ms"], "goal <= 2"),
            ("goal round trip p99 [ms]", g["rtt_p99_ms"], "goal <= 4"),
            ("feedback latency p50 [ms]", g["feedback_p50_ms"], ""),
            ("feedback latency p99 [ms]", g["feedback_p99_ms"], ""),
            ("joint states to 10 subs: received", sum(js["received"]), ""),
            ("joint states to 10 subs: dropped", js["dropped"], "goal 0"),
            ("joint states latency p99 [ms]", js["latency_p99_ms"], "")]
    if "frames" in figure:
        f = figure["frames"]
        out += [("frames to 2 subs: rate [Hz]", min(f["rate_hz"]), "goal 30"),
                ("frames latency p99 [ms]", f["latency_p99_ms"], "")]
    if "local_accept" in figure:
        la = figure["local_accept"]
        out += [("local start_move -> EXECUTING p99 [ticks]", la["p99_ticks"], "goal <= 1"),
                ("local start_move -> EXECUTING max [ticks]", la["max_ticks"], "")]
    bare = figure.get("bare_sleep_lateness")
    if bare is not None:
        out += [("bare sleep loop lateness p99 [ms]", bare["p99_ms"], "")]
    beside = figure.get("bare_sleep_lateness_beside")
    for key, label in (("lateness_no_clients", "no client"), ("lateness_states_and_goals", "10 subs + goals"),
                       ("lateness_with_frames", "+ 2 frame subs")):
        if key in figure:
            out += [(f"served lateness p99, {label} [ms]", figure[key]["p99_ms"], "")]
            if key == "lateness_states_and_goals" and beside is not None:
                out += [("  bare sleep loop beside it, p99 [ms]", beside["p99_ms"], ""),
                        ("  minus the bare loop beside it [ms]", figure[key]["p99_ms"] - beside["p99_ms"],
                         "goal <= 0.5")]
            elif bare is not None:
                out += [("  minus bare sleep p99 [ms]", figure[key]["p99_ms"] - bare["p99_ms"], "")]
    return out


def main(argv: list[str] | None = None) -> int:
    """``python -m arm_async.remote.bench [--quick] [--no-camera] [--json FILE]``: figure 9 alone (the
    whole bench is ``arm-async bench``); with ``--role``, one client of it."""
    parser = argparse.ArgumentParser(prog="python -m arm_async.remote.bench", description=main.__doc__)
    parser.add_argument("--quick", action="store_true", help="1 s per phase instead of 10")
    parser.add_argument("--no-camera", action="store_true", help="skip the frame subscribers")
    parser.add_argument("--json", metavar="FILE", help="also write the figure as JSON")
    parser.add_argument("--role", choices=("states", "frames", "goals", "sleeper"), help=argparse.SUPPRESS)
    parser.add_argument("--connect", help=argparse.SUPPRESS)
    parser.add_argument("--seconds", type=float, default=5.0, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.role:
        runner = {"states": _role_states, "frames": _role_frames, "goals": _role_goals,
                  "sleeper": _role_sleeper}[args.role]
        print(json.dumps(anyio.run(runner, args.connect, args.seconds)))
        return 0
    figure = remote_figures(quick=args.quick, camera=not args.no_camera)
    for name, value, goal in rows(figure):
        text = f"{value:.4g}" if isinstance(value, float) else str(value)
        print(f"  {name:<44} {text:>10}  {goal}")
    print(f"How: {figure['how']}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(figure, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
