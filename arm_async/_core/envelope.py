"""The motion envelope: the limits and the zone in force, and the only planner of the arm.

Every plan the reference follows, whether for a goal, a command, the end of a command stream or a
brake (cancel, abort, shutdown), is made here, so the README's "Safety rules" have one owner:

* **Limits in force.** A motion planned with limits ``L`` from a state that ``L`` admits
  (``JointLimits.admits``) obeys ``L``. From a state ``L`` does not admit (the limits were lowered
  under a moving arm), it first brakes within the previous limits in force, so it obeys the
  componentwise larger of the two (``widest``) until the next motion starts.
* **Brakes** (cancel, abort, shutdown, a failed command) are planned within the limits in force,
  never a goal's own limits: those may not cover the state the arm is in.
* **Zone.** A goal's motion stays inside its safe zone widened, per joint, to where the motion
  started (motion from outside goes toward the zone, never further out); a brake stays inside the
  zone of the motion it stops. Commands have no zone but the ±``MAX_POSITION`` bound.
"""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING, NamedTuple

from trajectories import (
    MAX_POSITION,
    ZONE_TOLERANCE,
    JointLimits,
    Plan,
    SafeZone,
    State,
    Stepper,
    plan_brake,
    plan_move,
    plan_pass,
)

if TYPE_CHECKING:
    from .guard import Guard

__all__ = ("Envelope", "Motion")

log = logging.getLogger("arm_async.arm_mover")


class Motion(NamedTuple):
    """A planned motion, not yet started: the plan and the envelope it brings into force."""

    plan: Plan
    limits: JointLimits
    """Limits in force while it runs [rad/s, rad/s², rad/s³]."""
    allowed: SafeZone
    """Where its reference stays [rad]."""


class Envelope:
    """Owner of the reference (a ``trajectories.Stepper``) and of what bounds it.

    Args:
        limits: Limits in force at the start (the parameters' limits when the arm opens).
        dt: Control period [s].
        position: Initial position at rest [rad].
        guard: Safety rule 8's check of every plan that starts (``_core.guard``), or None.
    """

    __slots__ = ("allowed", "guard", "limits", "stepper", "unbounded")

    def __init__(self, limits: JointLimits, dt: float, position: tuple[float, ...], guard: Guard | None = None) -> None:
        self.guard = guard
        self.stepper = Stepper(limits, dt, position)
        self.limits = limits
        """Limits the reference obeys now."""
        self.unbounded = SafeZone.widest(limits.dofs)
        self.allowed = self.unbounded
        """Zone the reference stays in now [rad]."""

    @property
    def state(self) -> State:
        """The commanded state at the current tick."""
        return self.stepper.state

    @property
    def plan(self) -> Plan:
        """The plan being followed."""
        return self.stepper.plan

    def _limits_from(self, state: State, limits: JointLimits) -> JointLimits:
        return limits if limits.admits(state) else limits.widest(self.limits)

    def plan_goal(self, target: tuple[float, ...], limits: JointLimits, zone: SafeZone, speed: float) -> Motion:
        """Plan a goal's move from the current state (raises ``TrajectoryError``; starts nothing).

        The returned plan has ``leaves_zone`` set when the arm moves too fast toward a bound of
        ``zone`` to stop inside it: such a goal must be refused.
        """
        state = self.state
        plan = plan_move(state, target, limits, zone, speed, brake_limits=self.limits)
        p = state.position
        allowed = SafeZone(tuple(map(min, zone.lower, p)), tuple(map(max, zone.upper, p)))
        return Motion(plan, self._limits_from(state, limits.scaled(speed)), allowed)

    def plan_command(
        self, aim: tuple[float, ...], velocity: tuple[float, ...] | None, limits: JointLimits
    ) -> Motion:
        """Plan to pass through ``aim`` [rad] at ``velocity`` [rad/s] (None: stop there)."""
        state = self.state
        if velocity is not None and any(velocity):
            plan = plan_pass(state, aim, velocity, limits, brake_limits=self.limits)
        else:
            plan = plan_move(state, aim, limits, None, brake_limits=self.limits)
        return Motion(plan, self._limits_from(state, limits), self.unbounded)

    def start(self, motion: Motion) -> Plan:
        """Follow ``motion`` from the next tick; its envelope is now in force."""
        self.stepper.run(motion.plan)
        if self.guard is not None:  # rule 8: the plan was checked; it is the one to stop from now
            self.guard.started(motion.plan)
        self.limits = motion.limits
        self.allowed = motion.allowed
        return motion.plan

    def brake(self) -> Plan:
        """Brake at once within the limits in force, inside the zone in force; then hold."""
        plan = plan_brake(self.state, self.limits)
        lo, hi = plan.position_extrema()
        zone, tol = self.allowed, ZONE_TOLERANCE
        if any(a < b - tol for a, b in zip(lo, zone.lower, strict=True)) or any(
                a > b + tol for a, b in zip(hi, zone.upper, strict=True)):
            # Cannot happen from a reference that obeyed the envelope; braking is still the
            # least overshoot there is, so brake anyway and say so.
            log.error("the brake from %s leaves the zone in force %s", self.state, zone)
        if self.guard is not None:  # rule 8: a brake that is not clear stops later, along the checked plan
            plan = self.guard.stop(self, plan)
            self.stepper.run(plan)
            self.guard.started(plan)
            return plan
        return self.stepper.run(plan)

    @staticmethod
    def clip(position: tuple[float, ...]) -> tuple[float, ...]:
        """``position`` [rad] clipped into ±``MAX_POSITION``."""
        return tuple(min(max(x, -MAX_POSITION), MAX_POSITION) for x in position)
