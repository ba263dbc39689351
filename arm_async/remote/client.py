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

``RemoteArm`` is a facade over one owner per job: ``_link.Link`` (the session, its queries and their
loss), ``_streams.Streams`` (the topics: joint states, frames, feedback, statuses, parameter events,
commands), ``_goals.Goals`` (this client's goals), ``_clock.HeardClock`` (the sim time heard) and
``RemoteParams`` (``params``).
"""

from __future__ import annotations

import os
import uuid
from collections.abc import AsyncIterator, Iterable, Mapping
from contextlib import asynccontextmanager
from typing import TYPE_CHECKING, Any

import anyio

from .._inputs import goal_options, targets
from .._inputs import seconds as _seconds
from ..errors import (
    ArmClosed,
    GoalRejected,
    InvalidCommand,
    MoveAborted,
    MoveCanceled,
    MoveError,
    MovePreempted,
    RenderError,
)
from ..goals import Feedback, GoalStatus, MoveResult
from ..messages import Frame, JointState
from ..topics import Subscription
from . import _zenoh, wire
from ._clock import HeardClock
from ._goals import Goals
from ._link import FOREVER, REQUEST_TIMEOUT, Link
from ._streams import Streams
from .errors import ConnectionLost, require_zenoh
from .handles import RemoteCancelScope, RemoteGoalHandle
from .params import RemoteParams

if TYPE_CHECKING:
    from ..camera import CameraConfig

__all__ = ("RemoteArm", "RemoteCancelScope", "RemoteGoalHandle", "RemoteParams", "connect")

#: Wall time [s] ``connect`` waits for the server's description and its first joint state.
CONNECT_TIMEOUT = 5.0
#: Wall time [s] leaving ``connect`` waits for the results of the goals it canceled.
LEAVE_TIMEOUT = 3.0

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
        self._link = Link(session, keys, where)
        self._clock = HeardClock()
        self._goals = Goals(self._link, self._clock)
        self._streams = Streams(self._link, self._clock, self._goals.handles)
        self._info: wire.Info | None = None
        self._params: RemoteParams | None = None

    def __repr__(self) -> str:
        link = self._link
        state = "lost" if link.lost else "closed" if link.closed else f"t={self._clock.time:.3f}s"
        return f"<RemoteArm {self._keys.prefix!r} at {self.endpoint} joints={len(self.joint_names)} {state}>"

    @property
    def bad_messages(self) -> int:
        """Messages from the server that broke the wire and were dropped."""
        return self._streams.bad_messages

    # -- the connection --------------------------------------------------------------------------

    async def _start(self) -> None:
        link, k = self._link, self._keys
        live = link.open(self._on_server)
        data = await link.request(k.info, wire.dump({}), "connect", timeout=CONNECT_TIMEOUT)
        self._info = wire.decode_info(data)
        values, revision, stamp = wire.decode_parameters(
            await link.request(k.get_parameters, wire.dump({}), "connect"), "get_parameters reply")
        self._clock.saw(stamp)
        self._params = RemoteParams(link, self._clock, values, self._info.specs, revision)
        link.decls.append(live.declare_token(k.client_token(self.client_id)))
        await self._streams.start(self._params, CONNECT_TIMEOUT)

    async def _leave(self) -> None:
        """Cancel this client's running goals and wait (briefly) for their results."""
        await self._goals.cancel_running(LEAVE_TIMEOUT)
        self._link.closed = True
        self._lose(ArmClosed(f"the connection to {self._keys.prefix} was closed: its connect block has ended"))

    def _close(self) -> None:
        self._link.close()
        self._streams.close()

    def _on_server(self, sample: Any) -> None:
        zenoh: Any = require_zenoh()
        if sample.kind == zenoh.SampleKind.DELETE:
            self._lose(ConnectionLost(
                f"the server of {self._keys.prefix!r} at {self.endpoint} went away (it stopped serving, its process "
                f"ended or the network failed) at about t={self._clock.time:.3f} s; open a new connection"))

    def _lose(self, error: BaseException) -> None:
        if self._link.lost is not None:
            return
        self._link.lose(error)
        self._goals.lose(error)
        self._streams.lose(error)
        if self._params is not None:
            self._params._idle.set()

    # The CLI tools' raw request (``arm-async cancel``).
    async def _request(self, key: str, payload: bytes, what: str, timeout: float = REQUEST_TIMEOUT) -> bytes:  # noqa: ASYNC109
        return await self._link.request(key, payload, what, timeout)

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
        return self._clock.time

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
        latest = self._streams.latest
        assert latest is not None
        return latest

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
        self._clock.saw(wire.decode_stamp(await self._link.request(self._keys.sleep, wire.encode_sleep(seconds=s),
                                                               "sleep", timeout=FOREVER), "sleep reply"))

    async def wait_until(self, t: float) -> None:
        """Wait until the served arm's sim time ``t`` [s]."""
        s = _seconds("t", t)
        self._clock.saw(wire.decode_stamp(await self._link.request(self._keys.sleep, wire.encode_sleep(until=s),
                                                               "wait_until", timeout=FOREVER), "sleep reply"))

    def move_on_at(self, t: float) -> RemoteCancelScope:
        """A cancel scope cancelled at the served arm's sim time ``t`` [s] (heard from its joint
        states, every 20 ms of sim time); like ``Arm.move_on_at``."""
        self._link.check()
        return RemoteCancelScope(self._clock, _seconds("t", t), fail=False)

    def move_on_after(self, seconds: float) -> RemoteCancelScope:
        """A cancel scope cancelled ``seconds`` [s] of sim time after ``time`` (the latest heard)."""
        return self.move_on_at(self._clock.time + _seconds("seconds", seconds))

    def fail_at(self, t: float) -> RemoteCancelScope:
        """Like ``move_on_at``, but leaving the scope by its deadline raises ``TimeoutError``."""
        self._link.check()
        return RemoteCancelScope(self._clock, _seconds("t", t), fail=True)

    def fail_after(self, seconds: float) -> RemoteCancelScope:
        """Like ``move_on_after``, but leaving the scope by its deadline raises ``TimeoutError``."""
        return self.fail_at(self._clock.time + _seconds("seconds", seconds))

    def joint_states(self, queue_size: int = 10) -> Subscription[JointState]:
        """Joint states at 50 Hz of sim time; keeps the newest ``queue_size`` unread. Raises
        ``ConnectionLost`` from ``receive`` when the server goes away."""
        self._link.check()
        return self._streams.joint_states(queue_size)

    def frames(self, queue_size: int = 1) -> Subscription[Frame]:
        """Camera frames at the camera rate; the server renders only while somebody subscribes."""
        self._link.check()
        if self.info.camera is None:
            raise RenderError(f"the camera of {self.prefix} is off: serve an arm opened with camera=True to get frames")
        return self._streams.frames(queue_size)

    def action_feedback(self, queue_size: int = 10) -> Subscription[tuple[str, Feedback]]:
        """Every goal's feedback on the served arm, as (goal id, ``Feedback``): the action's feedback topic."""
        self._link.check()
        return self._streams.action_feedback(queue_size)

    def command(self, *target: float | Mapping[str, float]) -> None:
        """Stream a position target [rad] to the served arm (see ``Arm.command``).

        Raises:
            InvalidCommand: a value that is not a finite number within ±1000 rad, the wrong number of
                values or an unknown joint name (checked here); or the server's refusal of the
                previous command (too far to reach, a planning failure).
        """
        self._link.check()
        checked = targets(target, self.joint_names, "command", InvalidCommand)
        self._streams.command(checked)

    async def start_move(
        self, *target: float | Mapping[str, float], clamp: bool = True, speed: float = 1.0
    ) -> RemoteGoalHandle:
        """Send a safe_move goal; returns its handle once the served arm has accepted it and it executes.

        Arguments and errors as ``Arm.start_move`` (``GoalRejected``), plus ``ConnectionLost``.
        """
        self._link.check()
        checked = targets(target, self.joint_names, "start_move", GoalRejected)
        clamp, speed = goal_options(clamp, speed, GoalRejected)
        goal_id = uuid.uuid4().hex
        payload = wire.encode_goal(goal_id, self.client_id, checked, clamp, speed)
        return await self._goals.send(goal_id, payload, len(self.joint_names))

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
        data = await self._link.request(self._keys.cancel_goal, wire.encode_goal_ref(None), "cancel_all")
        _, canceling, stamp = wire.decode_cancel_reply(data)
        self._clock.saw(stamp)
        return canceling

    async def aclose(self) -> None:
        """Cancel this client's goals and close the connection (the block's end does it too)."""
        with anyio.CancelScope(shield=True):
            await self._leave()
