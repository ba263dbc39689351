"""``connect(endpoint)``: a ``RemoteArm`` with the API of ``Arm``, over a served arm's Zenoh wire.

The client runs no task of its own: Zenoh's handlers hand each sample and reply to the caller's event
loop (``_zenoh.LoopHandoff``), where it updates the arm's state (latest joint state, sim time, parameters,
goal statuses) and feeds the subscriptions; every wait is the caller's own. Inputs are checked here
with the very rules ``Arm`` uses (``arm_async._inputs``, ``Params``), so a bad value raises the same
typed error without a round trip; everything else (the safe zone, planning) is decided by the served
arm and its error comes back by type.

Loss. The server holds a liveliness token; when it lapses (the server stopped serving, its process
died, the network went away: about a second at most), every wait of this arm raises
``ConnectionLost`` and so does every later call. The connection does not come back: open a new one.
"""

from __future__ import annotations

import logging
import os
import uuid
from collections.abc import AsyncIterator, Callable, Iterable, Mapping
from contextlib import asynccontextmanager
from typing import TYPE_CHECKING, Any, TypeVar

import anyio

from .._inputs import goal_options, targets
from .._inputs import seconds as _seconds
from .._scopes import DeadlineScope
from ..errors import (
    ArmClosed,
    ArmError,
    GoalRejected,
    InvalidCommand,
    MoveAborted,
    MoveCanceled,
    MoveError,
    MovePreempted,
    ParameterError,
    RenderError,
    SimulationError,
)
from ..goals import TRANSITIONS, Feedback, GoalHandle, GoalStatus, MoveResult
from ..messages import Frame, JointState
from ..params import Params, ParamSet, ParamSpec, Value
from ..topics import Subscription, Topic
from . import _zenoh, wire
from .errors import Busy, ConnectionLost, ProtocolError, UnknownGoal, require_zenoh

if TYPE_CHECKING:
    from ..camera import CameraConfig

__all__ = ("RemoteArm", "RemoteCancelScope", "RemoteGoalHandle", "RemoteParams", "connect")

log = logging.getLogger("arm_async.remote")

T = TypeVar("T")

#: Wall time [s] a control request (goal, cancel, command, parameters) may take before the server is
#: taken for lost; waits that last as long as the arm decides (results, sleeps) have none.
REQUEST_TIMEOUT = 10.0
#: Wall time [s] ``connect`` waits for the server's description and its first joint state.
CONNECT_TIMEOUT = 5.0
#: Wall time [s] leaving ``connect`` waits for the results of the goals it canceled.
LEAVE_TIMEOUT = 3.0
_FOREVER = 1e9

_ERRORS: Mapping[str, type[Exception]] = {
    "GoalRejected": GoalRejected, "InvalidCommand": InvalidCommand, "ParameterError": ParameterError,
    "ArmClosed": ArmClosed, "SimulationError": SimulationError, "ProtocolError": ProtocolError,
    "UnknownGoal": UnknownGoal, "Busy": Busy, "ArmError": ArmError, "ValueError": ValueError,
    "RenderError": RenderError,
}
_OUTCOME_ERRORS: Mapping[GoalStatus, type[MoveError]] = {
    GoalStatus.ABORTED: MoveAborted, GoalStatus.CANCELED: MoveCanceled, GoalStatus.PREEMPTED: MovePreempted,
}


