"""The goal supervisor: accepting, running and ending safe_move goals.

It owns the goal state machine (``arm_async.goals``): a goal request is planned at the next tick
boundary and either rejected (``GoalRejected``: it cannot be planned, or the arm moves too fast
toward a bound of its zone) or accepted and EXECUTING at once, preempting the goal before it.
Between batches it publishes feedback and decides how the executing goal ends. It plans nothing
itself: every plan comes from the motion envelope.
"""

from __future__ import annotations

import enum
import logging
from collections import deque
from collections.abc import Callable

import anyio

from trajectories import TrajectoryError

from ..errors import GoalRejected
from ..events import Cause, GoalChanged, GoalRejection, PlanStarted, TooClose
from ..goals import Feedback, GoalHandle, GoalStatus, MoveResult
from ..params import ParamSet
from .clock import SimClock
from .envelope import Envelope
from .guard import check_goal, margin_of

__all__ = ("LESSON_TOLERANCE", "GoalRequest", "Supervisor")

log = logging.getLogger("arm_async.arm_mover")

#: The lesson's ``at_goal`` tolerance [rad], for ``MoveResult.lesson_time_elapsed``.
LESSON_TOLERANCE = 0.05

Measure = Callable[[], tuple[tuple[float, ...], tuple[float, ...]]]
Emit = Callable[[PlanStarted | GoalChanged], None]


class GoalRequest:
    """A validated, clamped goal on its way to the stepping task (not yet accepted)."""

    __slots__ = ("clamped", "decided", "error", "handle", "id", "params", "requested", "speed", "target", "withdrawn")

    def __init__(
        self,
        goal_id: int,
        requested: tuple[float, ...],
        target: tuple[float, ...],
        clamped: tuple[bool, ...],
        speed: float,
        params: ParamSet,
    ) -> None:
        self.id = goal_id
        self.requested = requested
        self.target = target
        self.clamped = clamped
        self.speed = speed
        self.params = params
        self.decided = anyio.Event()
        self.handle: GoalHandle | None = None
        self.error: Exception | None = None
        self.withdrawn = False
        """Set by the sender when it stopped waiting before the decision: never start it."""

    def withdraw(self, error: Exception) -> bool:
        """Never start this goal: decide it as ``error`` now, unless the stepping task has decided
        it already (then cancel it, when it was accepted). Returns whether it was withdrawn."""
        if self.decided.is_set():
            if self.handle is not None:
                self.handle.cancel()
            return False
        self.withdrawn = True
        self.error = error
        self.decided.set()
        return True


class Phase(enum.Enum):
    """What the active goal's reference is doing."""

    MOVING = "moving"
    BRAKING = "braking"


class _Active:
    __slots__ = ("announced", "end_tick", "goal_time", "goal_tolerance", "handle", "lesson_elapsed", "path_tolerance",
                 "phase", "progress", "stopped")

    def __init__(self, handle: GoalHandle, params: ParamSet, end_tick: int) -> None:
        self.announced = False
        self.handle = handle
        values = params.values  # read once: the goal's tolerances never change
        self.path_tolerance = float(values["path_tolerance"])  # type: ignore[arg-type]
        self.goal_tolerance = float(values["goal_tolerance"])  # type: ignore[arg-type]
        self.stopped = float(values["stopped_velocity"])  # type: ignore[arg-type]
        self.goal_time = float(values["goal_time_tolerance"])  # type: ignore[arg-type]
        self.end_tick = end_tick
        self.phase = Phase.MOVING
        self.progress = 0.0
        self.lesson_elapsed: float | None = None


