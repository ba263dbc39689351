"""The request queue: what other tasks ask the stepping task for, and how it applies at a tick boundary.

Other tasks reach the stepping task only through synchronous, non-blocking calls that queue a
request and wake it (``Waker.wake``): a goal (``submit_goal``), a streamed joint command
(``submit_command``) or a call in the simulation (``submit_call``; the stepping task runs it, since
only it touches ``MjData``). At the next tick boundary the stepping task applies them in the order
they came (``apply``): a goal preempts a command stream, a command preempts a goal. Once the arm is
closing, goals still queued are rejected and the arm brakes to a stop.
"""

from __future__ import annotations

import enum
from collections import deque
from collections.abc import Callable
from typing import Any

import anyio

from .._mujoco import mujoco
from ..errors import ArmClosed
from ..events import Cause, PlanStarted
from ..params import Params
from .clock import SimClock
from .envelope import Envelope
from .follower import Follower
from .supervisor import GoalRequest, Supervisor

__all__ = ("Call", "RequestKind", "Requests")


class RequestKind(enum.Enum):
    """What another task asked the stepping task for."""

    GOAL = "goal"
    COMMAND = "command"


class Call:
    """``fn(model, data)`` to run in the stepping task (``Arm.call_in_sim``)."""

    __slots__ = ("error", "event", "fn", "result")

    def __init__(self, fn: Callable[[mujoco.MjModel, mujoco.MjData], Any]) -> None:
        self.fn = fn
        self.event = anyio.Event()
        self.result: Any = None
        self.error: BaseException | None = None


class Requests:
    """The queue of one arm's goals, commands and calls, until the next tick boundary.

    Args:
        check_open: Raises when the arm takes no more requests (the fault, or ``ArmClosed``).
        wake: Wakes the stepping task (a realtime arm applies the request at once).
        emit: Hands the stepping task's events to the observers.
    """

    __slots__ = ("_calls", "_check_open", "_clock", "_emit", "_goal_ids", "_requests", "_wake", "envelope",
                 "follower", "params", "supervisor")

    def __init__(self, clock: SimClock, params: Params, envelope: Envelope, supervisor: Supervisor,
                 follower: Follower, *, check_open: Callable[[], None], wake: Callable[[], None],
                 emit: Callable[[PlanStarted], None]) -> None:
        self._clock = clock
        self.params = params
        self.envelope = envelope
        self.supervisor = supervisor
        self.follower = follower
        self._check_open = check_open
        self._wake = wake
        self._emit = emit
        self._requests: deque[tuple[RequestKind, Any]] = deque()
        self._calls: list[Call] = []
        self._goal_ids = 0

    # -- from other tasks (synchronous, non-blocking) ------------------------------------------

    def next_goal_id(self) -> int:
        """A new goal's id (1, 2, ...)."""
        self._goal_ids += 1
        return self._goal_ids

    def submit_goal(self, request: GoalRequest) -> None:
        """Queue a goal; it is decided (and started, preempting any goal) at the next tick."""
        self._check_open()
        self._requests.append((RequestKind.GOAL, request))
        self._wake()

    def submit_command(self, target: tuple[float, ...]) -> None:
        """Queue a streamed position target; it preempts any goal at the next tick. Raises the
        previous command's planning failure, if one has not been raised yet."""
        self._check_open()
        error = self.follower.take_error()
        if error is not None:
            raise error
        self._requests.append((RequestKind.COMMAND, target))
        self._wake()

    def submit_call(self, fn: Callable[[mujoco.MjModel, mujoco.MjData], Any]) -> Call:
        """Queue ``fn(model, data)`` to run in the stepping task at the next tick boundary."""
        self._check_open()
        call = Call(fn)
        self._calls.append(call)
        self._wake()
        return call

    # -- at tick boundaries (the stepping task) --------------------------------------------------

    def take_calls(self) -> list[Call]:
        """The calls queued since the last boundary, for the stepping task to run now."""
        calls: list[Call] = []
        if self._calls:
            calls, self._calls = self._calls, []
        return calls

    def apply(self, closing: bool) -> bool:
        """Apply the goals and commands queued since the last boundary (``closing``: reject the
        goals, cancel every goal and brake); returns whether a waiting task was woken."""
        woke = False
        tick = self._clock.tick
        supervisor, follower, envelope = self.supervisor, self.follower, self.envelope
        if closing:  # what arrived before the block ended, but after it began to end
            closing_error = ArmClosed("the arm is closing: its open_arm block has ended")
            for kind, payload in self._requests:
                if kind is RequestKind.GOAL:
                    supervisor.submit(payload)
            self._requests.clear()
            woke = supervisor.reject_pending(closing_error) or woke
        while self._requests:
            kind, payload = self._requests.popleft()
            if kind is RequestKind.GOAL:
                supervisor.submit(payload)
                woke = supervisor.apply() or woke
                if supervisor.active is not None:
                    follower.stop()
            else:
                supervisor.preempt("preempted by a joint command")
                self._note(follower.follow(tick, payload, self.params.snapshot(), envelope))
        woke = supervisor.apply() or woke
        if follower.active:
            self._note(follower.check_stopped(tick, self.params.snapshot(), envelope))
        if closing:
            supervisor.cancel_all()
            woke = supervisor.apply() or woke
            if follower.active:
                follower.stop()
                self._note(self._brake("shutdown"))
        return woke

    def _note(self, event: PlanStarted | None) -> None:
        if event is not None:
            self._emit(event)

    def _brake(self, why: str) -> PlanStarted:
        plan = self.envelope.brake()
        env = self.envelope
        return PlanStarted(self._clock.tick, Cause.BRAKE, plan.kind, None, None, 1.0, plan.target, env.limits,
                           env.allowed, why)

    def close(self, error: BaseException) -> None:
        """The stepping task has ended: every goal and call still queued fails with ``error``."""
        for kind, payload in self._requests:
            if kind is RequestKind.GOAL:
                self.supervisor.submit(payload)
        self._requests.clear()
        self.supervisor.reject_pending(error if isinstance(error, Exception) else ArmClosed(str(error)))
        self.supervisor.fail(f"the arm stopped: {error}")
        for call in self._calls:
            call.error = error
            call.event.set()
        self._calls.clear()
