"""How a served arm answers its queries: a query with the key of the queryable that took it, the
reply, the error reply (counted), and the budget of queries the server holds open at once
(``get_result`` of running goals, sleeps: ``Busy`` beyond ``MAX_OPEN``).

Every reply is best effort: a query its client abandoned meanwhile is finalised already, and a
reply to it is logged (debug) and dropped.
"""

from __future__ import annotations

import logging
from typing import Any

from . import wire
from .errors import Busy

__all__ = ("MAX_OPEN", "Query", "Replies")

log = logging.getLogger("arm_async.remote")

#: Queries a server keeps open at once (``get_result`` of running goals, sleeps).
MAX_OPEN = 4096


class Query:
    """A query with the key expression of the queryable that took it (a query's own key may be a
    glob such as ``simple_arm/**``: replies go on the queryable's key)."""

    __slots__ = ("_dropped", "_q", "key_expr")

    def __init__(self, q: Any, key: str) -> None:
        self._q = q
        self.key_expr = key
        self._dropped = False

    @property
    def payload(self) -> Any:
        return self._q.payload

    def reply(self, *args: Any, **kwargs: Any) -> None:
        self._q.reply(*args, **kwargs)

    def reply_err(self, *args: Any, **kwargs: Any) -> None:
        self._q.reply_err(*args, **kwargs)

    def drop(self) -> None:
        """Finalise the query (idempotent): the client's get ends here, after the replies."""
        if not self._dropped:
            self._dropped = True
            self._q.drop()


class Replies:
    """The replies of one server: counts its error replies in ``counts["errors"]`` (all but
    ``ProtocolError``, counted as a bad request where it is raised) and the queries it holds open."""

    def __init__(self, counts: dict[str, int]) -> None:
        self._counts = counts
        self._open = 0

    def reply(self, q: Any, payload: bytes) -> None:
        """Reply ``payload`` (JSON) to ``q``."""
        try:
            q.reply(q.key_expr, payload, encoding="application/json")
        except Exception as exc:  # noqa: BLE001 - the query was finalised meanwhile (its client went)
            log.debug("reply on %s not sent: %s", q.key_expr, exc)

    def error(self, q: Any, name: str, message: str) -> None:
        """The error reply ``name`` (``Busy``, ``GoalRejected``, ...: the error the client raises) with ``message``."""
        if name != "ProtocolError":
            self._counts["errors"] += 1
        try:
            q.reply_err(wire.encode_error(name, message), encoding="application/json")
        except Exception as exc:  # noqa: BLE001 - the query was finalised meanwhile
            log.debug("error reply not sent (%s): %s", exc, message)

    def hold(self) -> None:
        """Count one more query held open (answered later); ``Busy`` when ``MAX_OPEN`` are already."""
        if self._open >= MAX_OPEN:
            raise Busy(f"the server keeps {MAX_OPEN} queries open already; retry later")
        self._open += 1

    def release(self, count: int = 1) -> None:
        """``count`` held queries were answered (or dropped)."""
        self._open -= count
