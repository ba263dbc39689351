"""This client's goals on a served arm, from the ``send_goal`` that starts one to the result that
ends it: their handles by goal id, the cancels the client owes them, and their end when the
connection is lost.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import anyio

from . import wire
from ._link import FOREVER
from .errors import ConnectionLost, ProtocolError
from .handles import RemoteGoalHandle

if TYPE_CHECKING:
    from . import _zenoh
    from ._clock import HeardClock
    from ._link import Link

__all__ = ("Goals",)


class Goals:
    """The goals this client sent over ``link`` (``handles``, by goal id); every stamp moves ``clock``."""

    def __init__(self, link: Link, clock: HeardClock) -> None:
        self._link = link
        self._clock = clock
        self.handles: dict[str, RemoteGoalHandle] = {}

    async def send(self, goal_id: str, payload: bytes, n: int) -> RemoteGoalHandle:
        """Send the goal ``payload`` (of ``n`` joints); its handle once the served arm has accepted it
        and it executes, its result asked for at once. Cancelled meanwhile, it cancels the goal."""
        try:
            data = await self._link.request(self._link.keys.send_goal, payload, "start_move")
        except anyio.get_cancelled_exc_class():
            if self._link.lost is None and not self._link.closed:
                self._link.send_cancel(goal_id)  # it may have been accepted meanwhile
            raise
        accepted = wire.decode_accepted(data, n)
        self._clock.saw(accepted.stamp)
        # The connection may have been lost or closed while the reply was handed over: no handle
        # then (``lose`` has ended the others already; the server cancels an orphaned goal).
        self._link.check()
        handle = RemoteGoalHandle(self._link, accepted)
        self.handles[goal_id] = handle
        # The result is asked for right after start_move returns (sending a query costs about
        # 0.2 ms of this thread): the server keeps the result of a goal that ended meanwhile.
        assert self._link.bridge is not None
        if not self._link.bridge.post(self._fetch_result, handle, n, 3):  # (closed since: its replies would be dropped)
            handle._lose(self._link.lost or ConnectionLost(
                f"the connection to {self._link.keys.prefix} closed before goal #{handle.id}'s result was asked for"))
        return handle

    async def cancel_running(self, wait: float) -> None:
        """Cancel the goals still running and wait at most ``wait`` [s] of wall time for their results."""
        running = [h for h in self.handles.values() if not h.done]
        if self._link.lost is None and running:
            for handle in running:
                handle.cancel()
            with anyio.move_on_after(wait):
                for handle in running:
                    await handle._done.wait()

    def lose(self, error: BaseException) -> None:
        """End every goal not ended yet with ``error`` (their ``wait`` raises it)."""
        for handle in self.handles.values():
            handle._lose(error)

    def _fetch_result(self, handle: RemoteGoalHandle, n: int, tries: int) -> None:
        """Ask for the result of ``handle``'s goal (of ``n`` joints), answered when the goal ends; a
        query that ends without a reply is sent again, ``tries`` times in all."""
        def done(pending: _zenoh.Pending) -> None:
            if pending.replies:
                ok, data = pending.replies[0]
                if ok:
                    try:
                        _, result = wire.decode_result(data, n)
                    except ProtocolError as exc:
                        handle._lose(exc)
                        return
                    handle._end(result)
                else:
                    handle._lose(self._link.error_from(data, "the goal's result"))
            elif self._link.lost is not None:
                handle._lose(self._link.lost)
            elif tries > 1:
                self._fetch_result(handle, n, tries - 1)
            else:
                prefix = self._link.keys.prefix
                handle._lose(ConnectionLost(f"the result of goal #{handle.id} never came from {prefix}"))

        self._link.send(self._link.keys.get_result, wire.encode_goal_ref(handle.goal_id), done, timeout=FOREVER)
