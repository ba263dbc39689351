"""The command follower: streamed position commands (``Arm.command``) turned into plans.

Each sample's velocity is estimated from the sample before it; the reference then aims where the
stream will be one sample period later, passing through at that velocity, so it runs alongside the
stream instead of stopping at every sample. Several samples in one tick count as one (the last
wins). A stream that sends no next sample within 1.5 periods has stopped: the reference comes to
rest on its last value. Near the ±``MAX_POSITION`` bound the reference stops at the (clipped) aim
instead of passing through, so it can always stop inside the bound.

A command that cannot be planned never stops the arm: the reference brakes within the envelope,
the failure is logged and counted, and the next ``Arm.command`` raises it (``InvalidCommand``).
"""

from __future__ import annotations

import logging
import math

from trajectories import MAX_POSITION, JointLimits, PlanKind, TrajectoryError

from ..errors import InvalidCommand
from ..events import Cause, PlanStarted
from ..params import ParamSet
from .clearance import Hit
from .envelope import Envelope
from .guard import margin_of

__all__ = ("STREAM_GAP", "VELOCITY_MARGIN", "CommandStream", "Follower")

log = logging.getLogger("arm_async.command")

#: Longest gap between two commands that still counts as one stream [s].
STREAM_GAP = 0.5
#: Fraction of the velocity limit a pass-through may ask for.
VELOCITY_MARGIN = 0.95


class CommandStream:
    """The samples of one command stream, in control ticks of ``dt`` [s]."""

    __slots__ = ("_dt", "_last", "_prev", "deadline")

    def __init__(self, dt: float) -> None:
        self._dt = dt
        self._prev: tuple[int, tuple[float, ...]] | None = None
        self._last: tuple[int, tuple[float, ...]] | None = None
        self.deadline = 0
        """Tick by which the next sample must arrive, or the stream has stopped."""

    @property
    def last(self) -> tuple[float, ...] | None:
        """The latest sample [rad]."""
        return None if self._last is None else self._last[1]

    def restart(self) -> None:
        """Forget the samples: the next one starts a new stream."""
        self._prev = self._last = None

    def sample(
        self, tick: int, target: tuple[float, ...], max_velocity: tuple[float, ...]
    ) -> tuple[tuple[float, ...], tuple[float, ...] | None]:
        """Take the sample ``target`` [rad] at ``tick``; returns (aim [rad], velocity [rad/s] or
        None when the reference should stop at ``target``)."""
        if self._last is not None and self._last[0] == tick:
            self._last = (tick, target)  # a second sample in the same tick replaces the first
        else:
            self._prev, self._last = self._last, (tick, target)
        prev = self._prev
        if prev is None or not 0 < tick - prev[0] <= STREAM_GAP / self._dt:
            return target, None
        gap = tick - prev[0]
        span = gap * self._dt
        velocity = tuple(
            min(max((x - y) / span, -VELOCITY_MARGIN * vmax), VELOCITY_MARGIN * vmax)
            for x, y, vmax in zip(target, prev[1], max_velocity, strict=True)
        )
        self.deadline = tick + math.ceil(1.5 * gap)
        return tuple(x + v * span for x, v in zip(target, velocity, strict=True)), velocity


def _runout(v: float, lim: JointLimits, i: int, seconds: float) -> float:
    """Distance [rad] a pass at ``v`` may travel past its aim before it has stopped: the
    continuation for ``seconds`` plus a brake from ``v``."""
    a, j = lim.max_acceleration[i], lim.max_jerk[i]
    return abs(v) * (seconds + abs(v) / a + a / j)


