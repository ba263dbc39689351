"""Safety rule 8 over the motion envelope's plans: which may start, and where a stop may begin.

Every plan the reference follows is checked before it starts (``Clearance.first_hit``), so the
motion being followed always has a checked way to stop:

* a goal, a command to rest or a stream's end: the whole plan, which ends at rest;
* a stream's pass (it goes on at its velocity): the plan up to the stream's deadline (where it
  would come to rest, or the next sample replans) plus the brake from there.

A brake asked for at any tick (cancel, abort, shutdown, a command rule 8 refuses) starts at once
when the brake from here is clear; otherwise the stop follows the checked plan up to the first
tick from which a clear brake exists (the stream's checked brake, or one found along a goal's
plan, at worst the plan's own end) and brakes there (``Spliced``).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import ruckig

from trajectories import (
    MAX_DURATION,
    MAX_POSITION,
    JointLimits,
    Plan,
    PlanKind,
    State,
    TrajectoryError,
    plan_brake,
    plan_hold,
)

from ..params import COLLISION_MARGIN
from .clearance import Clearance, Hit, Sample, end_tick
from .spliced import Spliced

if TYPE_CHECKING:
    from ..params import ParamSet
    from .envelope import Envelope, Motion

__all__ = ("Guard", "check_goal", "margin_of")

log = logging.getLogger("arm_async.arm_mover")

#: At most this many later ticks are tried for a clear brake along a goal's plan.
BRAKE_TRIES = 12


class Guard:
    """Rule 8 for one arm's envelope (created by the stepping task with its ``Clearance``).

    Args:
        clearance: The checker.
        dt: Control period [s].
        margin: ``collision_margin`` at the start [m].
    """

    __slots__ = ("_brakes", "_cleared", "_dt", "_stop", "_unchecked", "clearance", "margin")

    def __init__(self, clearance: Clearance, dt: float, margin: float) -> None:
        self.clearance = clearance
        self._dt = dt
        self.margin = margin
        """``collision_margin`` of the motion being followed [m] (its goal's snapshot, or the live
        parameter when its command was planned)."""
        self._stop: tuple[int, Plan] | None = None
        """Where the current plan may stop: None, it is checked to its rest; else (tick of the plan,
        the checked brake from there)."""
        self._unchecked = False
        self._cleared: tuple[Plan, float, tuple[int, Plan] | None] | None = None
        self._brakes = Brakes(clearance.coefficients.shape[1])

    def _hit(self, plan: Plan, first: int, last: int, margin: float, limits: JointLimits,
             speeds: Sequence[float] | Callable[[int, Sample], Sequence[float]] | None = None) -> Hit | None:
        jerk = [j * _ROOM for j in limits.max_jerk]  # (the limits in force bound every plan's jerk)
        # A plan that ends at rest stays within its position extrema (at its end too): the whole
        # check may then be done from its first tick at once (a pass goes on past its end).
        extrema = plan.position_extrema() if isinstance(plan, Plan) and plan.kind is not PlanKind.PASS else None
        return self.clearance.first_hit(plan, first, last, margin, self._dt, jerk, speeds, extrema)

    def check_goal(self, plan: Plan, margin: float, limits: JointLimits) -> Hit | None:
        """Check ``plan`` (from the current state, to its rest, within the limits in force ``limits``)
        with ``margin`` [m]; None: clear."""
        hit = self._hit(plan, 1, end_tick(plan, self._dt), margin, limits)
        self._cleared = None if hit is not None else (plan, margin, None)
        return hit

    def check_command(self, motion: Motion, margin: float, horizon: int | None) -> Hit | None:
        """Check a command's ``motion``: to its rest, or (a pass) its first ``horizon`` ticks and the
        brake from there, within the limits it brings into force. None: clear."""
        plan = motion.plan
        self._cleared = None
        if plan.kind is not PlanKind.PASS or horizon is None:
            end = end_tick(plan, self._dt)
            hit = self._hit(plan, 1, end, margin, motion.limits, _speeds(plan.sample(0.0), motion.limits, plan))
            if hit is None:
                self._cleared = (plan, margin, None)
            return hit
        reach = max(horizon, 1)
        stop = self._check_pass(plan, 0, reach, margin, motion.limits)
        if isinstance(stop, Hit):
            return stop
        self._cleared = (plan, margin, (reach, stop))
        return None

    def _check_pass(self, plan: Plan, k0: int, reach: int, margin: float, limits: JointLimits) -> Hit | Plan:
        """Check ``plan`` from its tick ``k0`` to ``reach`` and the brake from there, as one stop
        (``Spliced``): the first tick too close (ticks from ``k0``), or the checked brake."""
        dt = self._dt
        state = plan.sample(reach * dt)
        brake = self._brake_from(state, limits)
        if brake is None:
            return Hit(reach - k0, (reach - k0) * dt, tuple(state[0]), "a brake that cannot be planned", "the arm",
                       -math.inf)
        stop = Spliced(plan, k0, reach, brake, dt)
        passing = list(map(max, _speeds(plan.sample(k0 * dt), limits, plan), _stop_speeds(state, limits)))

        def speeds(k: int, here: Sample) -> Sequence[float]:  # the pass, then the brake as it slows down
            return passing if k < reach - k0 else _stop_speeds(here, limits)

        hit = self._hit(stop, 1, end_tick(stop, dt), margin, limits, speeds)
        return brake if hit is None else hit

    def extend(self, envelope: Envelope, horizon: int) -> Hit | None:
        """The pass being followed reached its checked horizon: check ``horizon`` more ticks and the
        brake from there (None: clear, and checked); else the caller stops."""
        k0 = self._tick(envelope)
        reach = k0 + max(horizon, 1)
        stop = self._check_pass(envelope.plan, k0, reach, self.margin, envelope.limits)
        if isinstance(stop, Hit):
            return stop
        self._stop = (reach, stop)
        return None

    def started(self, plan: Plan) -> None:
        """``plan`` is followed from now (``Envelope.start``, ``Envelope.brake``)."""
        cleared, self._cleared = self._cleared, None
        if cleared is not None and cleared[0] is plan:
            _, self.margin, self._stop = cleared
            self._unchecked = False
        else:  # (every plan is checked before it starts: this is a bug)
            log.error("a plan started unchecked by Safety rule 8: %r", plan)
            self._stop, self._unchecked = None, True

    def _tick(self, envelope: Envelope) -> int:
        return round(envelope.stepper.elapsed / self._dt)

    def _brake_from(self, state: tuple[list[float], list[float], list[float]], limits: JointLimits) -> Plan | None:
        """The brake ``Envelope.brake`` plans from ``state`` within ``limits`` (``plan_brake``'s), or
        None when it cannot be planned; the cases ``plan_brake`` treats apart go through it."""
        p, v, a = state
        start = State(tuple(p), tuple(v), tuple(a))
        if not limits.admits(start) or not (any(v) or any(a)):
            try:  # (a state beyond the limits brakes within limits that cover it; a state at rest holds)
                return plan_brake(start, limits)
            except TrajectoryError:
                return None
        return self._brakes.plan(start, limits)

    def stop(self, envelope: Envelope, brake: Plan) -> Plan:
        """The stop to follow now instead of ``brake`` (planned from the current state): ``brake``
        when it is clear, else the current plan up to a checked brake (see the module docstring)."""
        dt, margin = self._dt, self.margin
        limits = envelope.limits
        hit = self._hit(brake, 1, end_tick(brake, dt), margin, limits, lambda k, here: _stop_speeds(here, limits))
        if hit is None or self._unchecked:
            if hit is not None:
                log.error("the brake from an unchecked plan breaks Safety rule 8: %s", hit.describe(margin))
            self._cleared = (brake, margin, None)
            return brake
        current, k0 = envelope.plan, self._tick(envelope)
        stop: Plan | None = None
        if self._stop is not None:
            k1, later = self._stop
            if k1 > k0:
                stop = Spliced(current, k0, k1, later, dt)
        else:  # the plan is checked to its rest: brake at the first later tick that allows it
            end = end_tick(current, dt)
            k, gap = k0, 1
            for _ in range(BRAKE_TRIES):
                k = min(k + gap, end)
                if k >= end:
                    break
                state = current.sample(k * dt)
                candidate = self._brake_from(state, envelope.limits)
                if candidate is not None and self._hit(candidate, 1, end_tick(candidate, dt), margin, limits,
                                                       lambda k, here: _stop_speeds(here, limits)) is None:
                    stop = Spliced(current, k0, k, candidate, dt)
                    break
                gap *= 2
            if stop is None and end > k0:
                stop = Spliced(current, k0, end, plan_hold(current.sample(end * dt)[0]), dt)
        if stop is None:  # (the checked stop is here already: cannot be refused) brake anyway
            log.error("no checked stop from tick %d of %r: braking (Safety rule 8)", k0, current)
            stop = brake
        self._cleared = (stop, margin, None)
        return stop


def margin_of(ps: ParamSet) -> float:
    """``collision_margin`` of a parameter snapshot [m] (its default when the snapshot has none)."""
    return float(ps.values.get("collision_margin", COLLISION_MARGIN))  # type: ignore[arg-type]


def check_goal(envelope: Envelope, motion: Motion, ps: ParamSet) -> Hit | None:
    """Rule 8 for a goal's ``motion`` under its snapshot ``ps``: the first tick too close, or None."""
    guard = envelope.guard
    return None if guard is None else guard.check_goal(motion.plan, margin_of(ps), motion.limits)


#: Relative rounding room on the speed bounds [1].
_ROOM = 1 + 1e-9


def _stop_speeds(state: tuple[list[float], list[float], list[float]], limits: JointLimits) -> list[float]:
    """A bound of each joint's |velocity| [rad/s] while it brakes from ``state`` within ``limits``:
    it peaks where the acceleration, cut at the jerk limit, reaches zero (``|v| + a²/(2·j_max)``)."""
    _, v, a = state
    return [(abs(x) + y * y / (2.0 * j)) * _ROOM for x, y, j in zip(v, a, limits.max_jerk, strict=True)]


def _speeds(state: tuple[list[float], list[float], list[float]], limits: JointLimits, plan: Plan) -> list[float]:
    """A bound of each joint's |velocity| on a command's ``plan`` from ``state`` [rad/s]: the limits it
    brings into force when they admit ``state`` (ruckig keeps within them), else the plan's own."""
    p, v, a = state
    if not limits.admits(State(tuple(p), tuple(v), tuple(a))):
        return list(plan.max_speed())  # it first brakes within the limits before it: the exact bound
    return [max(vmax, abs(e)) * _ROOM for vmax, e in zip(limits.max_velocity, plan.end_velocity, strict=True)]


class Brakes:
    """``plan_brake`` for states the limits admit, on one ruckig instance: the same ruckig input, so
    the same trajectory, tick for tick, at a small part of the cost (the stream check plans one
    brake per command sample)."""

    __slots__ = ("_input", "_ruckig")

    def __init__(self, dofs: int) -> None:
        self._ruckig = ruckig.Ruckig(dofs)
        inp = ruckig.InputParameter(dofs)
        inp.control_interface = ruckig.ControlInterface.Velocity
        inp.synchronization = ruckig.Synchronization.No
        inp.target_velocity = [0.0] * dofs
        inp.target_acceleration = [0.0] * dofs
        self._input = inp

    def plan(self, start: State, limits: JointLimits) -> Plan | None:
        """The brake from ``start`` (which ``limits`` admit), or None when ruckig cannot plan it."""
        n = limits.dofs
        inp = self._input
        inp.current_position = list(start.position)
        inp.current_velocity = list(start.velocity)
        inp.current_acceleration = list(start.acceleration)
        inp.max_velocity = list(limits.max_velocity)
        inp.max_acceleration = list(limits.max_acceleration)
        inp.max_jerk = list(limits.max_jerk)
        traj = ruckig.Trajectory(n)
        try:
            result = self._ruckig.calculate(inp, traj)
        except ruckig.RuckigError:
            return None
        if result not in (ruckig.Result.Working, ruckig.Result.Finished) or not traj.duration <= MAX_DURATION:
            return None
        end = traj.at_time(traj.duration)[0]
        if any(abs(x) + traj.duration * vmax >= MAX_POSITION - 1e-6
               for x, vmax in zip(start.position, limits.max_velocity, strict=True)):
            try:  # (near the ±MAX_POSITION bound plan_brake clips its samples: let it)
                return plan_brake(start, limits)
            except TrajectoryError:
                return None
        return Plan([traj], tuple(end), kind=PlanKind.BRAKE)
