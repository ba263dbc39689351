"""Figure 2c: many subscribers on one arm, many arms in one event loop."""

from __future__ import annotations

import statistics
import time
from typing import Any

import anyio

from ..arm import open_arm
from .workload import WORKLOAD

__all__ = ("arms", "subscribers")


async def _subscribed(targets: list[tuple[float, ...]], camera: bool, frames: int, states: int) -> tuple[float, float]:
    async def drain(sub: Any) -> None:
        async with sub:
            async for _ in sub:
                pass

    async with open_arm(camera=camera) as arm:
        async with anyio.create_task_group() as tg:
            for _ in range(frames):
                tg.start_soon(drain, arm.frames())
            for _ in range(states):
                tg.start_soon(drain, arm.joint_states())
            # Untimed: the render workers' start (the first frame, and the second process that a
            # camera streaming 30 frames starts), so both sides measure the steady state.
            await arm.safe_move(*targets[-1])
            sim0, start = arm.time, time.perf_counter()
            for target in targets:
                await arm.safe_move(*target)
            wall = time.perf_counter() - start
            tg.cancel_scope.cancel()
        return arm.time - sim0, wall


def subscribers(reps: int, n: int, goals: int = len(WORKLOAD)) -> dict[str, Any]:
    out: dict[str, Any] = {"how": (
        f"fast mode, the 6-goal workload with {n} frame subscribers and {n} joint-state subscribers (each a task "
        "reading every item) against one frame subscriber (camera on, 640x480 at 30 Hz) or none (camera off), "
        "timed after one untimed goal (the render workers' start); "
        f"{reps} alternating repetitions, medians")}
    for label, camera, frames in (("camera_on", True, n), ("camera_off", False, 0)):
        base = 1 if camera else 0
        none, many = [], []
        work = WORKLOAD[:goals]
        if goals == len(WORKLOAD):
            anyio.run(_subscribed, WORKLOAD[:1], camera, base, 0)  # warm-up
        for _ in range(reps):
            sim, wall = anyio.run(_subscribed, work, camera, base, 0)
            none.append(sim / wall)
            sim, wall = anyio.run(_subscribed, work, camera, frames, n)
            many.append(sim / wall)
        a, b = statistics.median(none), statistics.median(many)
        out[label] = {"rtf": a, "rtf_subscribed": b, "ratio": b / a}
    return out


async def _arms(k: int, targets: list[tuple[float, ...]]) -> tuple[float, float]:
    sims: list[float] = []

    async def one() -> None:
        async with open_arm(camera=False) as arm:
            for target in targets:
                await arm.safe_move(*target)
            sims.append(arm.time)

    start = time.perf_counter()
    async with anyio.create_task_group() as tg:
        for _ in range(k):
            tg.start_soon(one)
    return sum(sims) / k, time.perf_counter() - start


def arms(reps: int, rounds: int) -> dict[str, Any]:
    targets = WORKLOAD * rounds
    out: dict[str, Any] = {"how": (
        f"k fast arms in one event loop (each its own open_arm, camera off, {len(targets)} goals each): the RTF of "
        f"each arm against 1/k of a single arm's RTF in the same run; {reps} alternating repetitions, medians")}
    anyio.run(_arms, 1, WORKLOAD[:1])
    runs: dict[int, list[float]] = {1: [], 2: [], 8: []}
    for _ in range(reps):
        for k, rtfs in runs.items():
            sim, wall = anyio.run(_arms, k, targets)
            rtfs.append(sim / wall)
    single = statistics.median(runs[1])
    out["one_rtf"] = single
    for k in (2, 8):
        rtf = statistics.median(runs[k])
        out[f"{k}_arms"] = {"rtf_each": rtf, "ratio": rtf / (single / k)}
    return out
