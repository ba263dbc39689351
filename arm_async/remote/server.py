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
"""

from __future__ import annotations

import logging
import os
from collections import OrderedDict, deque
from collections.abc import AsyncIterator, Iterable, Mapping
from contextlib import asynccontextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import anyio
import anyio.abc

from .._inputs import seconds
from ..errors import ArmError, GoalRejected, RenderError
from ..goals import GoalHandle
from . import _zenoh, wire
from .errors import Busy, ProtocolError, ServeError, require_zenoh

if TYPE_CHECKING:  # (the arm's core, MuJoCo with it, is imported by the arm, not by ``arm_async.serve``)
    from .._core import GoalRequest
    from ..arm import Arm

__all__ = ("Server", "ServerStatistics", "serve")

log = logging.getLogger("arm_async.remote")

#: Requests waiting for the dispatcher before new ones get the error reply ``Busy`` (cancels never wait).
QUEUE = 256
#: Queries a server keeps open at once (``get_result`` of running goals, sleeps).
MAX_OPEN = 4096
#: Results of ended goals a server keeps for late ``get_result`` queries.
RESULTS_KEPT = 1024
#: How often [wall s] a server whose camera failed repeats the error to its frame subscribers.
FRAME_ERROR_REPEAT = 1.0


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


class _Query:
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


class _Goal:
    __slots__ = ("client", "handle", "result", "uuid", "waiters")

    def __init__(self, uuid: str, client: str | None, handle: GoalHandle) -> None:
        self.uuid = uuid
        self.client = client
        self.handle = handle
        self.result: bytes | None = None
        self.waiters: list[Any] = []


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
        self._tg: anyio.abc.TaskGroup | None = None
        self._goals: OrderedDict[str, _Goal] = OrderedDict()
        self._early_cancels: deque[str] = deque(maxlen=1024)
        self._clients: set[str] = set()
        self._departed: deque[str] = deque(maxlen=4096)
        self._open = 0
        self._revision = 0
        self._params = arm.params.snapshot()
        self._image_wanted = anyio.Event()
        self._counts = dict.fromkeys(("requests", "bad_requests", "errors", "goals", "orphaned", "joint_states",
                                      "frames", "feedback"), 0)
        self._send, self._receive = anyio.create_memory_object_stream[tuple[str, Any, int]](QUEUE)
        self._arrivals = 0  # requests handed to the dispatcher so far (the number of the next one)
        self._canceled_below = 0  # goals that arrived before this number were canceled (cancel of all)
        self._deciding: tuple[int, wire.SendGoal, GoalRequest] | None = None  # the goal the arm decides now
        self._info = wire.encode_info(self._describe())

    def __repr__(self) -> str:
        return f"<Server {self.keys.prefix!r} on {', '.join(self.endpoints)} clients={len(self._clients)}>"

    @property
    def prefix(self) -> str:
        """The prefix of every key expression."""
        return self.keys.prefix

    @property
    def clients(self) -> frozenset[str]:
        """The ids of the clients whose liveliness token is alive."""
        return frozenset(self._clients)

    def statistics(self) -> ServerStatistics:
        """Counters of requests, goals, clients and publications."""
        c = self._counts
        return ServerStatistics(c["requests"], c["bad_requests"], c["errors"], c["goals"], len(self._clients),
                                len(self._departed), c["orphaned"], c["joint_states"], c["frames"],
                                c["feedback"])

    def _describe(self) -> wire.Info:
        from .. import __version__

        arm = self.arm
        cam = arm.camera
        camera = None if cam is None else {"width": cam.width, "height": cam.height, "rate": cam.rate,
                                           "fov": cam.fov, "shadows": cam.shadows, "name": cam.name}
        return wire.Info(
            wire=wire.WIRE_VERSION, version=__version__, prefix=self.keys.prefix, scene=arm.scene_name,
            joints=arm.joint_names, home=arm.home, dt=arm.dt, realtime=arm.realtime, camera=camera,
            specs=dict(arm.params.specs), keys=self.keys.table(), stamp=0.0,
        )

    # -- life ------------------------------------------------------------------------------------

    async def _run(self, *, task_status: anyio.abc.TaskStatus[None] = anyio.TASK_STATUS_IGNORED) -> None:
        zenoh: Any = require_zenoh()
        s, k = self._session, self.keys
        bridge = self._bridge = _zenoh.LoopHandoff()
        block = zenoh.CongestionControl.BLOCK
        self._pubs = {
            "joint_states": s.declare_publisher(k.joint_states, encoding="application/json"),
            "feedback": s.declare_publisher(k.feedback, encoding="application/json"),
            "status": s.declare_publisher(k.status, encoding="application/json", congestion_control=block),
            "parameter_events": s.declare_publisher(k.parameter_events, encoding="application/json",
                                                    congestion_control=block),
            "image": s.declare_publisher(k.image, encoding="zenoh/bytes;arm_async/frame"),
        }
        self._decls.extend(self._pubs.values())
        self._decls.append(self._pubs["image"].declare_matching_listener(bridge.handler(self._on_image_matching)))
        for kind, key in (("info", k.info), ("send_goal", k.send_goal), ("cancel_goal", k.cancel_goal),
                          ("get_result", k.get_result), ("command", k.command), ("get_parameters", k.get_parameters),
                          ("set_parameters", k.set_parameters), ("sleep", k.sleep)):
            def on_query(q: Any, kind: str = kind, key: str = key) -> None:  # q: a zenoh.Query
                if kind == "cancel_goal":
                    self._cancel_now(_Query(q, key))
                else:
                    self._queue(kind, _Query(q, key))

            self._decls.append(s.declare_queryable(key, bridge.query_handler(on_query), complete=True))
        self._decls.append(s.liveliness().declare_subscriber(k.client_tokens, bridge.handler(self._on_client),
                                                             history=True))
        async with anyio.create_task_group() as tg:
            self._tg = tg
            tg.start_soon(self._dispatch)
            tg.start_soon(self._joint_states)
            if self.arm.camera is not None:
                tg.start_soon(self._frames)
            self._token = s.liveliness().declare_token(k.server_token)  # last: clients may now come
            log.debug("serving %s on %s", k.prefix, ", ".join(self.endpoints))
            task_status.started()

    def _stop(self) -> None:
        """Withdraw the token (clients see the server go) and cancel the goals sent through it."""
        if self._token is not None:
            self._token.undeclare()
            self._token = None
        for goal in self._goals.values():
            goal.handle.cancel()

    def _close(self) -> None:
        self._stop()
        if self._bridge is not None:
            self._bridge.close()
        for goal in self._goals.values():
            for q in goal.waiters:
                q.drop()
            goal.waiters.clear()
        _zenoh.undeclare_all(self._decls)  # (serve then closes the session, off the loop's thread)
        self._send.close()  # the bridge is closed: no query is queued any more
        self._receive.close()

    # -- requests --------------------------------------------------------------------------------

    def _queue(self, kind: str, q: Any) -> None:
        self._counts["requests"] += 1
        try:
            self._send.send_nowait((kind, q, self._arrivals))
        except anyio.WouldBlock:
            self._reply_error(q, "Busy", f"the server has {QUEUE} requests waiting; retry later")
            return
        self._arrivals += 1

    async def _dispatch(self) -> None:
        handlers = {
            "info": self._on_info, "get_result": self._on_get_result,
            "command": self._on_command, "get_parameters": self._on_get_parameters,
            "set_parameters": self._on_set_parameters, "sleep": self._on_sleep,
        }
        async for kind, q, number in self._receive:
            keep = False
            try:
                payload = q.payload.to_bytes() if q.payload is not None else b""
                if kind == "send_goal":
                    await self._on_send_goal(q, payload, number)
                else:
                    keep = bool(await handlers[kind](q, payload))
            except Exception as exc:  # noqa: BLE001 - every failure becomes the query's error reply
                self._refuse(q, kind, exc)
            finally:
                if not keep:
                    q.drop()

    def _refuse(self, q: Any, kind: str, exc: Exception) -> None:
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

    def _cancel_now(self, q: Any) -> None:
        """A ``cancel_goal``, on arrival (on the loop's thread, synchronously): never queued."""
        self._counts["requests"] += 1
        try:
            payload = q.payload.to_bytes() if q.payload is not None else b""
            self._on_cancel(q, payload)
        except Exception as exc:  # noqa: BLE001 - every failure becomes the query's error reply
            self._refuse(q, "cancel_goal", exc)
        finally:
            q.drop()

    def _reply(self, q: Any, payload: bytes) -> None:
        try:
            q.reply(q.key_expr, payload, encoding="application/json")
        except Exception as exc:  # noqa: BLE001 - the query was finalised meanwhile (its client went)
            log.debug("reply on %s not sent: %s", q.key_expr, exc)

    def _reply_error(self, q: Any, name: str, message: str) -> None:
        if name != "ProtocolError":
            self._counts["errors"] += 1
        try:
            q.reply_err(wire.encode_error(name, message), encoding="application/json")
        except Exception as exc:  # noqa: BLE001 - the query was finalised meanwhile
            log.debug("error reply not sent (%s): %s", exc, message)

    async def _on_info(self, q: Any, payload: bytes) -> None:
        self._reply(q, self._info)  # any payload: a client of another wire version learns ours

    async def _on_send_goal(self, q: Any, payload: bytes, number: int) -> None:
        req = wire.decode_goal(payload)
        if req.goal_id in self._goals:
            raise ProtocolError(f"goal_id {req.goal_id} is already used by goal #{self._goals[req.goal_id].handle.id}")
        if req.goal_id in self._early_cancels:
            raise GoalRejected(f"goal {req.goal_id} was canceled before it arrived")
        if number < self._canceled_below:
            raise GoalRejected(f"goal {req.goal_id} was canceled (a cancel of every goal) before it was accepted")
        if req.client is not None and req.client in self._departed:
            raise GoalRejected(f"goal {req.goal_id}: its client {req.client} disappeared before it was accepted")
        target = (req.target,) if isinstance(req.target, dict) else req.target
        request = self.arm._submit_move(target, req.clamp, req.speed)
        self._deciding = (number, req, request)  # for a cancel that overtakes it
        try:
            handle = await self.arm._decided(request)
        finally:
            self._deciding = None
        goal = _Goal(req.goal_id, req.client, handle)
        self._goals[req.goal_id] = goal
        self._counts["goals"] += 1
        self._reply(q, wire.encode_accepted(req.goal_id, handle, self.arm.time))
        q.drop()  # now: the client's start_move returns without waiting for the bookkeeping below
        assert self._tg is not None
        self._tg.start_soon(self._watch, goal)
        if req.client is not None and req.client in self._departed:  # it went while the arm decided
            self._orphan(goal)
        self._publish_status()
        self._forget_old()

    async def _watch(self, goal: _Goal) -> None:
        pub, uuid = self._pubs["feedback"], goal.uuid
        async with goal.handle.feedback(queue_size=64) as feedback:
            async for fb in feedback:
                if pub.matching_status.matching:  # a MatchingStatus object (always truthy): read its flag
                    pub.put(wire.encode_feedback(uuid, fb), timestamp=self._session.new_timestamp())
                    self._counts["feedback"] += 1
        result = await goal.handle.wait()
        goal.result = wire.encode_result(uuid, result)
        for q in goal.waiters:
            self._reply(q, goal.result)
            q.drop()
        self._open -= len(goal.waiters)
        goal.waiters.clear()
        self._publish_status()

    async def _on_get_result(self, q: Any, payload: bytes) -> bool:
        uuid = wire.decode_goal_ref(payload, "get_result")
        goal = self._goals.get(uuid)  # type: ignore[arg-type]
        if goal is None:
            self._reply_error(q, "UnknownGoal", f"no goal {uuid} on {self.keys.prefix} (or its result has expired)")
            return False
        if goal.result is not None:
            self._reply(q, goal.result)
            return False
        self._hold()
        goal.waiters.append(q)
        return True

    def _hold(self) -> None:
        if self._open >= MAX_OPEN:
            raise Busy(f"the server keeps {MAX_OPEN} queries open already; retry later")
        self._open += 1

    def _on_cancel(self, q: Any, payload: bytes) -> None:
        uuid = wire.decode_goal_ref(payload, "cancel_goal", allow_all=True)
        deciding = self._deciding
        if uuid is None:
            self._canceled_below = self._arrivals  # and the goals waiting for the dispatcher
            if deciding is not None:
                deciding[2].withdraw(GoalRejected(f"goal {deciding[1].goal_id} was canceled (a cancel of every "
                                                  "goal) before it was accepted"))
            goals = [g for g in self._goals.values() if not g.handle.done]
        elif uuid in self._goals:
            goals = [self._goals[uuid]]
        else:
            self._early_cancels.append(uuid)
            if deciding is not None and deciding[1].goal_id == uuid:
                deciding[2].withdraw(GoalRejected(f"goal {uuid} was canceled before it was accepted"))
            self._reply(q, wire.encode_cancel_reply(wire.CANCEL_UNKNOWN_GOAL, [], self.arm.time))
            return
        if uuid is not None and goals[0].handle.done:
            self._reply(q, wire.encode_cancel_reply(wire.CANCEL_TERMINATED, [], self.arm.time))
            return
        for goal in goals:
            goal.handle.cancel()
        canceling = [g.uuid for g in goals]
        self._reply(q, wire.encode_cancel_reply(wire.CANCEL_OK, canceling, self.arm.time))
        if goals:
            self._publish_status()

    async def _on_command(self, q: Any, payload: bytes) -> None:
        target = wire.decode_command(payload)
        self.arm.command(*((target,) if isinstance(target, dict) else target))
        self._reply(q, wire.encode_stamp(self.arm.time))

    async def _on_get_parameters(self, q: Any, payload: bytes) -> None:
        wire.decode_empty(payload, "get_parameters")
        self._check_params()
        self._reply(q, wire.encode_parameters(self.arm.params, self._revision, self.arm.time))

    async def _on_set_parameters(self, q: Any, payload: bytes) -> None:
        values = wire.decode_set_parameters(payload)
        self.arm.params.update(values)  # ParameterError: nothing changed
        self._check_params()
        self._reply(q, wire.encode_parameters(self.arm.params, self._revision, self.arm.time))

    async def _on_sleep(self, q: Any, payload: bytes) -> bool:
        kind, value = wire.decode_sleep(payload)
        seconds(kind, value)
        self._hold()
        assert self._tg is not None
        self._tg.start_soon(self._sleep, q, kind, value)
        return True

    async def _sleep(self, q: Any, kind: str, value: float) -> None:
        try:
            if kind == "seconds":
                await self.arm.sleep(value)
            else:
                await self.arm.wait_until(value)
            self._reply(q, wire.encode_stamp(self.arm.time))
        except ArmError as exc:
            self._reply_error(q, wire.error_name(exc), str(exc))
        finally:
            self._open -= 1
            q.drop()

    # -- goals, clients --------------------------------------------------------------------------

    def _publish_status(self) -> None:
        infos = [wire.GoalInfo(g.uuid, g.handle.id, g.handle.status, g.handle.accepted_at, g.client)
                 for g in list(self._goals.values())[-32:]]
        self._pubs["status"].put(wire.encode_status(infos, self.arm.time))

    def _forget_old(self) -> None:
        while len(self._goals) > RESULTS_KEPT:
            uuid, oldest = next(iter(self._goals.items()))
            if not oldest.handle.done:
                break
            del self._goals[uuid]

    def _on_client(self, sample: Any) -> None:
        zenoh: Any = require_zenoh()
        client = str(sample.key_expr).rsplit("/", 1)[-1]
        if sample.kind == zenoh.SampleKind.PUT:
            self._clients.add(client)
            return
        self._clients.discard(client)
        self._departed.append(client)
        deciding = self._deciding
        if deciding is not None and deciding[1].client == client:
            deciding[2].withdraw(GoalRejected(f"goal {deciding[1].goal_id}: its client {client} disappeared "
                                              "before it was accepted"))
        for goal in self._goals.values():
            if goal.client == client and not goal.handle.done:
                self._orphan(goal)

    def _orphan(self, goal: _Goal) -> None:
        if goal.handle.cancel():
            self._counts["orphaned"] += 1
            log.warning("client %s disappeared: canceling its goal #%d", goal.client, goal.handle.id,
                        extra={"sim_time": self.arm.time})
            self._publish_status()

    # -- streams ---------------------------------------------------------------------------------

    def _check_params(self) -> None:
        """Publish a parameter event when the parameters changed (here, or in the server's own code)."""
        snapshot = self.arm.params.snapshot()
        if snapshot is not self._params:
            self._params = snapshot
            self._revision += 1
            self._pubs["parameter_events"].put(wire.encode_parameters(snapshot.values, self._revision, self.arm.time))

    async def _joint_states(self) -> None:
        pub, session = self._pubs["joint_states"], self._session
        async with self.arm.joint_states(queue_size=64) as states:
            async for state in states:
                self._check_params()
                if pub.matching_status.matching:
                    pub.put(wire.encode_joint_state(state), timestamp=session.new_timestamp())
                    self._counts["joint_states"] += 1
        log.warning("the served arm %s has closed: withdrawing the server", self.keys.prefix)
        self._stop()  # the arm closed (or failed): clients see the server go

    def _on_image_matching(self, status: Any) -> None:
        if status.matching:
            self._image_wanted.set()
        elif self._image_wanted.is_set():
            self._image_wanted = anyio.Event()

    async def _frames(self) -> None:
        pub, session = self._pubs["image"], self._session
        buffer: bytearray | None = None
        try:
            while True:
                await self._image_wanted.wait()
                async with self.arm.frames(queue_size=1) as frames:  # the camera renders while this is open
                    async for frame in frames:
                        if not pub.matching_status.matching:  # the last subscriber left: stop rendering
                            break
                        buffer = wire.encode_frame(frame, buffer)
                        pub.put(buffer, timestamp=session.new_timestamp())
                        self._counts["frames"] += 1
                    else:
                        return  # the camera's topic ended: the arm has closed
        except RenderError as exc:
            # Only the frames end: the arm, its goals and every other stream of the server go on.
            log.error("the camera of %s failed; serving on without frames: %s", self.keys.prefix, exc)
            error = wire.encode_error("RenderError", str(exc))
            while True:  # tell every frame subscriber, including those that come later
                await self._image_wanted.wait()
                pub.put(error, encoding="application/json", timestamp=session.new_timestamp())
                await anyio.sleep(FRAME_ERROR_REPEAT)

