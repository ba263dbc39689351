"""Figure 8: planning cost, the trajectories package alone, from Python."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from typing import Any

__all__ = ("planning_cost",)


def planning_cost(n: int) -> dict[str, Any]:
    """Wall µs of the trajectories package's calls, from Python, for 2, 6 and 7 joints."""
    out: dict[str, Any] = {"how": (
        "trajectories from Python, medians of 5 runs, for 2, 6 and 7 joints: Stepper.advance over a plan "
        f"(µs per tick, {n} ticks in batches of 20, as the stepping task does); a tick that retargets (follow "
        "to a new target + step), to rest with the safe-zone check and passing through at a velocity (the "
        "command stream); one plan_move from a moving state")}
    for dofs in (2, 6, 7):
        out[f"{dofs}_joints"] = _planning(n, dofs)
    out.update(out["2_joints"])  # the 2-joint figures keep their old keys
    return out


def _planning(n: int, dofs: int) -> dict[str, float]:
    from trajectories import JointLimits, SafeZone, State, Stepper, plan_move

    limits = JointLimits.uniform(dofs, 1.0, 2.0, 10.0)
    zone = SafeZone((0.0,) * dofs, (3.0,) * dofs)
    zeros = (0.0,) * dofs

    def per_call(fn: Callable[[int], object], count: int, setup: Callable[[], object] = lambda: None) -> float:
        samples = []
        for _ in range(5):
            setup()
            start = time.perf_counter()
            for k in range(count):
                fn(k)
            samples.append((time.perf_counter() - start) / count * 1e6)
        return statistics.median(samples)

    fresh: list[Stepper] = []

    def long_move() -> None:  # a plan that lasts longer than n ticks, from rest
        fresh[:] = [Stepper(limits, 0.001, zeros)]
        fresh[0].move_to((n / 1000 + 2.0,) + (1.0,) * (dofs - 1))

    step_us = per_call(lambda k: fresh[0].advance(20), n // 20, long_move) / 20
    follower = Stepper(limits, 0.001, zeros)
    follow_us = per_call(lambda k: (follower.follow((1.0 + 1e-4 * k,) + (1.0,) * (dofs - 1), zone=zone),
                                    follower.step()), n // 10)
    passer = Stepper(limits, 0.001, zeros)
    pass_us = per_call(lambda k: (passer.follow((1e-3 * k,) * dofs, (0.5,) * dofs), passer.step()), n // 10)
    moving = State((1.0, 0.5) + (0.5,) * (dofs - 2), (0.8, -0.3) + (0.1,) * (dofs - 2),
                   (0.5, 0.2) + (0.0,) * (dofs - 2))
    plan_us = per_call(lambda k: plan_move(moving, (2.0 + 1e-4 * k, 0.1) + (0.5,) * (dofs - 2), limits, zone), n // 10)
    return {"step_us": step_us, "retarget_tick_us": follow_us, "stream_tick_us": pass_us, "plan_us": plan_us}
