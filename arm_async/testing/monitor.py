"""The safety monitor: an oracle of the README's "Safety rules" that does not trust the core.

It recomputes what is allowed from public inputs only, as an outside observer would, never from
what the core says it planned with: the parameters as set (it reads ``arm.params`` itself) when it
is attached; for each goal, the ``start_move`` call (its speed, and ``arm.params`` as set at the
call: ``events.GoalRequested``, told at the call itself); for each command and stream end, the
parameters set at the tick it applies; and the reference state each plan starts from (the
previous tick's). The core's events say only *when* a plan starts and for which goal or command
(``PlanStarted``'s tick, cause and goal id); the parameter snapshot and speed they carry are
ignored. From those and the documented rules it derives the kinematic limits and the zone in
force, and checks, on every control tick:

* the reference: finite; within ±1000 rad exactly; inside the zone in force (±1e-10 rad);
  velocity and acceleration within the limits in force; and, by finite differences of the
  commanded positions alone, the mean velocity, acceleration and jerk over the last ticks within
  them too (which also proves continuity);
* the measured joints: finite, and inside the zone widened by the motion's ``path_tolerance``;
* rule 8 (attached with ``attach``): no two collision geoms closer than the motion's
  ``collision_margin`` at the commanded reference, by MuJoCo's own collision pipeline on the
  monitor's own model and ``MjData`` (``testing._collisions``), not the core's pairs or distances.

It never reads the stepping task's own bookkeeping (its limits, zone or plans). At each call it
also checks that the goal's snapshot (``GoalHandle.params``) is the parameters set at the call.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from trajectories import MAX_POSITION, ZONE_TOLERANCE

from ..events import Cause, GoalChanged, GoalRequested, PlanStarted

if TYPE_CHECKING:
    from trajectories import State

    from ..arm import Arm
    from ..params import ParamSet, Value
    from ._collisions import CollisionOracle

__all__ = ("SafetyMonitor", "SafetyViolation")

#: Relative slack on the kinematic limits (floating-point rounding in ruckig and sampling).
SLACK = 1e-9
#: Absolute slack on the zone [rad]: the one rounding allowance the planner uses too
#: (``trajectories.ZONE_TOLERANCE``). The ±1000 rad bound itself has none.
POSITION_SLACK = ZONE_TOLERANCE
#: Rounding room of the finite differences [ulps of the positions' magnitude]: each commanded
#: position carries a few ulps of ruckig's polynomial evaluation (and a plan's last few-ulp step
#: onto its target), and a third difference sums eight of them (1 + 3 + 3 + 1). Found by the soak
#: fuzzer: 24 ulps on the UR5e (2 ms ticks, so 1 ulp of 1.5 rad reads as 4e-8 rad/s³ of jerk).
ROUNDING_ULPS = 64
#: The ±1000 rad bound every motion obeys, exactly: the reference never passes it by even an ulp
#: (the README's Safety rules; ``trajectories.MAX_POSITION``).
BOUND = MAX_POSITION
#: Smallest kinematic limit a goal's speed scaling may give (the README's Safety rules).
FLOOR = 1e-3
#: Relative band around the "admits" rule in which the monitor accepts either reading.
ADMIT_BAND = 2e-6
#: The README's default ``collision_margin`` [m] (rule 8), for parameter values without one.
COLLISION_MARGIN = 0.005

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


def limits_of(values: Mapping[str, Value], n: int, speed: float = 1.0) -> Limits:
    """Velocity, acceleration and jerk limits per joint from parameter values and a speed
    fraction (each limit times ``speed``, never below ``FLOOR``)."""
    return tuple(  # type: ignore[return-value]
        tuple(max(x * speed, FLOOR) if speed != 1.0 else x for x in _per_joint(values[key], n))
        for key in ("max_velocity", "max_acceleration", "max_jerk")
    )


def margin_of(values: Mapping[str, Value]) -> float:
    """Rule 8's ``collision_margin`` of parameter values [m] (the documented default when absent)."""
    return _number(values.get("collision_margin", COLLISION_MARGIN))


