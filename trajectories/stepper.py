"""The online stepper a control loop runs: one tick of ``dt`` at a time.

It holds the current plan and the time into it, so retargeting (preemption), braking (cancel) and
following a streamed target always start from the exact commanded state of the current tick: no
discontinuity in position, velocity or acceleration. Every new plan obeys the safe-zone rule of
``trajectories.plan``.
"""

from __future__ import annotations

from . import validate as v
from .errors import InvalidInput
from .limits import JointLimits, SafeZone, State
from .plan import Plan, PlanKind, plan_brake, plan_hold, plan_move, plan_pass

__all__ = ("Stepper",)


class Stepper:
    """Advance a jerk-limited reference one control tick at a time.

    Args:
        limits: Kinematic limits of the joints.
        dt: Control period [s], e.g. 0.001 for 1 kHz.
        position: Initial position at rest [rad], one value per joint.
    """

    __slots__ = ("_dt", "_end_tick", "_limits", "_plan", "_tick")

    def __init__(self, limits: JointLimits, dt: float, position: object) -> None:
        self._limits = limits
        self._dt = v.number("dt", dt, 0.0, 1.0, open_low=True)
        self._plan = plan_hold(v.position("position", position, limits.dofs))
        self._tick = 0
        self._end_tick = 0

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return self._dt

    @property
    def default_limits(self) -> JointLimits:
        """The limits a plan obeys when its call names none (the ones given at construction).

        Never the limits in force: a caller that passes ``limits`` to ``move_to`` or ``pass_through``
        owns those (the arm's ``Envelope.limits``).
        """
        return self._limits

    @property
    def plan(self) -> Plan:
        """The plan being followed."""
        return self._plan

    @property
    def elapsed(self) -> float:
        """Time into the current plan [s]."""
        return self._tick * self._dt

    @property
    def remaining(self) -> float:
        """Time left in the current plan [s], 0 once it is done."""
        return max(self._plan.duration - self._tick * self._dt, 0.0)

    @property
    def done(self) -> bool:
        """True when the reference is at rest at the plan's target (never for a moving pass)."""
        return self._tick >= self._end_tick and self._plan.kind is not PlanKind.PASS

    @property
    def state(self) -> State:
        """The commanded state at the current tick."""
        p, vel, a = self._plan.sample(self._tick * self._dt)
        return State(tuple(p), tuple(vel), tuple(a))

    @property
    def ticks_remaining(self) -> int:
        """Ticks until the reference is at rest at the plan's target."""
        return max(self._end_tick - self._tick, 0)

    def move_to(
        self,
        target: object,
        *,
        zone: SafeZone | None = None,
        limits: JointLimits | None = None,
        speed: float = 1.0,
        brake_limits: JointLimits | None = None,
    ) -> Plan:
        """Retarget to ``target`` [rad] from the current commanded state; returns the new plan.

        ``limits`` replaces the stepper's default limits for this plan, ``speed`` in (0, 1]
        scales them, ``zone`` is the safe zone the plan must respect (none: unbounded),
        ``brake_limits`` are the limits the current motion obeys (see ``plan_move``).
        """
        plan = plan_move(self.state, target, limits or self._limits, zone, speed, brake_limits=brake_limits)
        return self._start(plan)

    def follow(
        self,
        target: object,
        velocity: object = None,
        *,
        zone: SafeZone | None = None,
        limits: JointLimits | None = None,
        speed: float = 1.0,
        brake_limits: JointLimits | None = None,
    ) -> Plan:
        """Follow a streamed target: re-plans only when the target (or velocity) changed.

        With ``velocity`` [rad/s] (the stream's own rate of change) the reference passes through
        the target at that velocity and goes on (``plan_pass``; no zone); without it, it stops at
        the target (``move_to``).
        """
        n = self._limits.dofs
        goal = v.position("target", target, n)
        vel = (0.0,) * n if velocity is None else v.signed("velocity", velocity, n)
        plan = self._plan
        if goal == plan.target and vel == plan.end_velocity and plan.kind in (PlanKind.MOVE, PlanKind.PASS):
            return plan
        if any(vel):
            lim = limits or self._limits
            return self._start(plan_pass(self.state, goal, vel, lim, speed, brake_limits=brake_limits))
        return self.move_to(goal, zone=zone, limits=limits, speed=speed, brake_limits=brake_limits)

    def brake(self, *, limits: JointLimits | None = None) -> Plan:
        """Stop as fast as ``limits`` (default: the stepper's) allow, then hold where it stopped."""
        return self._start(plan_brake(self.state, limits or self._limits))

    def run(self, plan: Plan) -> Plan:
        """Follow ``plan`` from now; it must start at the current commanded ``state``.

        For plans made with ``plan_move(stepper.state, ...)`` and inspected before committing.
        """
        if plan.dofs != self._limits.dofs:
            raise InvalidInput(f"plan has {plan.dofs} joints, the stepper {self._limits.dofs}")
        return self._start(plan)

    def step(self) -> tuple[list[float], list[float], list[float]]:
        """Advance one tick; return the commanded position, velocity and acceleration lists."""
        self._tick += 1
        return self._plan.sample(self._tick * self._dt)

    def advance(self, n: int) -> list[tuple[list[float], list[float], list[float]]]:
        """Advance ``n`` ticks; return each tick's commanded position, velocity and acceleration
        (the same as ``n`` calls of ``step``, with less Python per tick)."""
        k0, dt, plan = self._tick, self._dt, self._plan
        self._tick = k0 + n
        return plan.samples([(k0 + i) * dt for i in range(1, n + 1)])

    def _start(self, plan: Plan) -> Plan:
        self._plan = plan
        self._tick = 0
        # First tick index at or after the plan's end (tolerant to float rounding).
        self._end_tick = int(-(-plan.duration // self._dt)) if plan.duration > 0 else 0
        return plan
