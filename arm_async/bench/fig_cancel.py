"""Figure 4: cancel latency, from ``cancel()`` to the first braking setpoint and to rest."""

from __future__ import annotations

import statistics
from typing import Any

import numpy as np

from ..arm import open_arm
from ..goals import GoalStatus
from ..testing import SafetyMonitor

__all__ = ("cancel_latency",)


async def cancel_latency(n: int) -> dict[str, Any]:
    from ..events import Cause

    latencies, brake_ratios, stop_times = [], [], []
    async with open_arm(camera=False) as arm:
        monitor = SafetyMonitor.attach(arm)  # records every tick's reference and every plan
        for i in range(n):
            target = (3.0, 3.0) if i % 2 == 0 else (0.0, 0.0)
            handle = await arm.start_move(*target)
            await arm.sleep(1.2)  # at full speed (1 rad/s) by now
            monitor.plans.clear()
            monitor.commanded.clear()
            tick = round(arm.time / arm.dt)
            handle.cancel()
            canceled_time = arm.time
            result = await handle.wait()
            assert result.status is GoalStatus.CANCELED
            brake = next(e for e in monitor.plans if e.cause is Cause.BRAKE)
            latencies.append(brake.tick + 1 - tick)  # its first setpoint is the next tick's
            ref = np.array(monitor.commanded)
            speed = np.abs(ref[:, 3:5]).max(axis=1)  # commanded |velocity| per tick
            v = float(speed[0])
            stopped = float(ref[np.flatnonzero(speed <= 1e-9)[0], 0]) - canceled_time
            accel, jerk = arm.params["max_acceleration"], arm.params["max_jerk"]
            assert isinstance(accel, float) and isinstance(jerk, float)  # simple_arm's: one value for both joints
            optimum = v / accel + accel / jerk
            brake_ratios.append(stopped / optimum)
            stop_times.append(arm.time - canceled_time)
    return {
        "how": f"{n} goals canceled at full speed: control ticks from cancel() to the first braking setpoint, "
               "and the time the commanded velocity takes to reach 0 against the optimum v/a + a/j "
               "(both from the safety monitor's record of every tick)",
        "ticks_to_brake_max": max(latencies), "ticks_to_brake_median": statistics.median(latencies),
        "brake_over_optimum_max": max(brake_ratios), "canceled_after_s_median": statistics.median(stop_times),
    }
