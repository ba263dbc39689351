"""``serve(arm)``: an open arm as a Zenoh service (the wire: ``arm_async.remote.wire``, ``docs/wire.md``).

Everything runs in the tasks of the ``serve`` block's own task group, on the arm's event loop:

* one dispatcher handles every request but cancels in the order it arrived (a parameter change sent
  before a goal applies before that goal reads the parameters); a ``send_goal`` is answered once the
  arm has accepted the goal and it executes, or with the arm's ``GoalRejected``;
* cancels take a path of their own: each is handled, and answered, on arrival, however many requests
  wait for the dispatcher (the brake starts at the arm's next control tick, and ``Busy`` never
  refuses a cancel). A cancel of every goal also refuses (``GoalRejected``) the goals that arrived
  before it and still wait for the dispatcher, so none of them starts the arm again;
* one task per accepted goal publishes its feedback, then answers its ``get_result`` queries;
* publishers of joint states (every one the arm publishes) and camera frames (only while a remote
  subscriber exists, so the camera renders only then);
* a liveliness subscriber: a client whose token lapses (its process died, its network went away) has
  its goals canceled on the spot, so the arm brakes; its goals still waiting for the dispatcher are
  refused.

A bad request (too large, not JSON, another wire version, a wrong field) gets an error reply
``ProtocolError`` and changes nothing; an arm error (``GoalRejected``, ``InvalidCommand``,
``ParameterError``, ...) comes back by name, with its message.

One owner per job, each in a module of its own, composed by ``Server``: ``_server_requests``
(the dispatcher's queue and the cancels' own path), ``_server_goals`` (the goal service and the
goals' status), ``_server_calls`` (info, command, parameters, sleep), ``_server_streams`` (joint
states and frames, on demand), ``_server_clients`` (the clients' liveliness) and
``_server_queries`` (replies, and the budget of queries held open).
"""

from __future__ import annotations

import logging
import os
from collections.abc import AsyncIterator, Iterable, Mapping
from contextlib import asynccontextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import anyio
import anyio.abc

from . import _zenoh, wire
from ._server_calls import ArmCalls
from ._server_clients import Clients
from ._server_goals import GoalService
from ._server_queries import Query, Replies
from ._server_requests import Requests
from ._server_streams import Streams
from .errors import ServeError, require_zenoh

if TYPE_CHECKING:  # (the arm's core, MuJoCo with it, is imported by the arm, not by ``arm_async.serve``)
    from ..arm import Arm

__all__ = ("Server", "ServerStatistics", "serve")

log = logging.getLogger("arm_async.remote")


@dataclass(frozen=True, slots=True)
class ServerStatistics:
    """What a server has done so far (``Server.statistics()``).

    Attributes:
        requests: Queries received.
        bad_requests: Queries refused as malformed (error reply ``ProtocolError``).
        errors: Queries answered with an arm error (``GoalRejected``, ``ParameterError``, ...).
        goals: Goals accepted.
        clients: Clients whose liveliness token is alive now.
        departed: Clients whose token lapsed.
        orphaned: Goals canceled because their client's token lapsed.
        joint_states: Joint states published (only while somebody subscribes to them).
        frames: Camera frames published (only while somebody subscribes: the camera renders for
            them only then).
        feedback: Goal feedback messages published (only while somebody subscribes to them).
    """

    requests: int
    bad_requests: int
    errors: int
    goals: int
    clients: int
    departed: int
    orphaned: int
    joint_states: int
    frames: int
    feedback: int


@asynccontextmanager
async def serve(
    arm: Arm,
    *,
    prefix: str = "simple_arm",
    listen: str | Iterable[str] = "tcp/127.0.0.1:7447",
    connect: str | Iterable[str] = (),
    zenoh_config: str | os.PathLike[str] | Mapping[str, object] | None = None,
) -> AsyncIterator[Server]:
    """Serve the open ``arm`` over Zenoh for as long as the block runs.

    Args:
        arm: An open ``Arm`` (from ``open_arm``; serve it realtime, as remote clients live in wall time).
        prefix: The first chunks of every key expression (``simple_arm/joint_states``, ...); serve
            several arms under different prefixes (on different endpoints, or through a router).
        listen: The endpoint(s) to listen on. The default stays on this machine; another interface
            is served only when named here, with an ``InsecureListenWarning``. ``()`` listens nowhere
            (with ``connect``: reached through the router only).
        connect: Zenoh router(s) to join (``arm-async router``): clients that connect to the router
            reach this arm, and the others that joined it, through it.
        zenoh_config: Zenoh's own configuration: a JSON5 file or a mapping of ``"path/to/key": value``
            (TLS certificates, ``transport/auth/usrpwd``, a router to connect to, ...).

    Leaving the block withdraws the server's liveliness token (clients get ``ConnectionLost``),
    cancels the goals that came through it (the arm brakes) and closes the Zenoh session. The arm
    stays open.

    Raises:
        ServeError: the endpoint cannot be listened on (the port is taken, a bad address).
    """
    require_zenoh()
    keys = wire.Keys(prefix)
    endpoints = [listen] if isinstance(listen, str) else list(listen)
    _zenoh.warn_if_exposed(endpoints)
    routers = [connect] if isinstance(connect, str) else list(connect)
    conf = _zenoh.session_config("peer", listen=endpoints, connect=routers, user=zenoh_config)
    where = ", ".join(endpoints + [f"the router at {r}" for r in routers]) or "no endpoint"
    session = await _zenoh.aopen_session(conf, lambda why: ServeError(
        f"cannot serve {prefix!r} on {where}: {why} (is another arm-async serve running there? pick "
        "another endpoint with --listen)"))
    server = Server(arm, session, keys, endpoints)
    try:
        async with anyio.create_task_group() as tg:
            await tg.start(server._run)
            try:
                yield server
            finally:
                server._stop()
                tg.cancel_scope.cancel()
    finally:
        try:
            server._close()
        finally:
            await _zenoh.aclose_session(session)