class Follower:
    """The command stream of one arm, and the plans that follow it."""

    __slots__ = ("_checked_until", "_dt", "_error", "_halted", "_stream", "active", "collision_brakes", "errors")

    def __init__(self, dt: float) -> None:
        self._dt = dt
        self._stream = CommandStream(dt)
        self._error: InvalidCommand | None = None
        self.active = False
        """Whether the reference follows a command (until a goal takes over)."""
        self.errors = 0
        """Commands that could not be planned."""
        self.collision_brakes = 0
        """Commands and stream ends Safety rule 8 refused (the arm braked instead), once per stop."""
        self._halted = False  # stopped by rule 8: later refusals keep that stop (no new brake, no warning)
        self._checked_until = 0  # rule 8: the tick up to which the pass being followed is checked (0: none)

    def take_error(self) -> InvalidCommand | None:
        """The last planning failure not yet raised to the user (and forget it)."""
        error, self._error = self._error, None
        return error

    @property
    def next_tick(self) -> int | None:
        """The tick a batch must stop at to notice that the stream stopped, or None."""
        if self.active and self._stream.last is not None and self._stream.deadline > 0:
            if 0 < self._checked_until < self._stream.deadline:  # rule 8: check the pass further there
                return self._checked_until
            return self._stream.deadline
        return None

    def stop(self) -> None:
        """A goal took over: forget the stream."""
        self.active = False
        self._stream.restart()
        self._stream.deadline = 0
        self._halted, self._checked_until = False, 0

    def follow(self, tick: int, target: tuple[float, ...], ps: ParamSet, envelope: Envelope) -> PlanStarted | None:
        """Follow the sample ``target`` [rad] from ``tick`` within the live parameters ``ps``."""
        limits = ps.limits
        if not self.active:
            self._stream.restart()
        self.active = True
        aim, velocity = self._stream.sample(tick, target, limits.max_velocity)
        if velocity is not None:
            coast = (self._stream.deadline - tick) * self._dt  # until the stream counts as stopped
            if any(abs(x) + _runout(v, limits, i, coast) > MAX_POSITION
                   for i, (x, v) in enumerate(zip(aim, velocity, strict=True))):
                aim, velocity = envelope.clip(aim), None  # too close to the bound to pass through
        plan = envelope.plan
        end_velocity = velocity or (0.0,) * len(aim)
        if plan.kind in (PlanKind.MOVE, PlanKind.PASS) and aim == plan.target and end_velocity == plan.end_velocity:
            return None  # already on its way there
        return self._plan(tick, aim, velocity, ps, envelope, Cause.COMMAND)

    def check_stopped(self, tick: int, ps: ParamSet, envelope: Envelope) -> PlanStarted | None:
        """When the stream has stopped by ``tick``, come to rest on its last sample."""
        stream = self._stream
        if self.active and 0 < self._checked_until <= tick < stream.deadline and envelope.plan.kind is PlanKind.PASS:
            hit = envelope.guard.extend(envelope, stream.deadline - tick) if envelope.guard is not None else None
            if hit is not None:  # rule 8: the pass goes on no further than it was checked
                return self._refuse(tick, hit, margin_of(ps), envelope)
            self._checked_until = stream.deadline
        if not self.active or stream.last is None or stream.deadline == 0 or tick < stream.deadline:
            return None
        stream.deadline = 0
        if envelope.plan.kind is not PlanKind.PASS and envelope.plan.target == stream.last:
            return None  # already coming to rest there
        return self._plan(tick, stream.last, None, ps, envelope, Cause.STREAM_END)

    def _plan(
        self,
        tick: int,
        aim: tuple[float, ...],
        velocity: tuple[float, ...] | None,
        ps: ParamSet,
        envelope: Envelope,
        cause: Cause,
    ) -> PlanStarted | None:
        try:
            motion = envelope.plan_command(aim, velocity, ps.limits)
        except TrajectoryError as exc:
            self.errors += 1
            self._error = InvalidCommand(
                f"the command to {aim} at t={tick * self._dt:.3f} s could not be followed ({exc}); "
                "the arm braked to a stop"
            )
            log.error("%s", self._error, extra={"sim_time": tick * self._dt})
            plan = envelope.brake()
            return PlanStarted(tick, Cause.BRAKE, plan.kind, None, None, 1.0, plan.target, envelope.limits,
                               envelope.allowed, "command failed")
        guard = envelope.guard
        if guard is not None:  # rule 8: a pass is checked up to the stream's deadline, and its brake from there
            horizon = self._stream.deadline - tick if velocity is not None else None
            hit = guard.check_command(motion, margin_of(ps), horizon)
            if hit is not None:
                return self._refuse(tick, hit, margin_of(ps), envelope)
            self._checked_until = tick + max(horizon or 0, 1) if motion.plan.kind is PlanKind.PASS else 0
        self._halted = False
        plan = envelope.start(motion)
        return PlanStarted(tick, cause, plan.kind, None, ps, 1.0, plan.target, envelope.limits, envelope.allowed)

    def _refuse(self, tick: int, hit: Hit, margin: float, envelope: Envelope) -> PlanStarted | None:
        """Safety rule 8 refused the motion: brake (once per stop), warn and count."""
        self._checked_until = 0
        if self._halted:
            log.debug("Safety rule 8 still refuses the command stream: %s", hit.describe(margin),
                      extra={"sim_time": tick * self._dt})
            return None
        self._halted = True
        self.collision_brakes += 1
        why = f"Safety rule 8: {hit.first} and {hit.second}"
        log.warning("the command stream would break Safety rule 8: %s; braking", hit.describe(margin),
                    extra={"sim_time": tick * self._dt})
        where = envelope.guard.clearance.too_close(hit, margin) if envelope.guard is not None else None
        plan = envelope.brake()
        return PlanStarted(tick, Cause.BRAKE, plan.kind, None, None, 1.0, plan.target, envelope.limits,
                           envelope.allowed, why, where)
