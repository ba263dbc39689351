"""What a ``RemoteArm`` hands out to wait on the served arm: a ``RemoteGoalHandle`` (one goal) and a
``RemoteCancelScope`` (a sim-time deadline), the ``GoalHandle`` and ``SimCancelScope`` of ``Arm``
over the wire.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._scopes import DeadlineScope
from ..goals import TRANSITIONS, GoalHandle, GoalStatus, MoveResult
from ..params import ParamSet
from ._streams import LossTopic

if TYPE_CHECKING:
    from . import wire
    from ._clock import HeardClock
    from ._link import Link

__all__ = ("RemoteCancelScope", "RemoteGoalHandle")


class RemoteGoalHandle(GoalHandle):
    """A goal on a served arm: the ``GoalHandle`` of ``Arm``, over the wire.

    ``cancel()`` turns the status CANCELING at once and sends the cancel (the server brakes at its
    next tick); ``wait()`` returns the result, or raises ``ConnectionLost`` if the server went away
    first. ``goal_id`` is the goal's id on the wire (a UUID, as ROS 2's).
    """

    def __init__(self, link: Link, accepted: wire.Accepted) -> None:
        super().__init__(accepted.id, accepted.requested, accepted.target, accepted.clamped, accepted.speed,
                         ParamSet(accepted.params), accepted.accepted_at, accepted.planned_duration)
        self.goal_id = accepted.goal_id
        self._link = link
        self._error: BaseException | None = None
        self._feedback = LossTopic(f"goal {accepted.id} feedback")
        self._transition(GoalStatus.EXECUTING)

    def __repr__(self) -> str:
        return f"<RemoteGoalHandle #{self.id} {self._status.name} target={self.target}>"

    def cancel(self) -> bool:
        """Ask the served arm to brake and end this goal CANCELED (see ``GoalHandle.cancel``)."""
        requested = super().cancel()
        if requested:
            self._link.send_cancel(self.goal_id)
        return requested

    async def wait(self) -> MoveResult:
        """Wait for the goal to end; never raises for an outcome, raises ``ConnectionLost`` when the
        server went away before it ended."""
        await self._done.wait()
        if self._result is None:
            assert self._error is not None
            raise self._error
        return self._result

    def _update(self, status: GoalStatus) -> None:
        """A status the server announced (a cancel from elsewhere): applied when it is a step forward."""
        if not status.terminal and status in TRANSITIONS.get(self._status, ()):
            self._transition(status)

    def _end(self, result: MoveResult) -> None:
        if self.done or self._error is not None:
            return
        if result.status not in TRANSITIONS.get(self._status, ()):  # a CANCELING we did not hear of
            self._transition(GoalStatus.CANCELING)
        self._finish(result)

    def _lose(self, error: BaseException) -> None:
        if self.done or self._error is not None:
            return
        self._error = error
        self._feedback.close_with(error)  # type: ignore[attr-defined]
        self._done.set()


class RemoteCancelScope(DeadlineScope):
    """A cancel scope cancelled when the served arm's sim time reaches ``deadline`` [s], as this
    client hears it: on the first joint state stamped at or after it (they come every 20 ms of sim
    time). ``RemoteArm.move_on_after`` and friends; used like anyio's ``move_on_after``."""

    def __init__(self, clock: HeardClock, deadline: float, *, fail: bool) -> None:
        super().__init__(fail=fail)
        self._clock = clock
        self.deadline = deadline
        """The deadline [sim s]."""
        self._fired = False

    def _deadline(self) -> float:
        return self.deadline

    def _fire(self) -> None:
        self._fired = True
        self._scope.cancel()

    def _arm(self) -> None:
        if self._clock.time >= self.deadline:
            self._fire()
        else:
            self._clock.deadlines.add(self)

    def _disarm(self) -> bool:
        self._clock.deadlines.discard(self)
        return self._fired
