"""The Foxglove live view (``foxglove``): the SDK's WebSocket server, fed from an open arm.

Open ``https://app.foxglove.dev`` (or the desktop app), "Open connection", ``ws://127.0.0.1:8765``.
The server advertises the channels of ``arm_async.viz.channels`` (joint states, the camera, the
frame of every body and the arm's geometry for the 3D panel, goal status and feedback) and the
arm's parameters. Its clock is sim time (``broadcast_time``).

Who may move the arm. Read-only by default: no service, and a parameter set is refused with a
status message. With ``control=True`` the services ``/arm_mover/safe_move`` and
``/arm_mover/cancel`` are advertised and parameters can be set (validated as
``arm.params.update``: a set with any bad value changes nothing), by the clients the gate
(``arm_async.viz.gate``) vouched for: native clients and the allowed web pages (``origins``); any
other page may watch only.

Threads: the server runs on the SDK's Rust threads. Its service and parameter callbacks run on
those threads too; they never touch the arm. A safe_move is handed to the event loop with one
``call_soon_threadsafe`` (trio: ``TrioToken.run_sync_soon``) and served there by the view's own
task, its SDK thread waiting ``WAIT_BOUND`` at most; a cancel is handed over the same way but
answered by the loop at its next turn, queued behind nothing. A parameter set is validated against
a copy of the values the event loop keeps current, then applied on the event loop the same way;
status messages are published from the event loop, never from a callback. Nothing runs per tick
on another thread.
"""

from __future__ import annotations

import concurrent.futures
import ipaddress
import json
import logging
import os
import secrets
import ssl
import time
import urllib.parse
import warnings
from collections.abc import AsyncIterator, Awaitable, Callable, Iterable, Mapping
from contextlib import asynccontextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import anyio
import anyio.abc
import anyio.lowlevel

from ..errors import ArmError, ParameterError
from ._deps import need

need("foxglove", "the Foxglove live view")
from foxglove.websocket import ServerListener

from ..remote._zenoh import InsecureListenWarning  # the class only: no Zenoh is imported
from .channels import JPEG_QUALITY, TOPICS, ns
from .feed import ChannelFeed
from .gate import DEFAULT_ORIGINS, Gate, normalize_origin
from .recorder import recording

if TYPE_CHECKING:
    from ..goals import GoalHandle, MoveResult
    from ..interface import LocalArmLike

__all__ = ("DEFAULT_HOST", "DEFAULT_ORIGINS", "DEFAULT_PORT", "SERVICES", "InsecureListenWarning", "LiveView",
           "foxglove", "is_loopback_host")

log = logging.getLogger("arm_async.viz")

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765
#: Outgoing messages buffered per client at most (the oldest data message is dropped beyond).
BACKLOG = 32
#: Time broadcasts per second of wall time at most.
TIME_RATE = 60.0
#: Service calls in flight at most (each holds one of the SDK's threads until answered); a cancel
#: is never counted nor refused.
MAX_PENDING = 64
#: How long a ``wait=true`` safe_move holds its SDK thread at most [s of wall time]: the SDK's
#: Python services answer by returning, so a longer goal is answered at this bound, still running
#: (its end comes on ``/arm_mover/safe_move/status``).
WAIT_BOUND = 30.0
#: How long a cancel holds its SDK thread at most [s of wall time]: the event loop answers it at
#: its next turn, so only a stuck or closing loop reaches this.
CANCEL_BOUND = 5.0
SERVICES = {"safe_move": "/arm_mover/safe_move", "cancel": "/arm_mover/cancel"}
_OPTIONS = ("target", "speed", "clamp", "wait")
#: Status ids of the view's messages to the app.
STATUS_PARAMETERS = "arm_async/parameters"
#: Why a read-only view refuses a parameter set (the app shows it).
READ_ONLY = ("the live view is read-only: serve it with control to set parameters and call safe_move "
             "(CLI: --foxglove-control; code: viz.foxglove(arm, control=True))")
#: Why a connection of a view with control on may not control (the app shows it).
NO_CONTROL = ("this connection may watch, not control: it comes from a web page whose Origin is not allowed "
              "control (allow it: --foxglove-origin ORIGIN; code: viz.foxglove(arm, control=True, origins=[...])), "
              "or not through the live view's port")
