"""Figure 5: per-goal cost and memory."""

from __future__ import annotations

import time
from typing import Any

from ..arm import open_arm
from .host import rss_bytes

__all__ = ("per_goal",)


async def per_goal(short: int, soak: int) -> dict[str, Any]:
    async with open_arm(camera=False) as arm:
        for i in range(200):  # warm-up: caches, allocator
            await arm.safe_move(0.1 + 0.001 * (i % 2), 0.1)
        start = time.perf_counter()
        sim0 = arm.time
        for i in range(short):
            await arm.safe_move(0.1 + 0.001 * (i % 2), 0.1)
        wall = time.perf_counter() - start
        sim = arm.time - sim0
        before = rss_bytes()
        for i in range(soak):
            await arm.safe_move(0.1 + 0.001 * (i % 2), 0.1)
        growth = rss_bytes() - before
    return {
        "how": f"{short} short goals (0.001 rad) after 200 warm-up goals: wall µs per goal, including the "
               f"{sim / short * 1e3:.0f} ms of sim each needs; then RSS growth over {soak} more goals",
        "wall_us_per_goal": wall / short * 1e6, "sim_ms_per_goal": sim / short * 1e3,
        "rss_growth_mb": growth / 2**20, "goals_soaked": soak,
    }
