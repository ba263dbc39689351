"""Figure 2d: what the safety oracle (``SafetyMonitor``) and fast mode's clock rule cost per tick."""

from __future__ import annotations

import statistics
import time
from typing import Any

import anyio

from ..arm import open_arm
from ..testing import SafetyMonitor
from .workload import WORKLOAD

__all__ = ("oracle_and_clock",)


async def _monitored(targets: list[tuple[float, ...]], monitor: bool) -> tuple[int, float]:
    async with open_arm(camera=False) as arm:
        if monitor:
            SafetyMonitor.attach(arm, record=False)
        start = time.perf_counter()
        for target in targets:
            await arm.safe_move(*target)
        return round(arm.time / arm.dt), time.perf_counter() - start


async def _settles(n: int, forced: bool) -> float:
    from .._core.settle import conductor, settle

    async with anyio.create_task_group() as tg:
        for _ in range(10):  # ten tasks blocked on something: what a program usually has
            tg.start_soon(anyio.sleep_forever)
        await anyio.wait_all_tasks_blocked()
        c = conductor()
        c.join()
        start = time.perf_counter()
        for _ in range(n):
            await (settle() if forced else c.settle())
        took = (time.perf_counter() - start) / n * 1e6
        c.leave()
        tg.cancel_scope.cancel()
    return took


def oracle_and_clock(reps: int) -> dict[str, Any]:
    targets = WORKLOAD * 2
    out: dict[str, Any] = {"how": (
        "the SafetyMonitor's cost per control tick: the 12-goal workload with and without it attached "
        f"(wall difference / ticks, {reps} alternating repetitions, medians); the clock rule's cost per tick "
        "boundary: one settle (every other task blocked) when a task was woken (a yield, then the check) and when "
        "none was (no yield), with ten idle tasks, on each backend")}
    with_m, without = [], []
    anyio.run(_monitored, targets[:1], True)
    for _ in range(reps):
        ticks, wall = anyio.run(_monitored, targets, False)
        without.append(wall)
        ticks, wall = anyio.run(_monitored, targets, True)
        with_m.append(wall)
    out["oracle_us_per_tick"] = (statistics.median(with_m) - statistics.median(without)) / ticks * 1e6
    out["tick_us_without"] = statistics.median(without) / ticks * 1e6
    for backend in ("asyncio", "trio"):
        out[f"settle_{backend}_woken_us"] = anyio.run(_settles, 2000, True, backend=backend)
        out[f"settle_{backend}_idle_us"] = anyio.run(_settles, 2000, False, backend=backend)
    return out