#: The id prefix of the gate's vouchers (``gate.py``).
VOUCH = "arm_async/vouch/"


def is_loopback_host(host: str) -> bool:
    """Whether ``host`` is reachable only from this machine (127.0.0.0/8, ::1, localhost)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class _Portal:
    """Hands a callable to the event loop from any thread, without waiting (asyncio or trio)."""

    def __init__(self) -> None:
        # anyio's own token of the running loop (no sniffio: anyio does not need it, only trio
        # brings it): asyncio's loop, or trio's TrioToken. Each has its thread-safe "call soon".
        loop: Any = anyio.lowlevel.current_token().native_token
        self._call: Callable[..., Any] = getattr(loop, "run_sync_soon", None) or loop.call_soon_threadsafe
        self.open = True

    def call(self, fn: Callable[..., Any], *args: Any) -> bool:
        """Run ``fn(*args)`` soon on the event loop; False when the loop is gone or the view closed."""
        if not self.open:
            return False
        try:
            self._call(fn, *args)
        except RuntimeError:  # the loop has closed (trio: RunFinishedError)
            return False
        return True


def _json_schema(title: str, properties: dict[str, Any], description: str) -> Any:
    from foxglove import Schema
    from foxglove.websocket import MessageSchema

    data = json.dumps({"title": title, "type": "object", "description": description, "properties": properties})
    return MessageSchema(encoding="json", schema=Schema(name=title, encoding="jsonschema", data=data.encode()))


def result_json(result: MoveResult) -> dict[str, Any]:
    """A ``MoveResult`` as the safe_move service answers it."""
    return {
        "goal_id": result.goal_id, "status": result.status.name, "succeeded": result.succeeded,
        "time_elapsed": result.time_elapsed, "lesson_time_elapsed": result.lesson_time_elapsed,
        "requested": list(result.requested), "target": list(result.target), "clamped": list(result.clamped),
        "position": list(result.position), "planned_duration": result.planned_duration, "message": result.message,
    }


def _parameter(name: str, value: Any) -> Any:
    from foxglove import Parameter, ParameterType

    if isinstance(value, tuple):
        return Parameter(name, value=[float(x) for x in value], type=ParameterType.Float64Array)
    return Parameter(name, value=float(value), type=ParameterType.Float64)


@dataclass
class LiveView:
    """A running live view (``foxglove`` yields it).

    Attributes:
        host: The address it listens on.
        port: The port it listens on (the OS's pick when opened with ``port=0``).
        feed: What feeds it (``feed.stats``: messages per topic).
        server: The SDK's ``WebSocketServer``.
    """

    host: str
    port: int
    feed: ChannelFeed
    server: Any
    control: bool = False
    """Whether clients may move the arm (the services) and set parameters."""
    tls: bool = False
    """Whether it serves ``wss://``."""

    @property
    def url(self) -> str:
        """The WebSocket URL to open in Foxglove."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"{'wss' if self.tls else 'ws'}://{host}:{self.port}"

    def app_url(self) -> str:
        """A link that opens this view in the Foxglove web app."""
        return f"{DEFAULT_ORIGINS[0]}?ds=foxglove-websocket&ds.url={urllib.parse.quote(self.url, safe='')}"


class _Calls(ServerListener):
    """The services and the parameters, on both sides of the thread boundary."""

    def __init__(self, arm: LocalArmLike, portal: _Portal, send: Any, *, control: bool = False) -> None:
        self.arm = arm
        self.control = control
        """Whether clients may call the services and set parameters at all."""
        self.portal = portal
        self._send = send
        self.joints = arm.joint_names
        self.specs = arm.params.specs
        self.values: Mapping[str, Any] = dict(arm.params.snapshot().values)
        """The parameters as the event loop last saw them (replaced whole, never mutated)."""
        self._snapshot = arm.params.snapshot()
        self.server: Any = None
        self.pending: set[_Pending] = set()
        """The safe_move calls in flight (a cancel is not one)."""
        self.cancels: set[concurrent.futures.Future[bytes]] = set()
        """The cancels handed to the event loop, not answered yet (failed when the view closes)."""
        self.handles: dict[int, GoalHandle] = {}
        self.controllers: dict[int, str | None] = {}
        """The SDK's ids of the clients the gate vouched for, and their Origin (None: a native client)."""
        self._vouchers: dict[str, tuple[str | None, anyio.Event]] = {}
        self.publish_scene: Callable[[], None] = lambda: None
        """Log the geometry again (set to the feed's, once it runs)."""

    # -- on the SDK's threads -----------------------------------------------------------------

    def may_control(self, client_id: int) -> bool:
        """Whether this client may call the services and set parameters (the gate vouched for it)."""
        return self.control and client_id in self.controllers

    def _call(self, request: dict[str, Any]) -> bytes:
        """A safe_move: queued for the view's task on the event loop; waits WAIT_BOUND at most."""
        if len(self.pending) >= MAX_PENDING:  # racy by a few calls at most: a bound on threads held
            raise ArmError(f"the live view is busy: {MAX_PENDING} safe_move calls are in flight; retry later")
        call = _Pending()
        self.pending.add(call)
        try:
            if not self.portal.call(self._enqueue, request, call):
                raise ArmError("the live view has closed")
            try:
                return call.future.result(timeout=WAIT_BOUND)
            except concurrent.futures.TimeoutError:
                accepted = call.accepted
                if accepted is None:
                    raise ArmError(f"safe_move: not accepted within {WAIT_BOUND:g} s; is the arm's "
                                   "event loop stuck?") from None
                return json.dumps({**accepted, "message": (
                    f"still running after {WAIT_BOUND:g} s: its end comes on {TOPICS['status']}; cancel it "
                    f"with {SERVICES['cancel']} {{\"goal_id\": {accepted['goal_id']}}}")}).encode()
        finally:
            self.pending.discard(call)

    def _enqueue(self, request: dict[str, Any], call: _Pending) -> None:
        try:
            self._send.send_nowait((request, call))
        except (anyio.WouldBlock, anyio.ClosedResourceError, anyio.BrokenResourceError):
            _fail(call.future, ArmError(f"the live view is busy or closed: {MAX_PENDING} calls wait already"))

    def _cancel_now(self, request: dict[str, Any], future: concurrent.futures.Future[bytes]) -> None:
        """On the event loop, at its next turn: a cancel takes no queue and waits for no task."""
        try:
            answer = self._cancel(request)
        except (ArmError, ValueError) as exc:
            _fail(future, exc)
        else:
            if not future.done():
                future.set_result(json.dumps(answer).encode())

    def _request(self, payload: bytes, what: str) -> dict[str, Any]:
        try:
            request = json.loads(payload or b"{}")
        except (ValueError, UnicodeDecodeError) as exc:
            raise ValueError(f"{what}: the request is not JSON ({exc}); send an object like "
                             + ('{"joint_1": 1.57, "joint_2": 1.57}' if what == "safe_move" else '{}')) from None
        if not isinstance(request, dict):
            raise ValueError(f"{what}: the request must be a JSON object, got {type(request).__name__}")
        return request

    def safe_move(self, req: Any) -> bytes:
        """``/arm_mover/safe_move``: move, answer when the goal ends (or at acceptance with wait false)."""
        if not self.may_control(req.client_id):
            raise ArmError(f"safe_move: {NO_CONTROL}")
        request = self._request(req.payload, "safe_move")
        named = {k: v for k, v in request.items() if k in self.joints}
        unknown = [k for k in request if k not in self.joints and k not in _OPTIONS]
        if unknown:
            raise ValueError(f"safe_move: unknown field {unknown[0]!r}; a request has joint names "
                             f"({', '.join(self.joints)}) or target, and optionally speed, clamp, wait")
        if named and "target" in request:
            raise ValueError("safe_move: give either joint names or target, not both")
        if not named and "target" not in request:
            raise ValueError(f"safe_move: say where to: joint names ({', '.join(self.joints)}) or target: "
                             f"[{len(self.joints)} angles]")
        if not isinstance(request.get("wait", True), bool):
            raise ValueError(f"safe_move: wait must be true or false, got {request['wait']!r}")
        return self._call(request)

    def cancel(self, req: Any) -> bytes:
        """``/arm_mover/cancel``: cancel the active goal (or goal ``goal_id``)."""
        if not self.may_control(req.client_id):
            raise ArmError(f"cancel: {NO_CONTROL}")
        request = self._request(req.payload, "cancel")
        unknown = [k for k in request if k != "goal_id"]
        if unknown:
            raise ValueError(f"cancel: unknown field {unknown[0]!r}; a request is {{}} or {{\"goal_id\": N}}")
        goal = request.get("goal_id")
        if goal is not None and (isinstance(goal, bool) or not isinstance(goal, int)):
            raise ValueError(f"cancel: goal_id must be an integer, got {goal!r}")
        future: concurrent.futures.Future[bytes] = concurrent.futures.Future()
        self.cancels.add(future)
        try:
            if not self.portal.call(self._cancel_now, request, future):
                raise ArmError("the live view has closed")
            return future.result(timeout=CANCEL_BOUND)
        except concurrent.futures.TimeoutError:
            raise ArmError(f"cancel: the arm's event loop did not answer within {CANCEL_BOUND:g} s") from None
        finally:
            self.cancels.discard(future)

    def on_subscribe(self, client: Any, channel: Any) -> None:
        if channel.topic == TOPICS["scene"]:
            self.portal.call(self.publish_scene)

    def on_get_parameters(self, client: Any, param_names: list[str], request_id: str | None = None) -> list[Any]:
        if request_id is not None and request_id.startswith(VOUCH):  # the gate's voucher for this client
            voucher = self._vouchers.pop(request_id, None)
            if voucher is not None:
                self.controllers[client.id] = voucher[0]
                self.portal.call(voucher[1].set)
            return []
        values = self.values
        return [_parameter(n, values[n]) for n in (param_names or list(values)) if n in values]

    def on_set_parameters(self, client: Any, parameters: list[Any], request_id: str | None = None) -> list[Any]:
        from ..params import Params

        values = self.values
        changes: dict[str, Any] = {}
        problem = None if self.may_control(client.id) else NO_CONTROL if self.control else READ_ONLY
        for p in parameters if problem is None else ():
            if p.name not in self.specs:
                problem = f"unknown parameter {p.name!r}; valid names: {', '.join(self.specs)}"
                break
            changes[p.name] = p.get_value()
        if problem is None and changes:
            try:
                checked = Params(values, self.specs)  # the arm's own rule, on a copy: never the arm
                checked.update(changes)
            except ParameterError as exc:
                problem = str(exc)
            else:
                values = dict(checked.snapshot().values)
                self.portal.call(self._apply, changes)
        if problem is not None:  # published from the event loop: never from an SDK callback
            self.portal.call(self._status, f"parameters not set, nothing changed: {problem}", "Warning")
            values = self.values
        return [_parameter(p.name, values[p.name]) for p in parameters if p.name in values]

    def _status(self, message: str, level: str) -> None:
        from foxglove.websocket import StatusLevel

        if self.server is not None:
            self.server.publish_status(message, getattr(StatusLevel, level), id=STATUS_PARAMETERS)

    # -- on the event loop ---------------------------------------------------------------------

    def vouch(self, origin: str | None) -> tuple[str, Callable[[], Awaitable[None]]]:
        """A one-time token for the gate to send as a ``getParameters`` id, and what to await until
        the SDK has shown it to ``on_get_parameters`` (which grants control to that client id)."""
        token = VOUCH + secrets.token_urlsafe(24)
        taken = anyio.Event()
        self._vouchers[token] = (origin, taken)

        async def wait() -> None:
            try:
                await taken.wait()
            finally:
                self._vouchers.pop(token, None)

        return token, wait

    def _apply(self, changes: dict[str, Any]) -> None:
        try:
            self.arm.params.update(changes)
        except ParameterError as exc:  # the values changed meanwhile (code set them): say so
            self._status(f"parameters not set, nothing changed: {exc}", "Warning")
        self.sync_parameters()

    def sync_parameters(self) -> None:
        """Keep ``values`` current and tell subscribed clients when the parameters changed."""
        snapshot = self.arm.params.snapshot()
        if snapshot is self._snapshot:
            return
        old, self._snapshot = self.values, snapshot
        self.values = dict(snapshot.values)
        changed = [k for k, v in self.values.items() if old.get(k) != v]
        if changed and self.server is not None:
            self.server.publish_parameter_values([_parameter(k, self.values[k]) for k in changed])

    def note(self, handle: GoalHandle | None) -> None:
        """Remember a goal (the app's, or one the arm runs for code), so cancel can name it."""
        if handle is not None and handle.id not in self.handles:
            self.handles[handle.id] = handle
            if len(self.handles) > 100:
                self.handles.pop(next(iter(self.handles)))

    async def serve(self, request: dict[str, Any], call: _Pending) -> None:
        future = call.future
        try:
            answer = await self._safe_move(request, call)
        except (ArmError, ValueError) as exc:
            _fail(future, exc)
        except BaseException:
            _fail(future, ArmError("the live view closed before the call was answered"))
            raise
        else:
            if not future.done():
                future.set_result(json.dumps(answer).encode())

    async def _safe_move(self, request: dict[str, Any], call: _Pending) -> dict[str, Any]:
        arm = self.arm
        target = request["target"] if "target" in request else {k: v for k, v in request.items() if k in self.joints}
        if "target" in request and not isinstance(target, list):
            raise ValueError(f"safe_move: target must be a list of {len(self.joints)} angles, got {target!r}")
        options = {k: request[k] for k in ("speed", "clamp") if k in request}
        handle = await arm.start_move(target, **options)
        self.note(handle)
        call.accepted = {"goal_id": handle.id, "status": handle.status.name, "target": list(handle.target),
                         "clamped": list(handle.clamped), "planned_duration": handle.planned_duration}
        if not request.get("wait", True):
            return call.accepted
        try:
            result = await handle.wait()
        except BaseException:
            handle.cancel()  # as safe_move: the call's end cancels the goal
            raise
        return result_json(result)

    def _cancel(self, request: dict[str, Any]) -> dict[str, Any]:
        goal_id = request.get("goal_id")
        active = self.arm.active_goal
        handle = (active if goal_id is None or (active is not None and active.id == goal_id)
                  else self.handles.get(goal_id))
        if handle is None:
            if goal_id is None:
                return {"canceled": False, "goal_id": None, "status": None, "message": "no goal is active"}
            raise ValueError(f"cancel: no goal #{goal_id} (the active goal is "
                             f"{'none' if active is None else '#' + str(active.id)})")
        canceled = handle.cancel()
        return {"canceled": canceled, "goal_id": handle.id, "status": handle.status.name,
                "message": "cancel requested" if canceled else f"goal #{handle.id} is {handle.status.name}"}


class _Pending:
    """One safe_move call in flight: the answer, and the goal once accepted (set on the event loop)."""

    __slots__ = ("accepted", "future")

    def __init__(self) -> None:
        self.future: concurrent.futures.Future[bytes] = concurrent.futures.Future()
        self.accepted: dict[str, Any] | None = None


def _fail(future: concurrent.futures.Future[bytes], exc: BaseException) -> None:
    if not future.done():
        future.set_exception(exc)


def _services(calls: _Calls) -> list[Any]:
    from foxglove.websocket import Service, ServiceSchema

    angle = {"type": "number", "description": "target angle [rad or m]"}
    move_request = _json_schema("arm_async.SafeMoveRequest", {
        **{name: angle for name in calls.joints},
        "target": {"type": "array", "items": {"type": "number"}, "description": "every joint's target, in order"},
        "speed": {"type": "number", "description": "fraction (0, 1] of the kinematic limits", "default": 1.0},
        "clamp": {"type": "boolean", "description": "clamp an out-of-zone target (false: reject it)", "default": True},
        "wait": {"type": "boolean", "description": "answer when the goal ends (false: once accepted)", "default": True},
    }, "the lesson's GoToPosition: joint names (the others keep their target) or target")
    move_response = _json_schema("arm_async.MoveResult", {
        "goal_id": {"type": "integer"}, "status": {"type": "string"}, "time_elapsed": {"type": "number"},
        "position": {"type": "array", "items": {"type": "number"}}, "message": {"type": "string"},
    }, "how the goal ended (arm_async.MoveResult)")
    cancel_request = _json_schema("arm_async.CancelRequest", {"goal_id": {"type": "integer"}},
                                  "cancel the active goal, or goal goal_id")
    cancel_response = _json_schema("arm_async.CancelResponse", {
        "canceled": {"type": "boolean"}, "goal_id": {"type": ["integer", "null"]},
        "status": {"type": ["string", "null"]},
    }, "whether this call requested the cancel")
    return [
        Service(SERVICES["safe_move"], schema=ServiceSchema(name="arm_async.SafeMove", request=move_request,
                                                             response=move_response), handler=calls.safe_move),
        Service(SERVICES["cancel"], schema=ServiceSchema(name="arm_async.Cancel", request=cancel_request,
                                                          response=cancel_response), handler=calls.cancel),
    ]


@asynccontextmanager
async def foxglove(
    arm: LocalArmLike,
    *,
    host: str = DEFAULT_HOST,
    port: int = DEFAULT_PORT,
    image: str | None = None,
    record: str | os.PathLike[str] | None = None,
    compression: str = "zstd",
    jpeg_quality: int = JPEG_QUALITY,
    name: str = "arm_async",
    control: bool = False,
    origins: Iterable[str] = DEFAULT_ORIGINS,
    tls: tuple[str | os.PathLike[str], str | os.PathLike[str]] | None = None,
) -> AsyncIterator[LiveView]:
    """Serve ``arm`` to the Foxglove app over WebSocket for the block (see the module docstring).

    Args:
        arm: An open arm (realtime mode is what you want to watch).
        host: Address to listen on; loopback by default. Any other address warns
            (``InsecureListenWarning``): everyone who can reach it may watch, and with ``control``
            any native client among them may move the arm (use ``tls`` and a firewall).
        port: TCP port; 0 picks a free one (``LiveView.port``).
        image: Camera channel format: "jpeg" (the default: ~10 kB a frame, 1.9 ms of encoding per
            frame on the event loop) or "raw" (lossless RGB8, 1.0 ms a frame, but ~28 MB/s at 640x480
            and 30 Hz for the client to take in). Measured (figure 9), the arm's lateness is the same
            with either within this machine's noise; the client and the link pay 100 times less with
            JPEG. With ``record``, the recording gets the same channel.
        record: Also record the same channels to this MCAP file (one encoding for both).
        compression: The recording's chunk compression ("zstd", "lz4", "none").
        jpeg_quality: JPEG quality (1-95) with ``image="jpeg"``.
        name: Server name shown by the app.
        control: Let clients move the arm: advertise the services ``/arm_mover/safe_move`` and
            ``/arm_mover/cancel`` and accept parameter sets. Off by default: the view is read-only
            (every channel and the parameters' values, no service; a parameter set is refused with a
            status message saying how to turn control on). On: the gate (``arm_async.viz.gate``)
            lets only native clients (no ``Origin`` header) and the pages of ``origins`` control;
            other web pages may watch.
        origins: With ``control``, the web pages allowed control (``scheme://host[:port]``); the
            Foxglove web app by default.
        tls: ``(certificate, key)``: PEM files (an X.509 certificate, its PKCS#8 key) to serve
            ``wss://`` with: read-only through the SDK's own TLS option, with control by the gate.

    Raises:
        OSError: the port is in use (the message says how to pick another).
        ValueError: a bad port, origin or TLS file (the message says which).
    """
    fg = need("foxglove", "the Foxglove live view")
    from foxglove.websocket import Capability

    if not isinstance(port, int) or isinstance(port, bool) or not 0 <= port <= 65535:
        raise ValueError(f"port must be an int in [0, 65535] (0: any free port), got {port!r}")
    if image is None:
        image = "jpeg"
    if isinstance(origins, str):
        origins = (origins,)
    allowed = tuple(normalize_origin(o) for o in origins)  # a bad one raises here, naming it
    identity = _tls_identity(tls)
    logging.getLogger("foxglove").setLevel(max(logging.getLogger("foxglove").level, logging.WARNING))
    context = fg.Context()
    portal = _Portal()
    send, receive = anyio.create_memory_object_stream[tuple[dict[str, Any], _Pending]](MAX_PENDING)
    calls = _Calls(arm, portal, send, control=control)
    capabilities = [Capability.Services] if control else []
    listener = None
    if control:  # the gate listens on the view's address, the SDK on a private loopback port
        try:
            listener = await anyio.create_tcp_listener(local_host=host, local_port=port)
        except OSError as exc:
            raise _listen_error(host, port, exc) from None
        public_port = listener.extra(anyio.abc.SocketAttribute.local_port)
    try:
        try:
            server = fg.start_server(
                name=name, host="127.0.0.1" if control else host, port=0 if control else port, context=context,
                server_listener=calls, services=_services(calls) if control else None,
                capabilities=[*capabilities, Capability.Parameters, Capability.Time],
                supported_encodings=["json"], message_backlog_size=BACKLOG,
                tls_cert=None if control or identity is None else identity[0],
                tls_key=None if control or identity is None else identity[1],
            )
        except RuntimeError as exc:
            raise _listen_error(host, port, exc) from None
    except BaseException:
        send.close()
        receive.close()
        if listener is not None:
            await anyio.aclose_forcefully(listener)
        raise
    if listener is None:
        public_port = server.port
    calls.server = server
    if control:
        log.info("the live view on %s:%d has control on: its native clients and the pages of %s may call %s "
                 "and set parameters", host, public_port, ", ".join(allowed) or "no origin",
                 " and ".join(SERVICES.values()))
    try:
        if not is_loopback_host(host):
            warnings.warn(
                f"the live view listens on {host}:{public_port}: beyond this machine, anyone who reaches it can watch "
                "the arm" + (", and any native client among them can move it; serve it with tls=... (--foxglove-tls) "
                             "behind a firewall" if control else " (read-only: control is off)"),
                InsecureListenWarning, stacklevel=3)
        async with recording(arm, context, record, image=image, compression=compression, overwrite=True,
                             jpeg_quality=jpeg_quality) as rec:
            b = rec.feed
            calls.publish_scene = b.publish_scene

            clock = {"sent": -1.0}

            def on_state(stamp: float) -> None:
                # The app's clock, at most TIME_RATE a second of wall time: a fast-mode arm makes
                # thousands of joint states a second, and a client's control queue is BACKLOG long.
                now = time.monotonic()
                if now - clock["sent"] >= 1.0 / TIME_RATE:
                    clock["sent"] = now
                    server.broadcast_time(ns(stamp))
                calls.sync_parameters()
                calls.note(arm.active_goal)

            b.on_state = on_state
            async with anyio.create_task_group() as tg:

                async def serve_calls() -> None:
                    async with receive:
                        async for request, call in receive:
                            tg.start_soon(calls.serve, request, call)

                tg.start_soon(serve_calls)
                if listener is not None:
                    ssl_context = None if identity is None else identity[2]
                    tg.start_soon(Gate(listener, server.port, allowed, calls.vouch, ssl_context).serve)
                try:
                    yield LiveView(host, public_port, b, server, control, identity is not None)
                finally:
                    tg.cancel_scope.cancel()
    finally:
        portal.open = False
        send.close()
        receive.close()
        for future in [c.future for c in list(calls.pending)] + list(calls.cancels):
            _fail(future, ArmError("the live view has closed"))
        server.stop()
        if listener is not None:
            await anyio.aclose_forcefully(listener)


def _listen_error(host: str, port: int, exc: BaseException) -> OSError:
    if "in use" in str(exc) or "os error 98" in str(exc) or getattr(exc, "errno", None) == 98:
        return OSError(f"cannot serve the live view on {host}:{port}: the port is in use (another live view?); "
                       "pick another with port=... (CLI: --foxglove-port), or port=0 for any free one")
    return OSError(f"cannot serve the live view on {host}:{port}: {exc}")


def _tls_identity(tls: tuple[str | os.PathLike[str], str | os.PathLike[str]] | None,
                  ) -> tuple[bytes, bytes, ssl.SSLContext] | None:
    """The certificate and key files' bytes (for the SDK), and a server context (for the gate)."""
    if tls is None:
        return None
    if not isinstance(tls, tuple) or len(tls) != 2:
        raise ValueError(f"tls must be (certificate file, key file), got {tls!r}")
    cert, key = (os.fspath(f) for f in tls)
    try:
        context = ssl.create_default_context(ssl.Purpose.CLIENT_AUTH)
        context.load_cert_chain(cert, key)
        with open(cert, "rb") as c, open(key, "rb") as k:
            return c.read(), k.read(), context
    except (OSError, ssl.SSLError) as exc:
        raise ValueError(f"tls: cannot use certificate {cert} with key {key}: {exc}; give PEM files "
                         "(an X.509 certificate and its PKCS#8 private key)") from None
