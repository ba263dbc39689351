"""The safe_move action's goal handle, feedback and result.

A goal's life follows ROS 2's action goal state machine (rcl's ``goal_state_machine``):

* ACCEPTED → EXECUTING or CANCELING
* EXECUTING → CANCELING, SUCCEEDED or ABORTED
* CANCELING → SUCCEEDED, ABORTED or CANCELED

plus one terminal status of our own, PREEMPTED (EXECUTING or CANCELING → PREEMPTED; ROS 1's
actionlib had it): a newer goal or a joint command took over the arm. On a ROS-facing wire it maps
to ROS 2's ABORTED. A goal that was canceled and then preempted before it stopped ends CANCELED:
that is what its owner asked for. Any other transition is a bug and raises ``RuntimeError``.

``Arm.start_move`` returns the handle once the goal is accepted and executing; a goal that cannot
be planned is never accepted (``GoalRejected``). The stepping task drives every transition but
one: ``cancel()``, which turns the status to CANCELING at once.
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import anyio

from .topics import Subscription, Topic

__all__ = ("TRANSITIONS", "Feedback", "GoalHandle", "GoalStatus", "MoveResult")


class GoalStatus(enum.Enum):
    """Where a goal is in its life; the last four are terminal."""

    ACCEPTED = "accepted"
    EXECUTING = "executing"
    CANCELING = "canceling"
    SUCCEEDED = "succeeded"
    CANCELED = "canceled"
    ABORTED = "aborted"
    PREEMPTED = "preempted"

    @property
    def terminal(self) -> bool:
        """Whether the goal has ended."""
        return self in _TERMINAL


_TERMINAL = frozenset({GoalStatus.SUCCEEDED, GoalStatus.CANCELED, GoalStatus.ABORTED, GoalStatus.PREEMPTED})

#: Every allowed status change (rcl's goal state machine, plus PREEMPTED).
TRANSITIONS: Mapping[GoalStatus, frozenset[GoalStatus]] = {
    GoalStatus.ACCEPTED: frozenset({GoalStatus.EXECUTING, GoalStatus.CANCELING}),
    GoalStatus.EXECUTING: frozenset(
        {GoalStatus.CANCELING, GoalStatus.SUCCEEDED, GoalStatus.ABORTED, GoalStatus.PREEMPTED}
    ),
    GoalStatus.CANCELING: frozenset(
        {GoalStatus.SUCCEEDED, GoalStatus.ABORTED, GoalStatus.CANCELED, GoalStatus.PREEMPTED}
    ),
}


@dataclass(frozen=True, slots=True)
class MoveResult:
    """How a goal ended (the lesson's ``GoToPositionResponse``, and much more).

    Tuples have one value per joint, in ``Arm.joint_names`` order.

    Attributes:
        goal_id: The goal's number on this arm.
        status: The terminal status.
        requested: The target as requested [rad].
        target: The target after clamping into the safe zone [rad].
        clamped: Per joint, whether the request was clamped.
        position: Measured joint angles when the goal ended [rad].
        time_elapsed: Sim time from acceptance to the end [s]: the end is when every joint is
            within ``goal_tolerance`` of the target and slower than ``stopped_velocity``.
        planned_duration: Duration of the time-optimal plan at the start [s].
        message: Why it ended this way (the abort reason, the preempting goal, ...).
        lesson_time_elapsed: The lesson's own ``time_elapsed`` [s]: from acceptance to the first
            50 Hz joint state with every joint within 0.05 rad of the target (its ``at_goal``), or
            None when that never happened before the goal ended.
    """

    goal_id: int
    status: GoalStatus
    requested: tuple[float, ...]
    target: tuple[float, ...]
    clamped: tuple[bool, ...]
    position: tuple[float, ...]
    time_elapsed: float
    planned_duration: float
    message: str
    lesson_time_elapsed: float | None = None

    @property
    def succeeded(self) -> bool:
        """Whether the arm reached the target."""
        return self.status is GoalStatus.SUCCEEDED


@dataclass(frozen=True, slots=True)
class Feedback:
    """Progress of a goal, published at the joint-state rate while it executes or cancels.

    Attributes:
        stamp: Sim time [s].
        status: EXECUTING or CANCELING.
        position: Measured joint angles [rad].
        velocity: Measured joint velocities [rad/s].
        desired: Commanded joint angles at this instant [rad].
        tracking_error: Largest |measured - desired| over the joints [rad].
        progress: Fraction of the move's planned duration elapsed, in [0, 1]; while CANCELING it
            stays at the fraction reached when the brake began.
        time_remaining: Time left in the plan being followed [s] (the brake's, while CANCELING).
    """

    stamp: float
    status: GoalStatus
    position: tuple[float, ...]
    velocity: tuple[float, ...]
    desired: tuple[float, ...]
    tracking_error: float
    progress: float
    time_remaining: float


class GoalHandle:
    """A safe_move goal, returned by ``Arm.start_move`` once accepted and executing.

    ``cancel()`` is synchronous and harmless after the end; ``await wait()`` returns the
    ``MoveResult`` whatever the outcome; ``feedback()`` iterates until the goal ends.

    Attributes:
        id: The goal's number on this arm.
        requested: Target as requested [rad].
        target: Target after clamping [rad].
        clamped: Per joint, whether the request was clamped.
        speed: Fraction of the kinematic limits the goal uses.
        params: The parameter snapshot the goal obeys (read once, when ``start_move`` was called).
        accepted_at: Sim time of acceptance [s].
        planned_duration: Duration of the plan the goal started with [s].
    """

    def __init__(
        self,
        goal_id: int,
        requested: tuple[float, ...],
        target: tuple[float, ...],
        clamped: tuple[bool, ...],
        speed: float,
        params: object,
        accepted_at: float,
        planned_duration: float,
    ) -> None:
        self.id = goal_id
        self.requested = requested
        self.target = target
        self.clamped = clamped
        self.speed = speed
        self.params = params
        self.accepted_at = accepted_at
        self.planned_duration = planned_duration
        self._status = GoalStatus.ACCEPTED
        self._result: MoveResult | None = None
        self._done = anyio.Event()
        self._feedback: Topic[Feedback] = Topic(f"goal {goal_id} feedback")
        self._on_cancel: Callable[[], None] | None = None  # wakes the stepping task (set by the supervisor)

    def __repr__(self) -> str:
        return f"<GoalHandle #{self.id} {self._status.name} target={self.target}>"

    @property
    def status(self) -> GoalStatus:
        """Current status."""
        return self._status

    @property
    def done(self) -> bool:
        """Whether the goal has reached a terminal status."""
        return self._result is not None

    @property
    def result(self) -> MoveResult | None:
        """The result once the goal has ended, else None."""
        return self._result

    def cancel(self) -> bool:
        """Ask the arm to brake and end this goal CANCELED.

        The status turns CANCELING at once; the brake starts at the next control tick. Returns
        True when this call requested the cancel, False when the goal had already ended or a
        cancel was already requested (like ``asyncio.Task.cancel``).
        """
        if self._status in (GoalStatus.ACCEPTED, GoalStatus.EXECUTING):
            self._transition(GoalStatus.CANCELING)
            if self._on_cancel is not None:
                self._on_cancel()
            return True
        return False

    async def wait(self) -> MoveResult:
        """Wait for the goal to end; never raises for an outcome."""
        await self._done.wait()
        assert self._result is not None
        return self._result

    def feedback(self, queue_size: int = 10) -> Subscription[Feedback]:
        """Feedback until the goal ends (drop-oldest queue of ``queue_size``)."""
        return self._feedback.subscribe(queue_size)

    # -- driven by the stepping task ------------------------------------------------------------

    def _transition(self, status: GoalStatus) -> None:
        if status not in TRANSITIONS.get(self._status, ()):
            raise RuntimeError(f"goal #{self.id}: {self._status.name} -> {status.name} is not a goal transition")
        self._status = status

    def _finish(self, result: MoveResult) -> None:
        self._transition(result.status)
        self._result = result
        self._done.set()
        self._feedback.close()
