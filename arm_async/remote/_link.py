"""The connection of a ``RemoteArm``: its Zenoh session, the queries it sends, and its loss.

``request`` is one query whose reply the caller awaits; ``send`` one whose reply a callback handles
on the event loop (for synchronous callers: a cancel, a command, a parameter change, a goal's
result). Both are bounded by Zenoh's query timeout, whose ``"Timeout"`` reply is ``ConnectionLost``.
Once the connection is lost (``lose``: the server's liveliness token lapsed, or the connect block
ended) every query in flight fails with that error, and so does every later call (``check``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from ..errors import ArmClosed, ArmError, GoalRejected, InvalidCommand, ParameterError, RenderError, SimulationError
from . import _zenoh, wire
from .errors import Busy, ConnectionLost, ProtocolError, UnknownGoal

__all__ = ("FOREVER", "REQUEST_TIMEOUT", "Link")

#: Wall time [s] a control request (goal, cancel, command, parameters) may take before the server is
#: taken for lost; waits that last as long as the arm decides (results, sleeps) have none.
REQUEST_TIMEOUT = 10.0
#: The query timeout [s] of the waits that last as long as the arm decides (results, sleeps).
FOREVER = 1e9

_ERRORS: Mapping[str, type[Exception]] = {
    "GoalRejected": GoalRejected, "InvalidCommand": InvalidCommand, "ParameterError": ParameterError,
    "ArmClosed": ArmClosed, "SimulationError": SimulationError, "ProtocolError": ProtocolError,
    "UnknownGoal": UnknownGoal, "Busy": Busy, "ArmError": ArmError, "ValueError": ValueError,
    "RenderError": RenderError,
}


class Link:
    """The session to the arm served under ``keys.prefix`` at ``endpoint``, and its queries in flight.

    ``bridge`` (the ``LoopHandoff`` every handler and reply goes through) exists once ``open`` ran;
    ``decls`` are the subscribers and tokens undeclared at ``close``.
    """

    def __init__(self, session: Any, keys: wire.Keys, where: str) -> None:
        self.session = session
        self.keys = keys
        self.endpoint = where
        self.bridge: _zenoh.LoopHandoff | None = None
        self.decls: list[Any] = []
        self.lost: BaseException | None = None
        """The error every wait and call raises once the connection is lost."""
        self.closed = False
        self.pending: set[_zenoh.Pending] = set()

    def open(self, on_server: Callable[[Any], None]) -> Any:
        """Create the loop handoff every handler and reply goes through, and watch the server's
        liveliness token (``on_server`` gets its samples); returns the session's liveliness."""
        bridge = self.bridge = _zenoh.LoopHandoff()
        live = self.session.liveliness()
        self.decls.append(live.declare_subscriber(self.keys.server_token, bridge.handler(on_server), history=True))
        return live

    def subscribe(self, key: str, fn: Callable[[Any], None]) -> Any:
        """Declare a subscriber of ``key`` whose samples ``fn`` gets on the loop (undeclared at ``close``)."""
        assert self.bridge is not None
        sub = self.session.declare_subscriber(key, self.bridge.handler(fn))
        self.decls.append(sub)
        return sub

    def close(self) -> None:
        """Drop every item still to be handed over and undeclare every subscriber and token."""
        self.closed = True
        if self.bridge is not None:
            self.bridge.close()
        _zenoh.undeclare_all(self.decls)

    def lose(self, error: BaseException) -> None:
        """Fail every query in flight with ``error``, and every later call (``check``)."""
        self.lost = error
        for pending in list(self.pending):
            pending.fail(error)

    def check(self) -> None:
        """Raise the loss, or ``ArmClosed`` once the connect block has ended."""
        if self.lost is not None:
            raise self.lost
        if self.closed:
            raise ArmClosed(f"the connection to {self.keys.prefix} is closed: its connect block has ended")

    def error_from(self, data: bytes, what: str) -> BaseException:
        """The error of an error reply, as its type (``ArmError`` for a name not known here)."""
        if data == b"Timeout":
            return ConnectionLost(f"{what}: {self.keys.prefix} at {self.endpoint} did not reply in time")
        name, message = wire.decode_error(data)
        return _ERRORS.get(name, ArmError)(message)

    # The timeout is Zenoh's query timeout [s], handed to the session (its "Timeout" reply becomes
    # ConnectionLost); this coroutine waits for the query's end, which Zenoh guarantees, not for a deadline.
    async def request(self, key: str, payload: bytes, what: str, timeout: float = REQUEST_TIMEOUT) -> bytes:  # noqa: ASYNC109
        """One query and its reply's payload; the server's error as its type, loss as ``ConnectionLost``."""
        self.check()
        assert self.bridge is not None
        pending = _zenoh.get(self.session, self.bridge, key, payload, timeout, first=True)  # (one reply)
        self.pending.add(pending)
        try:
            await pending.done.wait()
        finally:
            self.pending.discard(pending)
        if not pending.replies:
            if pending.error is not None:
                raise pending.error
            self.check()
            raise ConnectionLost(f"{what}: no reply from {self.keys.prefix!r} at {self.endpoint} (no arm is served "
                                 "there under that prefix, or the server went away; `arm-async list` shows what is)")
        ok, data = pending.replies[0]
        if not ok:
            raise self.error_from(data, what)
        return data

    def send(self, key: str, payload: bytes, on_done: Callable[[_zenoh.Pending], None] | None = None,
             timeout: float = REQUEST_TIMEOUT) -> None:
        """A query whose reply is handled by ``on_done`` on the loop (synchronous callers)."""
        assert self.bridge is not None
        _zenoh.get(self.session, self.bridge, key, payload, timeout, on_done)

    def send_cancel(self, goal_id: str) -> None:
        """Ask the server to cancel the goal ``goal_id``, unless the connection is lost or closing."""
        if self.lost is None and self.bridge is not None and not self.bridge.closed:
            self.send(self.keys.cancel_goal, wire.encode_goal_ref(goal_id))
