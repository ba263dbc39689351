"""The safety monitor: an oracle of the README's "Safety rules" that does not trust the core.

It recomputes what is allowed from public inputs only, as an outside observer would: the live
parameters when it is attached, then, for each plan the arm starts (``arm_async.events``), the
parameter snapshot that plan obeys, the goal's speed, and the reference state the plan starts from
(the previous tick's). From those and the documented rules it derives the kinematic limits and the
zone in force, and checks, on every control tick:

* the reference: finite; inside the zone in force (±1e-9 rad); velocity and acceleration within the
  limits in force; and, by finite differences of the commanded positions alone, the mean velocity,
  acceleration and jerk over the last ticks within them too (which also proves continuity);
* the measured joints: finite, and inside the zone widened by the motion's ``path_tolerance``.

It never reads the stepping task's own bookkeeping (its limits, zone or plans).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..events import Cause, GoalChanged, PlanStarted

if TYPE_CHECKING:
    from trajectories import State

    from ..arm import Arm
    from ..params import ParamSet, Value

__all__ = ("SafetyMonitor", "SafetyViolation")

#: Relative slack on the kinematic limits (floating-point rounding in ruckig and sampling).
SLACK = 1e-9
#: Absolute slack on positions [rad].
POSITION_SLACK = 1e-9
#: Rounding room of the finite differences [ulps of the positions' magnitude]: each commanded
#: position carries a few ulps of ruckig's polynomial evaluation (and a plan's last few-ulp step
#: onto its target), and a third difference sums eight of them (1 + 3 + 3 + 1). Found by the soak
#: fuzzer: 24 ulps on the UR5e (2 ms ticks, so 1 ulp of 1.5 rad reads as 4e-8 rad/s³ of jerk).
ROUNDING_ULPS = 64
#: The ±1000 rad bound every motion obeys (the README's Safety rules).
BOUND = 1000.0
#: Smallest kinematic limit a goal's speed scaling may give (the README's Safety rules).
FLOOR = 1e-3
#: Relative band around the "admits" rule in which the monitor accepts either reading.
ADMIT_BAND = 2e-6

Limits = tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]


class SafetyViolation(AssertionError):
    """The commanded motion broke a safety rule; the message says which, when and by how much."""


def _per_joint(value: object, n: int) -> tuple[float, ...]:
    if isinstance(value, (int, float)):
        return (float(value),) * n
    return tuple(float(x) for x in value)  # type: ignore[attr-defined]


def _number(value: Value) -> float:
    """A parameter that is one number (the zone's bounds, the tolerances: never per joint)."""
    assert not isinstance(value, tuple), value
    return float(value)


def limits_of(params: ParamSet, n: int, speed: float = 1.0) -> Limits:
    """Velocity, acceleration and jerk limits per joint from a parameter snapshot and a speed
    fraction (each limit times ``speed``, never below ``FLOOR``)."""
    values = params.values
    return tuple(  # type: ignore[return-value]
        tuple(max(x * speed, FLOOR) if speed != 1.0 else x for x in _per_joint(values[key], n))
        for key in ("max_velocity", "max_acceleration", "max_jerk")
    )


def zone_of(params: ParamSet, n: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The safe zone [rad] of a parameter snapshot: ``min/max_joint_N_angle``."""
    values = params.values
    return (
        tuple(_number(values[f"min_joint_{i + 1}_angle"]) for i in range(n)),
        tuple(_number(values[f"max_joint_{i + 1}_angle"]) for i in range(n)),
    )


def admits(state: State, limits: Limits, band: float = 0.0) -> bool:
    """The README's rule: a motion can start from ``state`` within ``limits`` when every joint has
    |v| <= v_max, |a| <= a_max, and the run-out r = v + a·|a|/(2 j_max) within v_max·(1 - 1e-6)
    when a pushes v away from zero (or from rest), within v_max when it brakes it. ``band`` makes
    the test stricter by that relative amount."""
    for v, a, vmax, amax, jmax in zip(state.velocity, state.acceleration, *limits, strict=True):
        if abs(v) > vmax * (1 - band) or abs(a) > amax * (1 - band):
            return False
        if a != 0.0:
            runout = abs(v + a * abs(a) / (2 * jmax))
            if runout > vmax * ((1 - 1e-6) if a * v >= 0.0 else 1.0) * (1 - band):
                return False
    return True


class SafetyMonitor:
    """Checks every control tick of one arm against independently computed rules.

    A violation raises ``SafetyViolation`` from the stepping task, which ends the ``open_arm``
    block with it: the test fails at the tick it happened. Attach with ``SafetyMonitor.attach(arm)``
    before the arm moves (arm_async's pytest fixtures do it for you).
    """

    def __init__(self, dt: float, joints: tuple[str, ...], record: bool = True) -> None:
        self.dt = dt
        self.joints = joints
        self.record = record
        self.ticks = 0
        """Ticks checked."""
        self.max_tracking_error = 0.0
        """Largest |measured - commanded| over every tick and joint [rad]."""
        self.commanded: list[tuple[float, ...]] = []
        """Per tick: time [s], commanded position, velocity, acceleration (when recording)."""
        self.measured: list[tuple[float, ...]] = []
        """Per tick: time [s], measured position, velocity, effort (when recording)."""
        self.plans: list[PlanStarted] = []
        """Every plan the arm started while attached."""
        n = len(joints)
        self._n = n
        self._limits: Limits = ((math.inf,) * n,) * 3
        self._zone = ((-BOUND,) * n, (BOUND,) * n)
        self._tolerance = math.inf
        self._state: State | None = None
        # The last commanded positions with the limits in force at their ticks, newest last.
        self._history: list[tuple[list[float], Limits]] = []

    @classmethod
    def attach(cls, arm: Arm, record: bool = True) -> SafetyMonitor:
        """A new monitor watching ``arm`` from its next tick."""
        monitor = cls(arm.dt, arm.joint_names, record)
        arm.add_observer(monitor)
        return monitor

    # -- the inputs ------------------------------------------------------------------------------

    @property
    def limits(self) -> Limits:
        """The limits in force, as the monitor computed them [rad/s, rad/s², rad/s³]."""
        return self._limits

    @property
    def zone(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """The zone in force, as the monitor computed it [rad]."""
        return self._zone

    def on_attach(self, tick: int, reference: State, params: ParamSet) -> None:
        self._state = reference
        self._limits = limits_of(params, self._n)
        self._tolerance = _number(params.values["path_tolerance"])
        self._history = [(list(reference.position), self._limits)]

    def on_event(self, event: PlanStarted | GoalChanged) -> None:
        if not isinstance(event, PlanStarted):
            return
        self.plans.append(event)
        if event.cause is Cause.BRAKE:
            return  # a brake keeps the limits and the zone in force
        assert event.params is not None and self._state is not None
        start = self._state
        new = limits_of(event.params, self._n, event.speed)
        if not admits(start, new, ADMIT_BAND):
            new = tuple(tuple(map(max, a, b)) for a, b in zip(new, self._limits, strict=True))  # type: ignore[assignment]
        self._limits = new
        if event.cause is Cause.GOAL:
            lower, upper = zone_of(event.params, self._n)
            p = start.position
            self._zone = (tuple(map(min, lower, p)), tuple(map(max, upper, p)))
        else:
            self._zone = ((-BOUND,) * self._n, (BOUND,) * self._n)
        self._tolerance = _number(event.params.values["path_tolerance"])

    # -- the checks ------------------------------------------------------------------------------

    def on_tick(
        self,
        tick: int,
        reference: tuple[list[float], list[float], list[float]],
        position: list[float],
        velocity: list[float],
        effort: list[float],
    ) -> None:
        from trajectories import State

        p, v, a = reference
        t = tick * self.dt
        self.ticks += 1
        if not all(map(math.isfinite, position + velocity)):
            return  # divergence: the stepping task reports it as a SimulationError
        if not all(map(math.isfinite, p + v + a)):
            raise SafetyViolation(f"t={t:.3f} s: the reference is not finite: p={p} v={v} a={a}")
        err = max(abs(x - y) for x, y in zip(position, p, strict=True))
        self.max_tracking_error = max(self.max_tracking_error, err)
        if self.record:
            self.commanded.append((t, *p, *v, *a))
            self.measured.append((t, *position, *velocity, *effort))
        vmax, amax, _jmax = self._limits
        lo, hi = self._zone
        tol = self._tolerance
        for i in range(self._n):
            name = self.joints[i]
            self._bound(t, name, "velocity", v[i], vmax[i])
            self._bound(t, name, "acceleration", a[i], amax[i])
            if not lo[i] - POSITION_SLACK <= p[i] <= hi[i] + POSITION_SLACK:
                raise SafetyViolation(
                    f"t={t:.3f} s: commanded {name} = {p[i]:.9f} rad is outside the safe zone in force "
                    f"[{lo[i]:.9f}, {hi[i]:.9f}]"
                )
            if not lo[i] - tol <= position[i] <= hi[i] + tol:
                raise SafetyViolation(
                    f"t={t:.3f} s: measured {name} = {position[i]:.6f} rad is outside the safe zone in force "
                    f"[{lo[i]:.6f}, {hi[i]:.6f}] widened by path_tolerance {tol:g} rad"
                )
        # Finite differences of the commanded positions: each is a mean of the next derivative
        # over the last ticks, so it is bounded by that derivative's limit (plus rounding). A
        # window that reaches back before a new plan obeys the larger of the limits over it.
        history = self._history
        history.append((p, self._limits))
        if len(history) > 4:
            del history[0]
        dt, k = self.dt, len(history)
        for i in range(self._n):
            name = self.joints[i]
            xs = [h[0][i] for h in history]
            eps = ROUNDING_ULPS * 2.2e-16 * max(1.0, max(abs(x) for x in xs))
            if k >= 2:
                self._bound(t, name, "mean velocity", (xs[-1] - xs[-2]) / dt, vmax[i], eps / dt)
            if k >= 3:
                amax_w = max(h[1][1][i] for h in history[-2:])
                self._bound(t, name, "mean acceleration", (xs[-1] - 2 * xs[-2] + xs[-3]) / dt**2, amax_w, eps / dt**2)
            if k >= 4:
                jmax_w = max(h[1][2][i] for h in history[-3:])
                third = xs[-1] - 3 * xs[-2] + 3 * xs[-3] - xs[-4]
                self._bound(t, name, "mean jerk", third / dt**3, jmax_w, eps / dt**3)
        self._state = State(tuple(p), tuple(v), tuple(a))

    @staticmethod
    def _bound(t: float, name: str, what: str, value: float, limit: float, rounding: float = 1e-9) -> None:
        if not abs(value) <= limit * (1 + SLACK) + rounding:
            raise SafetyViolation(f"t={t:.3f} s: {name} {what} {value:.12g} exceeds the limit in force {limit:.12g}")

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """The recordings as arrays: commanded (ticks, 1+3n) and measured (ticks, 1+3n)."""
        return np.array(self.commanded), np.array(self.measured)