@asynccontextmanager
async def connect(
    endpoint: str | Iterable[str] = "tcp/127.0.0.1:7447",
    *,
    prefix: str = "simple_arm",
    zenoh_config: str | os.PathLike[str] | Mapping[str, object] | None = None,
) -> AsyncIterator[RemoteArm]:
    """Reach the arm served under ``prefix`` at ``endpoint``; the connection lasts as long as the block.

    Args:
        endpoint: Where the server (or a Zenoh router in front of it) listens.
        prefix: The prefix it serves the arm under.
        zenoh_config: Zenoh's own configuration, as for ``serve`` (a JSON5 file, or a mapping of
            ``"path/to/key": value``): the TLS root certificate, the user and password, ...

    Leaving the block cancels the goals this client sent that still run, waits (at most 3 s) for
    their results, withdraws the client's liveliness token and closes the Zenoh session.

    Raises:
        ConnectionLost: nothing answers at ``endpoint`` (no server, a TLS or password mismatch:
            Zenoh refuses the session without saying why), or no arm is served there under ``prefix``.
    """
    require_zenoh()
    keys = wire.Keys(prefix)
    endpoints = [endpoint] if isinstance(endpoint, str) else list(endpoint)
    where = ", ".join(endpoints)
    conf = _zenoh.session_config("client", connect=endpoints, user=zenoh_config)
    session = await _zenoh.aopen_session(conf, lambda why: ConnectionLost(
        f"cannot reach {where}: {why} (is `arm-async serve` running there? with TLS or a password, check "
        "the certificate and credentials in --zenoh-config)"))
    arm: RemoteArm | None = None
    try:
        arm = RemoteArm(session, keys, where)
        await arm._start()
        try:
            yield arm
        finally:
            with anyio.CancelScope(shield=True):
                await arm._leave()
    finally:
        try:
            if arm is not None:
                arm._close()
        finally:
            await _zenoh.aclose_session(session)


class _LossTopic(Topic[T]):
    """A topic whose subscriptions raise the connection's loss instead of ending quietly."""

    __slots__ = ("error",)

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.error: BaseException | None = None

    def _new_subscription(self, queue_size: int) -> Subscription[T]:
        return _LossSubscription(self, queue_size)

    def close_with(self, error: BaseException) -> None:
        if not self.closed:
            self.error = error
            self.close()


class _LossSubscription(Subscription[T]):
    __slots__ = ()

    async def receive(self) -> T:
        try:
            return await super().receive()
        except anyio.EndOfStream:
            error = self._topic.error  # type: ignore[attr-defined]
            if error is not None:
                raise error from None
            raise


class RemoteGoalHandle(GoalHandle):
    """A goal on a served arm: the ``GoalHandle`` of ``Arm``, over the wire.

    ``cancel()`` turns the status CANCELING at once and sends the cancel (the server brakes at its
    next tick); ``wait()`` returns the result, or raises ``ConnectionLost`` if the server went away
    first. ``goal_id`` is the goal's id on the wire (a UUID, as ROS 2's).
    """

    def __init__(self, arm: RemoteArm, accepted: wire.Accepted) -> None:
        super().__init__(accepted.id, accepted.requested, accepted.target, accepted.clamped, accepted.speed,
                         ParamSet(accepted.params), accepted.accepted_at, accepted.planned_duration)
        self.goal_id = accepted.goal_id
        self._arm = arm
        self._error: BaseException | None = None
        self._feedback = _LossTopic(f"goal {accepted.id} feedback")
        self._transition(GoalStatus.EXECUTING)

    def __repr__(self) -> str:
        return f"<RemoteGoalHandle #{self.id} {self._status.name} target={self.target}>"

    def cancel(self) -> bool:
        """Ask the served arm to brake and end this goal CANCELED (see ``GoalHandle.cancel``)."""
        requested = super().cancel()
        if requested:
            self._arm._send_cancel(self.goal_id)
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


