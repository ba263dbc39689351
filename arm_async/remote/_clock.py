"""The served arm's sim time as a client hears it, and the sim-time cancel scopes waiting for it.

A client has no clock of the arm's: it takes the latest stamp heard from the server (joint states,
feedback, replies) for the arm's time, and fires a ``RemoteCancelScope`` on the first joint state
stamped at or after its deadline.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .handles import RemoteCancelScope

__all__ = ("HeardClock",)


class HeardClock:
    """The latest sim time [s] heard from the server, and the cancel scopes armed on it."""

    __slots__ = ("deadlines", "time")

    def __init__(self) -> None:
        self.time = 0.0
        """The latest stamp heard [sim s]."""
        self.deadlines: set[RemoteCancelScope] = set()

    def saw(self, stamp: float) -> None:
        """A stamp [sim s] heard from the server: the time moves forward to it, never back."""
        self.time = max(self.time, stamp)

    def fire_due(self) -> None:
        """Cancel the scopes whose deadline has come (on each joint state)."""
        if self.deadlines:
            for scope in [d for d in self.deadlines if d.deadline <= self.time]:
                self.deadlines.discard(scope)
                scope._fire()
