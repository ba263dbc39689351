"""The safe_move action's goal handle, feedback and result.

A goal moves through ``GoalStatus``: ACCEPTED (validated, queued), EXECUTING (its trajectory is
running), CANCELING (braking after ``cancel()``), then exactly one terminal status: SUCCEEDED,
CANCELED, ABORTED or PREEMPTED. The stepping task drives every transition; users only read the
handle, wait for it, iterate its feedback and ``cancel()`` it.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import anyio

from .topics import Subscription, Topic

__all__ = ("Feedback", "GoalHandle", "GoalStatus", "MoveResult")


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


@dataclass(frozen=True, slots=True)
class MoveResult:
    """How a goal ended (the lesson's ``GoToPositionResponse``, and much more).

    Attributes:
        goal_id: The goal's number on this arm.
        status: The terminal status.
        requested: The target as requested [rad].
        target: The target after clamping into the safe zone [rad].
        clamped: Per joint, whether the request was clamped.
        position: Measured joint angles when the goal ended [rad].
        time_elapsed: Sim time from acceptance to the end [s] (the lesson's response).
        planned_duration: Duration of the time-optimal plan at the start [s] (0 if never started).
        message: Why it ended this way (the abort reason, the preempting goal, ...).
    """

    goal_id: int
    status: GoalStatus
    requested: tuple[float, float]
    target: tuple[float, float]
    clamped: tuple[bool, bool]
    position: tuple[float, float]
    time_elapsed: float
    planned_duration: float
    message: str

    @property
    def succeeded(self) -> bool:
        """Whether the arm reached the target."""
        return self.status is GoalStatus.SUCCEEDED


@dataclass(frozen=True, slots=True)
class Feedback:
    """Progress of an executing goal, published at the joint-state rate.

    Attributes:
        stamp: Sim time [s].
        status: EXECUTING or CANCELING.
        position: Measured joint angles [rad].
        velocity: Measured joint velocities [rad/s].
        desired: Commanded joint angles at this instant [rad].
        tracking_error: Largest |measured - desired| over the joints [rad].
        progress: Fraction of the plan's duration elapsed, in [0, 1].
        time_remaining: Plan time left [s].
    """

    stamp: float
    status: GoalStatus
    position: tuple[float, float]
    velocity: tuple[float, float]
    desired: tuple[float, float]
    tracking_error: float
    progress: float
    time_remaining: float


class GoalHandle:
    """A safe_move goal, returned by ``Arm.start_move`` once accepted.

    ``cancel()`` is synchronous and harmless after the end; ``await wait()`` returns the
    ``MoveResult`` whatever the outcome; ``feedback()`` iterates until the goal ends.
    """

    def __init__(
        self,
        goal_id: int,
        requested: tuple[float, float],
        target: tuple[float, float],
        clamped: tuple[bool, bool],
        speed: float,
        accepted_at: float,
    ) -> None:
        self.id = goal_id
        self.requested = requested
        self.target = target
        self.clamped = clamped
        self.speed = speed
        self.accepted_at = accepted_at
        """Sim time of acceptance [s]."""
        self.planned_duration = 0.0
        """Duration of the plan the goal started with [s]; 0 until it starts."""
        self._status = GoalStatus.ACCEPTED
        self._result: MoveResult | None = None
        self._done = anyio.Event()
        self._started = anyio.Event()
        self._feedback: Topic[Feedback] = Topic(f"goal {goal_id} feedback")
        self.cancel_requested = False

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

    def cancel(self) -> None:
        """Ask the arm to brake and end this goal CANCELED (sync, idempotent, harmless when done)."""
        if self._result is None:
            self.cancel_requested = True

    async def wait(self) -> MoveResult:
        """Wait for the goal to end; never raises for an outcome."""
        await self._done.wait()
        assert self._result is not None
        return self._result

    def feedback(self, queue_size: int = 10) -> Subscription[Feedback]:
        """Feedback until the goal ends (drop-oldest queue of ``queue_size``)."""
        return self._feedback.subscribe(queue_size)

    # -- driven by the stepping task ------------------------------------------------------------

    def _set_status(self, status: GoalStatus) -> None:
        self._status = status
        if status is not GoalStatus.ACCEPTED:
            self._started.set()

    def _finish(self, result: MoveResult) -> None:
        self._status = result.status
        self._result = result
        self._started.set()
        self._done.set()
        self._feedback.close()
