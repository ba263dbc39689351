"""The safety monitor: every commanded setpoint and measured state, checked every tick."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .._core import Core
    from ..arm import Arm

__all__ = ("SafetyMonitor", "SafetyViolation")

#: Relative slack on the kinematic limits (floating-point rounding in ruckig and sampling).
SLACK = 1e-9


class SafetyViolation(AssertionError):
    """The commanded motion broke a safety rule; the message says which, when and by how much."""


class SafetyMonitor:
    """Records and checks every control tick of one arm.

    Checks the commanded reference against the safe zone of the running goal (widened only to where
    its motion started, see ``trajectories.plan``), the kinematic limits in force (velocity,
    acceleration, and jerk and continuity by differences between ticks), and that the measured
    state is finite. A violation raises ``SafetyViolation`` from the stepping task, which ends
    the ``open_arm`` block with it: the test fails at the tick it happened.

    Attach with ``SafetyMonitor.attach(arm)``; arm_async's pytest fixtures do it for you.
    """

    def __init__(self, record: bool = True) -> None:
        self.record = record
        self.ticks = 0
        self.max_tracking_error = 0.0
        """Largest |measured - commanded| over every tick and joint [rad]."""
        self.commanded: list[tuple[float, ...]] = []
        """Per tick: time [s], commanded position, velocity, acceleration (when recording)."""
        self.measured: list[tuple[float, ...]] = []
        """Per tick: time [s], measured position, velocity (when recording)."""
        self._last: tuple[list[float], list[float], list[float]] | None = None

    @classmethod
    def attach(cls, arm: Arm, record: bool = True) -> SafetyMonitor:
        """A new monitor watching ``arm`` from its next tick."""
        monitor = cls(record)
        arm._core.hooks.append(monitor.on_tick)
        return monitor

    def on_tick(self, core: Core, p: list[float], v: list[float], a: list[float]) -> None:
        """Check one tick (called by the stepping task after each ``mj_step``)."""
        d, s = core.data, core.scene
        q = [float(d.qpos[i]) for i in s.qpos]
        qd = [float(d.qvel[i]) for i in s.dof]
        t = core.time
        self.ticks += 1
        if not all(map(math.isfinite, q + qd)):
            return  # divergence: the stepping task reports it as a SimulationError
        err = max(abs(x - y) for x, y in zip(q, p))
        self.max_tracking_error = max(self.max_tracking_error, err)
        if self.record:
            self.commanded.append((t, *p, *v, *a))
            self.measured.append((t, *q, *qd))
        lim = core.limits_in_force
        dt = core.dt
        for i in range(len(p)):
            self._bound(t, "velocity", i, v[i], lim.max_velocity[i])
            self._bound(t, "acceleration", i, a[i], lim.max_acceleration[i])
        allowed = core.allowed_in_force
        if allowed is not None:
            lo, hi = allowed
            for i, x in enumerate(p):
                if not lo[i] - 1e-9 <= x <= hi[i] + 1e-9:
                    raise SafetyViolation(
                        f"t={t:.3f} s: commanded joint_{i + 1} = {x:.9f} rad is outside the safe zone "
                        f"[{lo[i]:.9f}, {hi[i]:.9f}]"
                    )
        last = self._last
        if last is not None:
            for i in range(len(p)):
                self._bound(t, "position step", i, (p[i] - last[0][i]) / dt, lim.max_velocity[i])
                self._bound(t, "velocity step", i, (v[i] - last[1][i]) / dt, lim.max_acceleration[i])
                self._bound(t, "jerk", i, (a[i] - last[2][i]) / dt, lim.max_jerk[i])
        self._last = (list(p), list(v), list(a))

    @staticmethod
    def _bound(t: float, what: str, i: int, value: float, limit: float) -> None:
        if not abs(value) <= limit * (1 + SLACK) + 1e-9:
            raise SafetyViolation(
                f"t={t:.3f} s: joint_{i + 1} {what} {value:.12g} exceeds the limit {limit:.12g}"
            )

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """The recordings as arrays: commanded (ticks, 1+3n) and measured (ticks, 1+2n)."""
        return np.array(self.commanded), np.array(self.measured)
