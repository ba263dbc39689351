"""Figure 6: the same move the lesson's way (``lesson_servo``) and ours, measured side by side."""

from __future__ import annotations

from typing import Any

import anyio
import numpy as np

from ..arm import open_arm
from ..testing import SafetyMonitor
from .lesson_servo import lesson_at_goal, lesson_motion

__all__ = ("lesson_vs_ours",)


def _motion_figures(qs: np.ndarray, dt: float, target: np.ndarray, reached: float | None,
                    efforts: np.ndarray) -> dict[str, Any]:
    """``qs``: measured positions from t = 0, one row per tick; ``efforts``: applied joint efforts."""
    vel = np.diff(qs, axis=0) / dt
    acc = np.diff(vel, axis=0) / dt
    jerk = np.diff(acc, axis=0) / dt
    travel = np.sign(target - qs[0])
    overshoot = float(np.max((qs - target) * travel, initial=0.0))
    return {
        "time_to_goal_s": reached, "at_goal_0_05_s": lesson_at_goal(qs, dt, tuple(target)),
        "peak_jerk_rad_s3": float(np.abs(jerk).max()),
        "overshoot_rad": max(overshoot, 0.0), "peak_velocity_rad_s": float(np.abs(vel).max()),
        "final_error_rad": float(np.abs(qs[-1] - target).max()), "peak_effort_nm": float(np.abs(efforts).max()),
    }


def _lesson_way(target: tuple[float, float], horizon: float) -> dict[str, Any]:
    dt, qs, efforts = lesson_motion(target, horizon)
    return _motion_figures(qs, dt, np.asarray(target), lesson_at_goal(qs, dt, target), efforts)


async def _our_way(target: tuple[float, float], horizon: float) -> dict[str, Any]:
    async with open_arm(camera=False) as arm:
        monitor = SafetyMonitor.attach(arm)  # records every tick's measured state
        result = await arm.safe_move(*target)
        await arm.wait_until(horizon)
    _, measured = monitor.arrays()
    n = len(arm.joint_names)
    start = np.array([[0.0] * n])  # the arm starts at rest at 0
    qs, efforts = np.vstack([start, measured[:, 1 : 1 + n]]), measured[:, 1 + 2 * n : 1 + 3 * n]
    return _motion_figures(qs, arm.dt, np.array(target), result.time_elapsed, efforts)


def lesson_vs_ours() -> dict[str, Any]:
    target, horizon = (1.57, 1.57), 6.0
    return {
        "how": "the same move (0,0) -> (1.57,1.57): the lesson's arm_mover as Gazebo runs it (one step setpoint "
               "to effort_controllers/JointPositionController p 100, d 10, no integral (i_clamp 0), no gravity "
               "compensation; the effort clamped each 1 ms tick by ros_control's EffortJointSoftLimitsHandle with "
               "the URDF's velocity 1 rad/s, effort 30 N·m, k_velocity 10; done at the first 50 Hz joint state "
               "within 0.05 rad) against a ruckig safe_move (done when within goal_tolerance and still); "
               f"measured joint motion over {horizon:g} s, jerk by finite differences of measured positions",
        "lesson": _lesson_way(target, horizon),
        "arm_async": anyio.run(_our_way, target, horizon),
    }
