"""The requests of a served arm, in the order they arrived, and the cancels that overtake them.

One dispatcher (``Requests.dispatch``, a task of the server) hands every request but cancels to its
handler in the order it arrived, so a parameter change sent before a goal applies before that goal
reads the parameters; ``QUEUE`` requests may wait for it, a later one gets the error reply ``Busy``.
Each request is numbered on arrival (``arrivals``: a cancel of every goal refuses the goals numbered
below it). A ``cancel_goal`` is never queued: ``cancel_now`` handles and answers it on arrival,
however many requests wait (the brake starts at the arm's next control tick).

A handler's exception becomes the query's error reply (``refuse``): ``ProtocolError`` for a bad
request, an arm error by name, anything else as an ``ArmError`` that names the failure (logged).
"""

from __future__ import annotations

import logging
from collections.abc import Awaitable, Callable, Mapping
from typing import Any

import anyio

from ..errors import ArmError
from . import wire
from ._server_queries import Replies
from .errors import ProtocolError

__all__ = ("QUEUE", "Requests")

log = logging.getLogger("arm_async.remote")

#: Requests waiting for the dispatcher before new ones get the error reply ``Busy`` (cancels never wait).
QUEUE = 256

#: A request's handler: ``(query, payload)``; returns whether it keeps the query open (answered later).
Handler = Callable[[Any, bytes], Awaitable[bool | None]]


class Requests:
    """The dispatcher's queue and the cancels' own path.

    Args:
        counts: The server's counters (``requests``, ``bad_requests``).
        replies: Where error replies go.
        handlers: The handler of each queued kind but ``send_goal``.
        send_goal: The handler of ``send_goal``: ``(query, payload, number)``, ``number`` its arrival.
        cancel: The handler of ``cancel_goal``, run on arrival (synchronously, on the loop's thread).
    """

    def __init__(
        self,
        counts: dict[str, int],
        replies: Replies,
        handlers: Mapping[str, Handler],
        send_goal: Callable[[Any, bytes, int], Awaitable[None]],
        cancel: Callable[[Any, bytes], None],
    ) -> None:
        self._counts = counts
        self._reply_error = replies.error
        self._handlers = dict(handlers)
        self._on_send_goal = send_goal
        self._on_cancel = cancel
        self._send, self._receive = anyio.create_memory_object_stream[tuple[str, Any, int]](QUEUE)
        self._arrivals = 0  # requests handed to the dispatcher so far (the number of the next one)

    @property
    def arrivals(self) -> int:
        """Requests handed to the dispatcher so far (the number the next one gets)."""
        return self._arrivals

    def queue(self, kind: str, q: Any) -> None:
        """Queue ``q`` (a ``kind`` request) for the dispatcher, or answer ``Busy`` when ``QUEUE`` wait."""
        self._counts["requests"] += 1
        try:
            self._send.send_nowait((kind, q, self._arrivals))
        except anyio.WouldBlock:
            self._reply_error(q, "Busy", f"the server has {QUEUE} requests waiting; retry later")
            return
        self._arrivals += 1

    async def dispatch(self) -> None:
        """Handle the queued requests one by one, in order, until ``close``."""
        handlers = self._handlers
        async for kind, q, number in self._receive:
            keep = False
            try:
                payload = q.payload.to_bytes() if q.payload is not None else b""
                if kind == "send_goal":
                    await self._on_send_goal(q, payload, number)
                else:
                    keep = bool(await handlers[kind](q, payload))
            except Exception as exc:  # noqa: BLE001 - every failure becomes the query's error reply
                self.refuse(q, kind, exc)
            finally:
                if not keep:
                    q.drop()

    def refuse(self, q: Any, kind: str, exc: Exception) -> None:
        """Answer ``q`` with the error reply for ``exc``."""
        if isinstance(exc, ProtocolError):
            self._counts["bad_requests"] += 1
            log.debug("bad %s request: %s", kind, exc)
            self._reply_error(q, "ProtocolError", str(exc))
        elif isinstance(exc, (ArmError, ValueError)):
            self._reply_error(q, wire.error_name(exc), str(exc))
        else:
            log.error("the %s handler failed", kind, exc_info=exc)
            self._reply_error(q, "ArmError", f"the server failed to handle {kind}: {exc!r}")

    def cancel_now(self, q: Any) -> None:
        """A ``cancel_goal``, on arrival (on the loop's thread, synchronously): never queued."""
        self._counts["requests"] += 1
        try:
            payload = q.payload.to_bytes() if q.payload is not None else b""
            self._on_cancel(q, payload)
        except Exception as exc:  # noqa: BLE001 - every failure becomes the query's error reply
            self.refuse(q, "cancel_goal", exc)
        finally:
            q.drop()

    def close(self) -> None:
        """No request is queued any more (call once the queryables' handoff is closed)."""
        self._send.close()
        self._receive.close()