class RemoteParams(Params):
    """The served arm's parameters: read like a dict, set with the validation of ``Params``.

    Reading gives the latest values the server announced (``parameter_events``). Setting checks the
    whole set here (a bad value raises ``ParameterError`` at once and changes nothing), then sends
    the change; the server applies changes and goals in the order they were sent, so a goal sent
    after a change obeys it. ``await wait_applied()`` waits until the server has applied every change
    sent from here, and raises the ``ParameterError`` of one it refused (another client's change
    made it invalid meanwhile), after which the values are the server's again.
    """

    def __init__(self, arm: RemoteArm, values: Mapping[str, Value], specs: Mapping[str, ParamSpec],
                 revision: int) -> None:
        super().__init__(None, specs)
        Params.update(self, values)
        self._arm = arm
        self._revision = revision
        self._in_flight = 0
        self._failures: list[ParameterError] = []
        self._idle = anyio.Event()
        self._idle.set()

    def update(self, values: Mapping[str, object] | None = None, /, **kwargs: object) -> None:
        """Set several parameters at once on the served arm: all of them, or (on any error) none."""
        self._arm._check()
        changes = dict(values or {}, **kwargs)
        Params.update(self, changes)
        self._in_flight += 1
        if self._idle.is_set():
            self._idle = anyio.Event()
        payload = wire.encode_set_parameters({name: self._values[name] for name in changes})
        self._arm._send(self._arm._keys.set_parameters, payload, self._applied)

    async def wait_applied(self) -> None:
        """Wait until the server has applied every change sent from here; raise the first refusal."""
        await self._idle.wait()
        self._arm._check()
        if self._failures:
            error, self._failures = self._failures[0], []
            raise error

    def _applied(self, pending: _zenoh.Pending) -> None:
        self._in_flight -= 1
        ok, data = pending.replies[0] if pending.replies else (False, b"")
        if ok:
            try:
                values, revision, stamp = wire.decode_parameters(data)
            except ProtocolError as exc:
                log.warning("bad set_parameters reply: %s", exc)
            else:
                self._arm._saw(stamp)
                self._set(values, revision, force=True)
        elif pending.replies:
            error = self._arm._error_from(data, "params.update")
            log.warning("the served arm refused a parameter change: %s", error)
            self._failures.append(error if isinstance(error, ParameterError) else ParameterError(str(error)))
            self._arm._send(self._arm._keys.get_parameters, wire.dump({}), self._resync)
        if self._in_flight == 0:
            self._idle.set()

    def _resync(self, pending: _zenoh.Pending) -> None:
        if pending.replies and pending.replies[0][0]:
            values, revision, _ = wire.decode_parameters(pending.replies[0][1])
            self._set(values, revision, force=True)

    def _set(self, values: Mapping[str, Value], revision: int, force: bool = False) -> None:
        """Values from the server (a reply, or an event): newer ones, and while no change of ours is
        in flight (a reply is newer than the change it answers)."""
        if revision < self._revision or (self._in_flight and not force):
            return
        self._revision = revision
        self._values = {k: tuple(v) if isinstance(v, (list, tuple)) else float(v) for k, v in values.items()
                        if k in self.specs}
        self._snapshot = None


class RemoteCancelScope(DeadlineScope):
    """A cancel scope cancelled when the served arm's sim time reaches ``deadline`` [s], as this
    client hears it: on the first joint state stamped at or after it (they come every 20 ms of sim
    time). ``RemoteArm.move_on_after`` and friends; used like anyio's ``move_on_after``."""

    def __init__(self, arm: RemoteArm, deadline: float, *, fail: bool) -> None:
        super().__init__(fail=fail)
        self._arm_of = arm
        self.deadline = deadline
        """The deadline [sim s]."""
        self._fired = False

    def _deadline(self) -> float:
        return self.deadline

    def _fire(self) -> None:
        self._fired = True
        self._scope.cancel()

    def _arm(self) -> None:
        if self._arm_of.time >= self.deadline:
            self._fire()
        else:
            self._arm_of._deadlines.add(self)

    def _disarm(self) -> bool:
        self._arm_of._deadlines.discard(self)
        return self._fired


