"""Figure 3: time-optimality, time_elapsed against the planned optimal duration."""

from __future__ import annotations

import random
import statistics
from typing import Any

from ..arm import open_arm
from ..testing import SafetyMonitor

__all__ = ("optimality",)


async def optimality(n: int, seed: int) -> dict[str, Any]:
    rng = random.Random(seed)
    ratios = []
    async with open_arm(camera=False) as arm:
        monitor = SafetyMonitor.attach(arm, record=False)
        for _ in range(n):
            target = (rng.uniform(0.0, 3.0), rng.uniform(0.0, 3.0))
            result = await arm.safe_move(*target)
            if result.planned_duration > 0.05:
                ratios.append(result.time_elapsed / result.planned_duration)
    return {
        "how": f"{n} random safe_move goals in [0, 3] rad (seed {seed}); time_elapsed / planned optimal "
               "duration, and the largest |measured - commanded| over every tick (SafetyMonitor)",
        "ratio_median": statistics.median(ratios), "ratio_max": max(ratios),
        "max_tracking_error_rad": monitor.max_tracking_error,
    }