class Supervisor:
    """Goals of one arm; driven by the stepping task between batches."""

    def __init__(self, clock: SimClock, envelope: Envelope, measure: Measure, emit: Emit,
                 wake: Callable[[], None] = lambda: None,
                 reject: Callable[[GoalRejection], None] = lambda event: None) -> None:
        self._clock = clock
        self._reject = reject  # the observers' on_rejection
        self._wake = wake  # a goal's cancel() wakes the stepping task: the brake starts at the next tick
        self._envelope = envelope
        self._measure = measure
        self._emit = emit
        self._pending: deque[GoalRequest] = deque()
        self._active: _Active | None = None

    # -- from other tasks ------------------------------------------------------------------------

    def submit(self, request: GoalRequest) -> None:
        """Queue ``request``; it is decided at the next tick boundary."""
        self._pending.append(request)

    # -- from the stepping task ------------------------------------------------------------------

    @property
    def active(self) -> GoalHandle | None:
        """The goal executing or canceling, if any."""
        return None if self._active is None else self._active.handle

    @property
    def busy(self) -> bool:
        """Whether a request waits or a goal is active."""
        return bool(self._pending) or self._active is not None

    @property
    def next_tick(self) -> int | None:
        """The tick a batch must stop at for the active goal (its plan's end), or None."""
        active = self._active
        if active is None:
            return None
        return max(active.end_tick, self._clock.tick + 1)

    def apply(self) -> bool:
        """Decide queued requests and start the brake of a goal canceled since the last tick.

        Returns whether any waiting task was woken.
        """
        woke = False
        while self._pending:
            request = self._pending.popleft()
            if not request.withdrawn:
                self._decide(request)
                woke = True
        active = self._active
        if active is not None and active.handle.status is GoalStatus.CANCELING and active.phase is Phase.MOVING:
            self._brake(active, "canceled")
        return woke

    def _announce_cancel(self, active: _Active) -> None:
        """Tell observers, once, that the goal turned CANCELING (its owner did it at once)."""
        if not active.announced:
            active.announced = True
            self._emit(GoalChanged(self._clock.tick, active.handle.id, GoalStatus.CANCELING, "cancel requested"))

    def _decide(self, request: GoalRequest) -> None:
        ps, clock = request.params, self._clock
        too_close: TooClose | None = None
        try:
            motion = self._envelope.plan_goal(request.target, ps.limits, ps.zone, request.speed)
        except TrajectoryError as exc:
            request.error = GoalRejected(f"goal #{request.id} to {request.target} cannot be planned: {exc}")
        else:
            if motion.plan.leaves_zone:
                request.error = GoalRejected(
                    f"goal #{request.id}: the arm is moving too fast toward a bound of this goal's safe "
                    "zone to stop inside it; retry once it has slowed down (the current motion goes on)"
                )
            elif (hit := check_goal(self._envelope, motion, ps)) is not None:  # rule 8, beside rule 3
                request.error = GoalRejected(f"goal #{request.id} to {request.target} breaks Safety rule 8: "
                                             f"{hit.describe(margin_of(ps))}; the current motion goes on")
                guard = self._envelope.guard
                too_close = guard.clearance.too_close(hit, margin_of(ps)) if guard is not None else None
        if request.error is not None:
            log.warning("%s", request.error, extra={"sim_time": clock.time})
            self._reject(GoalRejection(clock.tick, request.id, request.target, str(request.error), too_close))
            request.decided.set()
            return
        handle = GoalHandle(
            request.id, request.requested, request.target, request.clamped, request.speed, ps,
            clock.time, motion.plan.duration,
        )
        handle._on_cancel = self._wake
        if self._active is not None:
            self.preempt(f"preempted by goal #{request.id}")
        plan = self._envelope.start(motion)
        self._emit(PlanStarted(clock.tick, Cause.GOAL, plan.kind, request.id, ps, request.speed, plan.target,
                               self._envelope.limits, self._envelope.allowed))
        self._active = _Active(handle, ps, clock.tick + self._envelope.stepper.ticks_remaining)
        q, _ = self._measure()
        if max([abs(a - b) for a, b in zip(q, handle.target, strict=True)]) <= LESSON_TOLERANCE:
            self._active.lesson_elapsed = 0.0  # already there: the lesson's at_goal holds at once
        handle._transition(GoalStatus.EXECUTING)
        self._emit(GoalChanged(clock.tick, handle.id, GoalStatus.EXECUTING, "accepted"))
        request.handle = handle
        request.decided.set()

    def _brake(self, active: _Active, why: str) -> None:
        if active.handle.status is GoalStatus.CANCELING:
            self._announce_cancel(active)
        stepper = self._envelope.stepper
        duration = active.handle.planned_duration
        active.progress = 1.0 if duration <= 0 else min(max(1.0 - stepper.remaining / duration, 0.0), 1.0)
        plan = self._envelope.brake()
        active.phase = Phase.BRAKING
        active.end_tick = self._clock.tick + stepper.ticks_remaining
        self._emit(PlanStarted(self._clock.tick, Cause.BRAKE, plan.kind, active.handle.id, None, 1.0, plan.target,
                               self._envelope.limits, self._envelope.allowed, why))

    def preempt(self, message: str) -> None:
        """End the active goal because something else takes over the arm: PREEMPTED, or
        CANCELED when a cancel had been requested (that is what its owner asked for)."""
        active = self._active
        if active is None:
            return
        if active.handle.status is GoalStatus.CANCELING:
            self._end(GoalStatus.CANCELED, f"canceled; {message} before it stopped")
        else:
            self._end(GoalStatus.PREEMPTED, message)

    def supervise(self, q: list[float], qd: list[float], desired: list[float], publish: bool) -> bool:
        """Publish feedback (when ``publish``) and end the active goal if its time has come.

        ``q``, ``qd``: the measured joints [rad, rad/s]; ``desired``: the reference position of the
        tick just stepped [rad]. Returns whether a waiting task was woken (the goal ended).
        """
        active = self._active
        if active is None:
            return False
        handle, clock = active.handle, self._clock
        error = max([abs(a - b) for a, b in zip(q, desired, strict=True)])
        status = handle.status
        if publish:
            if (active.lesson_elapsed is None
                    and max([abs(a - b) for a, b in zip(q, handle.target, strict=True)]) <= LESSON_TOLERANCE):
                active.lesson_elapsed = clock.time - handle.accepted_at
            if handle._feedback.subscribed:  # (made only for somebody who listens)
                remaining = self._envelope.stepper.remaining
                if active.phase is Phase.MOVING:
                    duration = handle.planned_duration
                    progress = 1.0 if duration <= 0 else min(max(1.0 - remaining / duration, 0.0), 1.0)
                else:
                    progress = active.progress
                handle._feedback.publish(
                    Feedback(clock.time, status, tuple(q), tuple(qd), tuple(desired), error, progress, remaining)
                )
        late = clock.tick - active.end_tick
        if status is GoalStatus.EXECUTING:
            if late < 0:  # moving: only an obstruction can end it
                if error > active.path_tolerance:
                    joint = max(range(len(q)), key=lambda i: abs(q[i] - desired[i]))
                    self.abort(
                        f"tracking error {error:.4f} rad on joint {joint + 1} exceeds path_tolerance "
                        f"{active.path_tolerance:g} rad: the arm is obstructed"
                    )
                    return True
                return False
            still = max([abs(v) for v in qd]) <= active.stopped
            if still and max([abs(a - b) for a, b in zip(q, handle.target, strict=True)]) <= active.goal_tolerance:
                self._end(GoalStatus.SUCCEEDED, "reached the target")
                return True
            if late * clock.dt > active.goal_time:
                self.abort(
                    f"not within goal_tolerance {active.goal_tolerance:g} rad of {handle.target} "
                    f"{active.goal_time:g} s after the planned end (at {tuple(q)})"
                )
                return True
        elif active.phase is Phase.BRAKING and late >= 0 and (
            max([abs(v) for v in qd]) <= active.stopped or late * clock.dt > active.goal_time
        ):
            self._end(GoalStatus.CANCELED, f"canceled; braked to a stop at {tuple(q)}")
            return True
        return False

    def abort(self, message: str) -> None:
        """Brake and end the active goal ABORTED (obstructed, late)."""
        active = self._active
        if active is None:
            return
        if active.phase is Phase.MOVING:
            self._brake(active, "abort")
        self._end(GoalStatus.ABORTED, message)

    def fail(self, message: str) -> None:
        """End the active goal ABORTED without braking (the physics is gone)."""
        if self._active is not None:
            self._end(GoalStatus.ABORTED, message)

    def cancel_all(self) -> None:
        """Cancel the active goal (the arm is closing)."""
        if self._active is not None:
            self._active.handle.cancel()

    def reject_pending(self, error: Exception) -> bool:
        """Decide every queued request as ``error`` (the arm is closing or failed)."""
        woke = bool(self._pending)
        while self._pending:
            request = self._pending.popleft()
            request.error = error
            request.decided.set()
        return woke

    def _end(self, status: GoalStatus, message: str) -> None:
        active, self._active = self._active, None
        assert active is not None
        if active.handle.status is GoalStatus.CANCELING:
            self._announce_cancel(active)
        handle, clock = active.handle, self._clock
        q, _ = self._measure()
        result = MoveResult(
            goal_id=handle.id,
            status=status,
            requested=handle.requested,
            target=handle.target,
            clamped=handle.clamped,
            position=q,
            time_elapsed=clock.time - handle.accepted_at,
            planned_duration=handle.planned_duration,
            message=message,
            lesson_time_elapsed=active.lesson_elapsed,
        )
        log.debug("goal #%d %s: %s", handle.id, status.name, message, extra={"sim_time": clock.time})
        handle._finish(result)
        self._emit(GoalChanged(clock.tick, handle.id, status, message))