def zone_of(values: Mapping[str, Value], n: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The safe zone [rad] of parameter values: ``min/max_joint_N_angle``."""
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

    def __init__(
        self, dt: float, joints: tuple[str, ...], record: bool = True, params: Mapping[str, Value] | None = None
    ) -> None:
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
        self._live = params
        """The arm's parameters as set (``arm.params``), read here, never the core's snapshots; None:
        a monitor fed by hand, which takes the values of the events it is given."""
        self._calls: dict[int, tuple[Mapping[str, Value], float]] = {}
        """Per goal id: the parameters set at its ``start_move`` call, and the call's speed."""
        self.collisions: CollisionOracle | None = None
        """Rule 8's check (``attach`` makes it; a monitor fed by hand has none)."""

    @classmethod
    def attach(cls, arm: Arm, record: bool = True) -> SafetyMonitor:
        """A new monitor watching ``arm`` from its next tick (attach it before sending goals)."""
        from ._collisions import CollisionOracle

        monitor = cls(arm.dt, arm.joint_names, record, arm.params)
        if getattr(arm, "model", None) is not None:  # rule 8 (on the arm's own model)
            monitor.collisions = CollisionOracle(arm)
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

    def _as_set(self, given: ParamSet | None) -> Mapping[str, Value]:
        """The parameters as set now: read from ``arm.params`` (``given`` only when fed by hand)."""
        live = self._live
        if live is not None:
            return {name: live[name] for name in live}
        assert given is not None, "a monitor fed by hand needs the parameters in each event"
        return given.values

    def on_attach(self, tick: int, reference: State, params: ParamSet) -> None:
        values = self._as_set(params)
        self._state = reference
        self._limits = limits_of(values, self._n)
        self._tolerance = _number(values["path_tolerance"])
        self._history = [(list(reference.position), self._limits)]
        if self.collisions is not None:  # rule 8: the pairs already that close here are left out
            self.collisions.start(list(reference.position), margin_of(values))

    def on_request(self, request: GoalRequested) -> None:
        """A ``start_move`` call: what its goal may do is fixed now, by the parameters set now."""
        values = self._as_set(request.params)
        if dict(request.params.values) != dict(values):
            raise SafetyViolation(
                f"t={request.time:.3f} s: goal #{request.goal_id}'s parameter snapshot (handle.params) "
                f"{dict(request.params.values)} is not the parameters set at its start_move call {dict(values)}"
            )
        self._calls[request.goal_id] = (values, request.speed)

    def on_event(self, event: PlanStarted | GoalChanged) -> None:
        if not isinstance(event, PlanStarted):
            return
        self.plans.append(event)
        if event.cause is Cause.BRAKE:
            return  # a brake keeps the limits and the zone in force
        assert self._state is not None
        if event.cause is Cause.GOAL:
            assert event.goal_id is not None
            call = self._calls.pop(event.goal_id, None)
            if call is None:
                raise SafetyViolation(
                    f"t={event.tick * self.dt:.3f} s: goal #{event.goal_id} started, but its start_move call "
                    "was never seen: attach the monitor before sending goals"
                )
            values, speed = call
        else:  # a command or a stream end: the parameters set at this tick
            values, speed = self._as_set(event.params), 1.0
        start = self._state
        new = limits_of(values, self._n, speed)
        if not admits(start, new, ADMIT_BAND):
            new = tuple(tuple(map(max, a, b)) for a, b in zip(new, self._limits, strict=True))  # type: ignore[assignment]
        self._limits = new
        if event.cause is Cause.GOAL:
            lower, upper = zone_of(values, self._n)
            p = start.position
            self._zone = (tuple(map(min, lower, p)), tuple(map(max, upper, p)))
        else:
            self._zone = ((-BOUND,) * self._n, (BOUND,) * self._n)
        self._tolerance = _number(values["path_tolerance"])
        if self.collisions is not None:
            self.collisions.set_margin(margin_of(values))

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
            if not -BOUND <= p[i] <= BOUND:
                raise SafetyViolation(f"t={t:.3f} s: commanded {name} = {p[i]!r} rad is past the ±{BOUND:g} rad bound")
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
        collisions = self.collisions
        if collisions is not None:
            hit = collisions.closest(p)
            if hit is not None:
                d, g1, g2 = hit
                raise SafetyViolation(
                    f"t={t:.3f} s: rule 8: {collisions.name(g1)} and {collisions.name(g2)} are {d:.6f} m apart at "
                    f"the commanded {tuple(p)}, closer than collision_margin {collisions.margin:g} m"
                )

    @staticmethod
    def _bound(t: float, name: str, what: str, value: float, limit: float, rounding: float = 1e-9) -> None:
        if not abs(value) <= limit * (1 + SLACK) + rounding:
            raise SafetyViolation(f"t={t:.3f} s: {name} {what} {value:.12g} exceeds the limit in force {limit:.12g}")

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """The recordings as arrays: commanded (ticks, 1+3n) and measured (ticks, 1+3n)."""
        return np.array(self.commanded), np.array(self.measured)
