"""The Foxglove live view (``foxglove``): the SDK's WebSocket server, fed from an open arm.

Open ``https://app.foxglove.dev`` (or the desktop app), "Open connection", ``ws://127.0.0.1:8765``.
The server advertises the channels of ``arm_async.viz.channels`` (joint states, the camera, the
frame of every body and the arm's geometry for the 3D panel, the keep-out boxes and each stop of
Safety rule 8 with its pair, goal status and feedback) and the arm's parameters. Its clock is
sim time (``broadcast_time``).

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

Its parts: the services (``_services``, their schemas in ``_schemas``), the parameters
(``_parameters``), who may control (``_access``), where it listens (``_listen``: the loopback
check, the TLS identity) and the hand-over to the event loop (``_portal``); this module sets them
up around the SDK's server and the channel feed.
"""

from __future__ import annotations

import logging
import os
import time
import urllib.parse
import warnings
from collections.abc import AsyncIterator, Callable, Iterable
from contextlib import asynccontextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import anyio
import anyio.abc

from ..errors import ArmError
from ._deps import need

need("foxglove", "the Foxglove live view")
from foxglove.websocket import ServerListener

from ..remote._zenoh import InsecureListenWarning  # the class only: no Zenoh is imported
from ._access import VOUCH, Access
from ._listen import is_loopback_host, listen_error, tls_identity
from ._parameters import Parameters
from ._portal import Portal
from ._schemas import SERVICES, result_json, service_list
from ._services import MAX_PENDING, Pending, Services, fail
from .channels import JPEG_QUALITY, TOPICS, ns
from .feed import ChannelFeed
from .gate import DEFAULT_ORIGINS, Gate, normalize_origin
from .recorder import recording

if TYPE_CHECKING:
    from ..interface import LocalArmLike

__all__ = ("DEFAULT_HOST", "DEFAULT_ORIGINS", "DEFAULT_PORT", "SERVICES", "InsecureListenWarning", "LiveView",
           "foxglove", "is_loopback_host", "result_json")

log = logging.getLogger("arm_async.viz")

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765
#: Outgoing messages buffered per client at most (the oldest data message is dropped beyond).
BACKLOG = 32
#: Time broadcasts per second of wall time at most.
TIME_RATE = 60.0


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


class _Listener(ServerListener):
    """The SDK's callbacks (on its threads): a subscription to the scene, the gate's vouchers, the
    parameters' gets and sets. The services are the SDK's ``Service`` handlers (``Services``)."""

    def __init__(self, portal: Portal, access: Access, parameters: Parameters) -> None:
        self.portal = portal
        self.access = access
        self.parameters = parameters
        self.publish_scene: Callable[[], None] = lambda: None
        """Log the geometry again (set to the feed's, once it runs)."""
        self.publish_keep_out: Callable[[], None] = lambda: None
        """Log the keep-out boxes again (set to the feed's, once it runs)."""

    def on_subscribe(self, client: Any, channel: Any) -> None:
        if channel.topic == TOPICS["scene"]:
            self.portal.call(self.publish_scene)
        elif channel.topic == TOPICS["keep_out"]:
            self.portal.call(self.publish_keep_out)

    def on_get_parameters(self, client: Any, param_names: list[str], request_id: str | None = None) -> list[Any]:
        if request_id is not None and request_id.startswith(VOUCH):  # the gate's voucher for this client
            self.access.redeem(request_id, client.id)
            return []
        return self.parameters.get(param_names)

    def on_set_parameters(self, client: Any, parameters: list[Any], request_id: str | None = None) -> list[Any]:
        return self.parameters.set(client.id, parameters)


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
    identity = tls_identity(tls)
    logging.getLogger("foxglove").setLevel(max(logging.getLogger("foxglove").level, logging.WARNING))
    context = fg.Context()
    portal = Portal()
    send, receive = anyio.create_memory_object_stream[tuple[dict[str, Any], Pending]](MAX_PENDING)
    access = Access(portal, control=control)
    services = Services(arm, portal, send, access)
    parameters = Parameters(arm, portal, access)
    callbacks = _Listener(portal, access, parameters)
    capabilities = [Capability.Services] if control else []
    listener = None
    if control:  # the gate listens on the view's address, the SDK on a private loopback port
        try:
            listener = await anyio.create_tcp_listener(local_host=host, local_port=port)
        except OSError as exc:
            raise listen_error(host, port, exc) from None
        public_port = listener.extra(anyio.abc.SocketAttribute.local_port)
    try:
        try:
            server = fg.start_server(
                name=name, host="127.0.0.1" if control else host, port=0 if control else port, context=context,
                server_listener=callbacks,
                services=service_list(services.joints, services.safe_move, services.cancel) if control else None,
                capabilities=[*capabilities, Capability.Parameters, Capability.Time],
                supported_encodings=["json"], message_backlog_size=BACKLOG,
                tls_cert=None if control or identity is None else identity[0],
                tls_key=None if control or identity is None else identity[1],
            )
        except RuntimeError as exc:
            raise listen_error(host, port, exc) from None
    except BaseException:
        send.close()
        receive.close()
        if listener is not None:
            await anyio.aclose_forcefully(listener)
        raise
    if listener is None:
        public_port = server.port
    parameters.server = server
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
            callbacks.publish_scene = b.publish_scene
            callbacks.publish_keep_out = b.publish_keep_out

            clock = {"sent": -1.0}

            def on_state(stamp: float) -> None:
                # The app's clock, at most TIME_RATE a second of wall time: a fast-mode arm makes
                # thousands of joint states a second, and a client's control queue is BACKLOG long.
                now = time.monotonic()
                if now - clock["sent"] >= 1.0 / TIME_RATE:
                    clock["sent"] = now
                    server.broadcast_time(ns(stamp))
                parameters.sync()
                services.note(arm.active_goal)

            b.on_state = on_state
            async with anyio.create_task_group() as tg:

                async def serve_calls() -> None:
                    async with receive:
                        async for request, call in receive:
                            tg.start_soon(services.serve, request, call)

                tg.start_soon(serve_calls)
                if listener is not None:
                    ssl_context = None if identity is None else identity[2]
                    tg.start_soon(Gate(listener, server.port, allowed, access.vouch, ssl_context).serve)
                try:
                    yield LiveView(host, public_port, b, server, control, identity is not None)
                finally:
                    tg.cancel_scope.cancel()
    finally:
        portal.open = False
        send.close()
        receive.close()
        for future in [c.future for c in list(services.pending)] + list(services.cancels):
            fail(future, ArmError("the live view has closed"))
        server.stop()
        if listener is not None:
            await anyio.aclose_forcefully(listener)