class Server:
    """A served arm (yielded by ``serve``): its prefix, endpoints, clients and statistics."""

    def __init__(self, arm: Arm, session: Any, keys: wire.Keys, endpoints: list[str]) -> None:
        self.arm = arm
        self.keys = keys
        self.endpoints = tuple(endpoints)
        self._session = session
        self._decls: list[Any] = []
        self._token: Any = None
        self._bridge: _zenoh.LoopHandoff | None = None
        self._counts = dict.fromkeys(("requests", "bad_requests", "errors", "goals", "orphaned", "joint_states",
                                      "frames", "feedback"), 0)
        self._pubs: dict[str, Any] = {}  # declared by _run
        replies = Replies(self._counts)
        self._goals = GoalService(arm, session, keys, self._counts, self._pubs, replies,
                                  lambda: self._requests.arrivals)
        self._calls = ArmCalls(arm, keys, self._pubs, replies)
        self._requests = Requests(self._counts, replies, {
            "info": self._calls.on_info, "get_result": self._goals.on_get_result,
            "command": self._calls.on_command, "get_parameters": self._calls.on_get_parameters,
            "set_parameters": self._calls.on_set_parameters, "sleep": self._calls.on_sleep,
        }, self._goals.on_send_goal, self._goals.on_cancel)
        self._streams = Streams(arm, session, keys, self._counts, self._pubs, self._calls.check_params, self._stop,
                                self._goals.watchers_done)
        self._clients = Clients(self._goals.client_left)

    def __repr__(self) -> str:
        return f"<Server {self.keys.prefix!r} on {', '.join(self.endpoints)} clients={len(self._clients)}>"

    @property
    def prefix(self) -> str:
        """The prefix of every key expression."""
        return self.keys.prefix

    @property
    def clients(self) -> frozenset[str]:
        """The ids of the clients whose liveliness token is alive."""
        return self._clients.alive

    def statistics(self) -> ServerStatistics:
        """Counters of requests, goals, clients and publications."""
        c = self._counts
        return ServerStatistics(c["requests"], c["bad_requests"], c["errors"], c["goals"], len(self._clients),
                                self._goals.departed, c["orphaned"], c["joint_states"], c["frames"],
                                c["feedback"])

    # -- life ------------------------------------------------------------------------------------

    async def _run(self, *, task_status: anyio.abc.TaskStatus[None] = anyio.TASK_STATUS_IGNORED) -> None:
        zenoh: Any = require_zenoh()
        s, k = self._session, self.keys
        bridge = self._bridge = _zenoh.LoopHandoff()
        block = zenoh.CongestionControl.BLOCK
        self._pubs.update({
            "joint_states": s.declare_publisher(k.joint_states, encoding="application/json"),
            "feedback": s.declare_publisher(k.feedback, encoding="application/json"),
            "status": s.declare_publisher(k.status, encoding="application/json", congestion_control=block),
            "parameter_events": s.declare_publisher(k.parameter_events, encoding="application/json",
                                                    congestion_control=block),
            "image": s.declare_publisher(k.image, encoding="zenoh/bytes;arm_async/frame"),
        })
        self._decls.extend(self._pubs.values())
        self._decls.append(self._pubs["image"].declare_matching_listener(
            bridge.handler(self._streams.on_image_matching)))
        for kind, key in (("info", k.info), ("send_goal", k.send_goal), ("cancel_goal", k.cancel_goal),
                          ("get_result", k.get_result), ("command", k.command), ("get_parameters", k.get_parameters),
                          ("set_parameters", k.set_parameters), ("sleep", k.sleep)):
            def on_query(q: Any, kind: str = kind, key: str = key) -> None:  # q: a zenoh.Query
                if kind == "cancel_goal":
                    self._requests.cancel_now(Query(q, key))
                else:
                    self._requests.queue(kind, Query(q, key))

            self._decls.append(s.declare_queryable(key, bridge.query_handler(on_query), complete=True))
        self._decls.append(s.liveliness().declare_subscriber(k.client_tokens, bridge.handler(self._clients.on_client),
                                                             history=True))
        async with anyio.create_task_group() as tg:
            self._goals.tg = self._calls.tg = tg
            tg.start_soon(self._requests.dispatch)
            tg.start_soon(self._streams.joint_states)
            if self.arm.camera is not None:
                tg.start_soon(self._streams.frames)
            self._token = s.liveliness().declare_token(k.server_token)  # last: clients may now come
            log.debug("serving %s on %s", k.prefix, ", ".join(self.endpoints))
            task_status.started()

    def _stop(self) -> None:
        """Withdraw the token (clients see the server go) and cancel the goals sent through it."""
        if self._token is not None:
            self._token.undeclare()
            self._token = None
        self._goals.cancel_all()

    def _close(self) -> None:
        self._stop()
        if self._bridge is not None:
            self._bridge.close()
        self._goals.drop_waiters()
        _zenoh.undeclare_all(self._decls)  # (serve then closes the session, off the loop's thread)
        self._requests.close()  # the bridge is closed: no query is queued any more