class RemoteArm:
    """A served arm, reached over Zenoh: the API of ``Arm`` (see ``connect``).

    Differences, all from being elsewhere: ``time`` is the latest sim time heard from the server (joint
    states come at 50 Hz of sim time); ``sleep`` and ``wait_until`` wait on the server's clock, exact
    to its tick, plus the network's latency; the sim-time cancel scopes (``move_on_after``, ...) fire
    on the first joint state at or past their deadline (20 ms of sim time at most, plus latency);
    ``command`` raises the server's refusal of a command at the next ``command``; there is no
    ``call_in_sim`` and no observer (they run inside the stepping task).
    """

    def __init__(self, session: Any, keys: wire.Keys, where: str) -> None:
        self._session = session
        self._keys = keys
        self.endpoint = where
        """Where the server was reached."""
        self.client_id = uuid.uuid4().hex
        """This connection's id on the wire (its liveliness token)."""
        self._bridge: _zenoh.LoopHandoff | None = None
        self._decls: list[Any] = []
        self._lost: BaseException | None = None
        self._closed = False
        self._pending: set[_zenoh.Pending] = set()
        self._handles: dict[str, RemoteGoalHandle] = {}
        self._time = 0.0
        self._latest: JointState | None = None
        self._first_state = anyio.Event()
        self._states: _LossTopic[JointState] = _LossTopic("joint_states")
        self._frames: _LossTopic[Frame] = _LossTopic("rgb_camera/image_raw")
        self._feedback: _LossTopic[tuple[str, Feedback]] = _LossTopic("safe_move feedback")
        self._frame_sub: Any = None
        self._command_error: BaseException | None = None
        self.bad_messages = 0
        """Messages from the server that broke the wire and were dropped."""
        self._info: wire.Info | None = None
        self._params: RemoteParams | None = None
        self._deadlines: set[RemoteCancelScope] = set()

    def __repr__(self) -> str:
        state = "lost" if self._lost else "closed" if self._closed else f"t={self._time:.3f}s"
        return f"<RemoteArm {self._keys.prefix!r} at {self.endpoint} joints={len(self.joint_names)} {state}>"

    # -- the connection --------------------------------------------------------------------------

    async def _start(self) -> None:
        s, k = self._session, self._keys
        bridge = self._bridge = _zenoh.LoopHandoff()
        live = s.liveliness()
        self._decls.append(live.declare_subscriber(k.server_token, bridge.handler(self._on_server), history=True))
        data = await self._request(k.info, wire.dump({}), "connect", timeout=CONNECT_TIMEOUT)
        self._info = wire.decode_info(data)
        values, revision, stamp = wire.decode_parameters(
            await self._request(k.get_parameters, wire.dump({}), "connect"), "get_parameters reply")
        self._saw(stamp)
        self._params = RemoteParams(self, values, self._info.specs, revision)
        self._decls.append(live.declare_token(k.client_token(self.client_id)))
        for key, fn in ((k.joint_states, self._on_joint_state), (k.feedback, self._on_feedback),
                        (k.status, self._on_status), (k.parameter_events, self._on_parameter_event)):
            self._decls.append(s.declare_subscriber(key, bridge.handler(fn)))
        with anyio.move_on_after(CONNECT_TIMEOUT):
            await self._first_state.wait()
        self._check()
        if self._latest is None:
            raise ConnectionLost(f"{k.prefix} at {self.endpoint} sent no joint state within {CONNECT_TIMEOUT:g} s")

    async def _leave(self) -> None:
        """Cancel this client's running goals and wait (briefly) for their results."""
        running = [h for h in self._handles.values() if not h.done]
        if self._lost is None and running:
            for handle in running:
                handle.cancel()
            with anyio.move_on_after(LEAVE_TIMEOUT):
                for handle in running:
                    await handle._done.wait()
        self._closed = True
        self._lose(ArmClosed(f"the connection to {self._keys.prefix} was closed: its connect block has ended"))

    def _close(self) -> None:
        self._closed = True
        if self._bridge is not None:
            self._bridge.close()
        _zenoh.undeclare_all(self._decls)
        if self._frame_sub is not None:
            self._frame_sub = None

    def _on_server(self, sample: Any) -> None:
        zenoh: Any = require_zenoh()
        if sample.kind == zenoh.SampleKind.DELETE:
            self._lose(ConnectionLost(
                f"the server of {self._keys.prefix!r} at {self.endpoint} went away (it stopped serving, its process "
                f"ended or the network failed) at about t={self._time:.3f} s; open a new connection"))

    def _lose(self, error: BaseException) -> None:
        if self._lost is not None:
            return
        self._lost = error
        for pending in list(self._pending):
            pending.fail(error)
        for handle in self._handles.values():
            handle._lose(error)
        for topic in (self._states, self._frames, self._feedback):
            topic.close_with(error)
        self._first_state.set()
        if self._params is not None:
            self._params._idle.set()

    def _check(self) -> None:
        if self._lost is not None:
            raise self._lost
        if self._closed:
            raise ArmClosed(f"the connection to {self._keys.prefix} is closed: its connect block has ended")

    def _saw(self, stamp: float) -> None:
        self._time = max(self._time, stamp)

    def _error_from(self, data: bytes, what: str) -> BaseException:
        if data == b"Timeout":
            return ConnectionLost(f"{what}: {self._keys.prefix} at {self.endpoint} did not reply in time")
        name, message = wire.decode_error(data)
        return _ERRORS.get(name, ArmError)(message)

    # The timeout is Zenoh's query timeout [s], handed to the session (its "Timeout" reply becomes
    # ConnectionLost); this coroutine waits for the query's end, which Zenoh guarantees, not for a deadline.
    async def _request(self, key: str, payload: bytes, what: str, timeout: float = REQUEST_TIMEOUT) -> bytes:  # noqa: ASYNC109
        """One query and its reply's payload; the server's error as its type, loss as ``ConnectionLost``."""
        self._check()
        assert self._bridge is not None
        pending = _zenoh.get(self._session, self._bridge, key, payload, timeout)
        self._pending.add(pending)
        try:
            await pending.done.wait()
        finally:
            self._pending.discard(pending)
        if not pending.replies:
            if pending.error is not None:
                raise pending.error
            self._check()
            raise ConnectionLost(f"{what}: no reply from {self._keys.prefix!r} at {self.endpoint} (no arm is served "
                                 "there under that prefix, or the server went away; `arm-async list` shows what is)")
        ok, data = pending.replies[0]
        if not ok:
            raise self._error_from(data, what)
        return data

    def _send(self, key: str, payload: bytes, on_done: Callable[[_zenoh.Pending], None] | None = None,
              timeout: float = REQUEST_TIMEOUT) -> None:
        """A query whose reply is handled by ``on_done`` on the loop (synchronous callers)."""
        assert self._bridge is not None
        _zenoh.get(self._session, self._bridge, key, payload, timeout, on_done)

    # -- handlers (on the event loop) ------------------------------------------------------------

    def _decode(self, decode: Callable[[bytes], T], sample: Any) -> T | None:
        try:
            return decode(sample.payload.to_bytes())
        except ProtocolError as exc:
            self.bad_messages += 1
            log.debug("dropped a bad message on %s: %s", sample.key_expr, exc)
            return None

    def _on_joint_state(self, sample: Any) -> None:
        state = self._decode(wire.decode_joint_state, sample)
        if state is None or self._lost is not None:
            return
        self._latest = state
        self._saw(state.stamp)
        self._first_state.set()
        self._states.publish(state)
        if self._deadlines:
            for scope in [d for d in self._deadlines if d.deadline <= self._time]:
                self._deadlines.discard(scope)
                scope._fire()

    def _on_feedback(self, sample: Any) -> None:
        item = self._decode(wire.decode_feedback, sample)
        if item is None or self._lost is not None:
            return
        goal_id, fb = item
        self._saw(fb.stamp)
        self._feedback.publish(item)
        handle = self._handles.get(goal_id)
        if handle is not None and not handle.done:
            handle._update(fb.status)
            handle._feedback.publish(fb)

    def _on_status(self, sample: Any) -> None:
        item = self._decode(wire.decode_status, sample)
        if item is None:
            return
        stamp, goals = item
        self._saw(stamp)
        for info in goals:
            handle = self._handles.get(info.goal_id)
            if handle is not None and not handle.done:
                handle._update(info.status)

    def _on_parameter_event(self, sample: Any) -> None:
        item = self._decode(lambda b: wire.decode_parameters(b, "parameter event"), sample)
        if item is not None and self._params is not None:
            values, revision, stamp = item
            self._saw(stamp)
            self._params._set(values, revision)

    def _on_frame(self, sample: Any) -> None:
        if not self._frames.subscribed:  # nobody watches any more: let the server stop rendering
            self._drop_frames()
            return
        payload = sample.payload.to_bytes()
        if str(sample.encoding) == "application/json":  # not a frame: the served camera failed
            name, message = wire.decode_error(payload)
            if name == "RenderError":
                self._frames.close(RenderError(f"the camera of {self.prefix} failed: {message}"))
                self._drop_frames()
            else:
                self.bad_messages += 1
            return
        frame = self._decode(wire.decode_frame, sample)
        if frame is not None and self._lost is None:
            self._frames.publish(frame)

    def _drop_frames(self) -> None:
        sub, self._frame_sub = self._frame_sub, None
        if sub is not None:
            self._decls.remove(sub)
            sub.undeclare()

    # -- the API of Arm --------------------------------------------------------------------------

    @property
    def info(self) -> wire.Info:
        """What the server told about the arm at connection (joints, parameters, camera, keys)."""
        assert self._info is not None
        return self._info

    @property
    def prefix(self) -> str:
        """The prefix the arm is served under."""
        return self._keys.prefix

    @property
    def time(self) -> float:
        """The latest sim time [s] heard from the server (its joint states come at 50 Hz of sim time)."""
        return self._time

    @property
    def dt(self) -> float:
        """The served arm's control period [s]."""
        return self.info.dt

    @property
    def realtime(self) -> bool:
        """Whether the served arm is paced to the wall clock."""
        return self.info.realtime

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The arm's joints, in the order of every tuple it takes and gives."""
        return self.info.joints

    @property
    def home(self) -> tuple[float, ...]:
        """The scene's ``home`` keyframe for the arm's joints [rad or m]."""
        return self.info.home

    @property
    def joint_state(self) -> JointState:
        """The latest joint state received."""
        assert self._latest is not None
        return self._latest

    @property
    def camera(self) -> CameraConfig | None:
        """The served camera's ``CameraConfig``, or None when it is off."""
        cam = self.info.camera
        if cam is None:
            return None
        from ..camera import CameraConfig

        return CameraConfig(**cam)

    @property
    def params(self) -> RemoteParams:
        """The served arm's parameters (``RemoteParams``)."""
        assert self._params is not None
        return self._params

    async def sleep(self, seconds: float) -> None:
        """Wait ``seconds`` [s] of the served arm's sim time (from when the server gets the request)."""
        s = _seconds("seconds", seconds)
        self._saw(wire.decode_stamp(await self._request(self._keys.sleep, wire.encode_sleep(seconds=s), "sleep",
                                                        timeout=_FOREVER), "sleep reply"))

    async def wait_until(self, t: float) -> None:
        """Wait until the served arm's sim time ``t`` [s]."""
        s = _seconds("t", t)
        self._saw(wire.decode_stamp(await self._request(self._keys.sleep, wire.encode_sleep(until=s), "wait_until",
                                                        timeout=_FOREVER), "sleep reply"))

    def move_on_at(self, t: float) -> RemoteCancelScope:
        """A cancel scope cancelled at the served arm's sim time ``t`` [s] (heard from its joint
        states, every 20 ms of sim time); like ``Arm.move_on_at``."""
        self._check()
        return RemoteCancelScope(self, _seconds("t", t), fail=False)

    def move_on_after(self, seconds: float) -> RemoteCancelScope:
        """A cancel scope cancelled ``seconds`` [s] of sim time after ``time`` (the latest heard)."""
        return self.move_on_at(self._time + _seconds("seconds", seconds))

    def fail_at(self, t: float) -> RemoteCancelScope:
        """Like ``move_on_at``, but leaving the scope by its deadline raises ``TimeoutError``."""
        self._check()
        return RemoteCancelScope(self, _seconds("t", t), fail=True)

    def fail_after(self, seconds: float) -> RemoteCancelScope:
        """Like ``move_on_after``, but leaving the scope by its deadline raises ``TimeoutError``."""
        return self.fail_at(self._time + _seconds("seconds", seconds))

    def joint_states(self, queue_size: int = 10) -> Subscription[JointState]:
        """Joint states at 50 Hz of sim time; keeps the newest ``queue_size`` unread. Raises
        ``ConnectionLost`` from ``receive`` when the server goes away."""
        self._check()
        return self._states.subscribe(queue_size)

    def frames(self, queue_size: int = 1) -> Subscription[Frame]:
        """Camera frames at the camera rate; the server renders only while somebody subscribes."""
        self._check()
        if self.info.camera is None:
            raise RenderError(f"the camera of {self.prefix} is off: serve an arm opened with camera=True to get frames")
        sub = self._frames.subscribe(queue_size)
        if self._frame_sub is None and not self._frames.closed:  # once the camera failed, no more
            assert self._bridge is not None
            self._frame_sub = self._session.declare_subscriber(self._keys.image, self._bridge.handler(self._on_frame))
            self._decls.append(self._frame_sub)
        return sub

    def action_feedback(self, queue_size: int = 10) -> Subscription[tuple[str, Feedback]]:
        """Every goal's feedback on the served arm, as (goal id, ``Feedback``): the action's feedback topic."""
        self._check()
        return self._feedback.subscribe(queue_size)

    def command(self, *target: float | Mapping[str, float]) -> None:
        """Stream a position target [rad] to the served arm (see ``Arm.command``).

        Raises:
            InvalidCommand: a value that is not a finite number within ±1000 rad, the wrong number of
                values or an unknown joint name (checked here); or the server's refusal of the
                previous command (too far to reach, a planning failure).
        """
        self._check()
        checked = targets(target, self.joint_names, "command", InvalidCommand)
        error, self._command_error = self._command_error, None
        if error is not None:
            raise error
        self._send(self._keys.command, wire.encode_command(checked), self._commanded)

    def _commanded(self, pending: _zenoh.Pending) -> None:
        if pending.replies:
            ok, data = pending.replies[0]
            if ok:
                self._saw(wire.decode_stamp(data, "command reply"))
            elif self._command_error is None:
                self._command_error = self._error_from(data, "command")

    async def start_move(
        self, *target: float | Mapping[str, float], clamp: bool = True, speed: float = 1.0
    ) -> RemoteGoalHandle:
        """Send a safe_move goal; returns its handle once the served arm has accepted it and it executes.

        Arguments and errors as ``Arm.start_move`` (``GoalRejected``), plus ``ConnectionLost``.
        """
        self._check()
        checked = targets(target, self.joint_names, "start_move", GoalRejected)
        clamp, speed = goal_options(clamp, speed, GoalRejected)
        goal_id = uuid.uuid4().hex
        payload = wire.encode_goal(goal_id, self.client_id, checked, clamp, speed)
        try:
            data = await self._request(self._keys.send_goal, payload, "start_move")
        except anyio.get_cancelled_exc_class():
            if self._lost is None and not self._closed:
                self._send_cancel(goal_id)  # it may have been accepted meanwhile
            raise
        accepted = wire.decode_accepted(data, len(self.joint_names))
        self._saw(accepted.stamp)
        handle = RemoteGoalHandle(self, accepted)
        self._handles[goal_id] = handle
        self._fetch_result(handle, tries=3)
        return handle

    def _fetch_result(self, handle: RemoteGoalHandle, tries: int) -> None:
        def done(pending: _zenoh.Pending) -> None:
            if pending.replies:
                ok, data = pending.replies[0]
                if ok:
                    try:
                        _, result = wire.decode_result(data, len(self.joint_names))
                    except ProtocolError as exc:
                        handle._lose(exc)
                        return
                    handle._end(result)
                else:
                    handle._lose(self._error_from(data, "the goal's result"))
            elif self._lost is not None:
                handle._lose(self._lost)
            elif tries > 1:
                self._fetch_result(handle, tries - 1)
            else:
                handle._lose(ConnectionLost(f"the result of goal #{handle.id} never came from {self.prefix}"))

        self._send(self._keys.get_result, wire.encode_goal_ref(handle.goal_id), done, timeout=_FOREVER)

    def _send_cancel(self, goal_id: str) -> None:
        if self._lost is None and self._bridge is not None and not self._bridge.closed:
            self._send(self._keys.cancel_goal, wire.encode_goal_ref(goal_id))

    async def safe_move(
        self, *target: float | Mapping[str, float], clamp: bool = True, speed: float = 1.0
    ) -> MoveResult:
        """Move to the target and return when the arm is there (see ``Arm.safe_move``): raises
        ``MoveAborted`` / ``MoveCanceled`` / ``MovePreempted`` carrying the result; cancelling the
        awaiting task cancels the goal."""
        handle = await self.start_move(*target, clamp=clamp, speed=speed)
        try:
            result = await handle.wait()
        except BaseException:
            handle.cancel()
            raise
        if result.status is not GoalStatus.SUCCEEDED:
            raise _OUTCOME_ERRORS[result.status](result)
        return result

    async def cancel_all(self) -> list[str]:
        """Cancel every goal running on the served arm, whoever sent it; returns their goal ids."""
        data = await self._request(self._keys.cancel_goal, wire.encode_goal_ref(None), "cancel_all")
        _, canceling, stamp = wire.decode_cancel_reply(data)
        self._saw(stamp)
        return canceling

    async def aclose(self) -> None:
        """Cancel this client's goals and close the connection (the block's end does it too)."""
        with anyio.CancelScope(shield=True):
            await self._leave()
