"""The observers of one arm (``Arm.add_observer``) and the calls that reach them.

An observer sees every change of plan or of goal status (``on_event``, from the stepping task at
a tick boundary), every goal rejected there (``on_rejection``, optional), every ``start_move``
call (``on_request``, optional, from the caller's task, before the goal is decided) and every
control tick (``on_tick``: the servo module's tick loop
calls it, as it steps each tick). Observers run inside the stepping task and must be quick; one
that raises stops the arm (see ``arm_async.events``).
"""

from __future__ import annotations

from collections.abc import Callable

from trajectories import State

from ..events import GoalChanged, GoalRejection, GoalRequested, Observer, PlanStarted
from ..params import ParamSet

__all__ = ("Observers",)


class Observers:
    """The observers attached now, in the order they were attached."""

    __slots__ = ("members",)

    def __init__(self) -> None:
        self.members: list[Observer] = []
        """The observers, read by the stepping task's tick loop (empty: the fast path)."""

    def add(self, observer: Observer, tick: int, reference: State, params: ParamSet) -> Callable[[], None]:
        """Attach ``observer`` from now on (told ``tick``, the ``reference`` and the live
        ``params``); returns the function that detaches it."""
        self.members.append(observer)
        observer.on_attach(tick, reference, params)

        def remove() -> None:
            if observer in self.members:
                self.members.remove(observer)

        return remove

    def notify_request(self, request: GoalRequested) -> None:
        """Tell observers with ``on_request`` about a ``start_move`` call, from the caller's task."""
        for observer in list(self.members):
            on_request = getattr(observer, "on_request", None)
            if on_request is not None:
                on_request(request)

    def notify_rejection(self, event: GoalRejection) -> None:
        """Tell observers with ``on_rejection`` that a goal was rejected (from the stepping task)."""
        for observer in list(self.members):
            on_rejection = getattr(observer, "on_rejection", None)
            if on_rejection is not None:
                on_rejection(event)

    def emit(self, event: PlanStarted | GoalChanged) -> None:
        """Hand ``event`` to every observer (from the stepping task)."""
        for observer in self.members:
            observer.on_event(event)
