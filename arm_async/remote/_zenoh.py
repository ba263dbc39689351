"""Zenoh sessions the arm_async way: the configuration (loopback, no scouting, a short lease), and
the bridge from Zenoh's threads to the event loop.

The bridge. Zenoh calls a handler on one of its own threads for every sample, query or reply. Ours
run there for a few microseconds only: they append the item to a deque and, when no drain is
already scheduled, schedule one on the event loop (``loop.call_soon_threadsafe`` on asyncio, the
trio token's ``run_sync_soon`` on trio). The drain then runs every queued item on the loop's thread,
so a burst costs one wake-up of the loop, not one per item, and no Python thread runs beside the
physics for longer than that append. Handlers are ``zenoh.handlers.Callback(..., indirect=False)``:
Zenoh creates no Python thread per subscriber or per query. (``docs/wire.md`` has the measurements
against polling Zenoh's channels from the loop.)
"""

from __future__ import annotations

import json
import logging
import os
import re
import sys
import threading
import time
import warnings
from collections import deque
from collections.abc import Callable, Iterable, Mapping
from typing import Any

import anyio

from ..errors import ConfigError
from .errors import ConnectionLost, require_zenoh

__all__ = (
    "CLOSE_WAIT",
    "DEFAULTS",
    "LINKS",
    "InsecureListenWarning",
    "LoopHandoff",
    "aclose_session",
    "aopen_session",
    "endpoint_problem",
    "is_loopback_endpoint",
    "session_config",
)

log = logging.getLogger("arm_async.remote")

#: What arm_async sets where the given configuration keeps Zenoh's own default: multicast and
#: gossip scouting off (nothing is announced or discovered: endpoints are explicit); a 1 s lease (a
#: frozen peer is declared gone after about 1 s instead of 10 s); 2 s to open or accept a link
#: instead of 10 (a client retrying a frozen server blocks its own close that long at most).
DEFAULTS: Mapping[str, object] = {
    "scouting/multicast/enabled": False,
    "scouting/gossip/enabled": False,
    "transport/link/tx/lease": 1000,
    "transport/link/tx/keep_alive": 4,
    "transport/unicast/open_timeout": 2000,
    "transport/unicast/accept_timeout": 2000,
}


class InsecureListenWarning(UserWarning):
    """A server listens beyond this machine: anyone who reaches the port can drive the arm unless
    TLS and authentication are configured (``--zenoh-config``)."""


#: The link protocols of eclipse-zenoh's Python wheel (an endpoint is ``PROTOCOL/ADDRESS``).
LINKS = ("tcp", "udp", "tls", "quic", "ws", "unixsock-stream")
_ENDPOINT = re.compile(r"^([A-Za-z0-9_-]+)/([^?#]+)([?#].*)?$")


def endpoint_problem(endpoint: str) -> str | None:
    """What is wrong with a Zenoh endpoint's form (``tcp/127.0.0.1:7447``), or None."""
    m = _ENDPOINT.match(endpoint)
    if m is None:
        return ("an endpoint is PROTOCOL/ADDRESS[?METADATA][#CONFIG], like tcp/127.0.0.1:7447 or "
                "tls/robot.local:7448")
    if m.group(1) not in LINKS:
        return f"unknown protocol {m.group(1)!r}; Zenoh's are {', '.join(LINKS)} (like tcp/127.0.0.1:7447)"
    return None


_HOST = re.compile(r"^[a-z]+/(\[[^\]]*\]|[^:#]*)")


def is_loopback_endpoint(endpoint: str) -> bool:
    """Whether a Zenoh endpoint (``tcp/127.0.0.1:7447``, ``tls/localhost:7448``, ...) stays on this machine."""
    m = _HOST.match(endpoint)
    host = m.group(1).strip("[]") if m else ""
    return host == "localhost" or host == "::1" or host.startswith("127.")


def session_config(mode: str, *, listen: Iterable[str] = (), connect: Iterable[str] = (),
                   user: str | os.PathLike[str] | Mapping[str, object] | None = None) -> Any:
    """A ``zenoh.Config``: the user's (a JSON5 file, or a mapping of ``"path/to/key": value``),
    ``DEFAULTS`` where it keeps Zenoh's defaults, then ``mode`` and the endpoints given."""
    zenoh: Any = require_zenoh()
    for ep in (*listen, *connect):
        problem = endpoint_problem(ep)
        if problem is not None:
            raise ConfigError(f"endpoint {ep!r}: {problem}")
    if user is None or isinstance(user, Mapping):
        conf = zenoh.Config()
        for key, value in (user or {}).items():
            try:
                conf.insert_json5(key, json.dumps(value))
            except zenoh.ZError as exc:
                raise ConfigError(f"zenoh config {key} = {value!r}: {_reason(exc)}") from None
    else:
        if not os.path.isfile(user):
            raise ConfigError(f"{os.fspath(user)}: no such Zenoh configuration file")
        try:
            conf = zenoh.Config.from_file(os.fspath(user))
        except zenoh.ZError as exc:
            raise ConfigError(f"{os.fspath(user)}: not a Zenoh configuration ({_reason(exc)})") from None
    pristine = zenoh.Config()
    for key, value in DEFAULTS.items():
        if conf.get_json(key) == pristine.get_json(key):
            conf.insert_json5(key, json.dumps(value))
    try:
        conf.insert_json5("mode", json.dumps(mode))
        conf.insert_json5("listen/endpoints", json.dumps(list(listen)))  # never Zenoh's default: every interface
        if connect:  # else the user configuration's routers, if it names any (Zenoh's default: none)
            conf.insert_json5("connect/endpoints", json.dumps(list(connect)))
    except zenoh.ZError as exc:
        raise ConfigError(f"bad endpoint in {list(listen) + list(connect)}: {_reason(exc)}") from None
    return conf


def _reason(exc: BaseException) -> str:
    """A ZError's message without the Rust source locations it carries."""
    return re.sub(r"\s+at \S+\.rs:\d+\.?", "", str(exc)).strip()[:300]


def warn_if_exposed(endpoints: Iterable[str]) -> None:
    """Warn (``InsecureListenWarning``) for every endpoint that is not on the loopback interface."""
    for ep in endpoints:
        if not is_loopback_endpoint(ep):
            warnings.warn(
                f"listening on {ep}: beyond this machine, anyone who reaches this port can drive the arm; "
                "configure TLS and user/password authentication with --zenoh-config (README: Security)",
                InsecureListenWarning, stacklevel=3,
            )


def open_session(conf: Any, failure: Callable[[str], BaseException]) -> Any:
    """``zenoh.open(conf)``; a ZError becomes ``failure(reason)``."""
    zenoh: Any = require_zenoh()
    try:
        return zenoh.open(conf)
    except zenoh.ZError as exc:
        raise failure(_reason(exc)) from None


#: Longest wait [wall s] for a Zenoh session to close; beyond it, the close finishes on its own thread
#: (a frozen peer with data in flight holds ``Session.close`` for about 10 s).
CLOSE_WAIT = 3.0


async def _off_loop(fn: Callable[[], Any], bound: float | None) -> tuple[bool, Any, BaseException | None]:
    """Run ``fn()`` on a daemon thread (Zenoh's calls release the GIL while they wait) and poll it
    from the loop, which goes on meanwhile; returns (finished, result, error). After ``bound``
    [wall s] the thread is left to finish alone, and ``finished`` is False."""
    out: list[Any] = [None, None]

    def run() -> None:
        try:
            out[0] = fn()
        except BaseException as exc:  # noqa: BLE001 - handed to the loop
            out[1] = exc

    thread = threading.Thread(target=run, name="arm_async.remote zenoh", daemon=True)
    thread.start()
    end = None if bound is None else time.monotonic() + bound
    pause = 0.0005
    while thread.is_alive():
        if end is not None and time.monotonic() >= end:
            return False, None, None
        await anyio.sleep(pause)
        pause = min(pause * 2, 0.02)
    return True, out[0], out[1]


async def aopen_session(conf: Any, failure: Callable[[str], BaseException]) -> Any:
    """``open_session`` off the event loop's thread (it may wait ``open_timeout``, 2 s, for a peer
    that accepts the connection but never answers); the loop goes on meanwhile."""
    with anyio.CancelScope(shield=True):  # a session opened meanwhile is never left open
        _, session, error = await _off_loop(lambda: open_session(conf, failure), None)
    if error is not None:
        raise error
    return session


async def aclose_session(session: Any) -> bool:
    """``close_session`` off the event loop's thread, waited for ``CLOSE_WAIT`` at most (shielded);
    returns whether it finished in time (if not, it is logged, and finishes in the background)."""
    with anyio.CancelScope(shield=True):
        done, _, error = await _off_loop(lambda: close_session(session), CLOSE_WAIT)
    if error is not None:
        log.warning("closing the Zenoh session: %r", error)
    if not done:
        log.warning("the Zenoh session did not close within %g s (a peer does not answer); it finishes closing "
                    "in the background", CLOSE_WAIT)
    return done


def undeclare_all(decls: list[Any]) -> None:
    """Undeclare Zenoh entities, newest first (one already gone with its session is skipped)."""
    for decl in reversed(decls):
        try:
            decl.undeclare()
        except Exception as exc:  # noqa: BLE001 - e.g. ZError: session closed
            log.debug("undeclare %r: %s", decl, exc)
    decls.clear()


def close_session(session: Any) -> None:
    """Close ``session`` (idempotent); a close that times out is logged, not raised."""
    zenoh: Any = require_zenoh()
    try:
        session.close()
    except zenoh.ZError as exc:
        log.warning("closing the Zenoh session: %s", _reason(exc))


def make_call_soon() -> Callable[..., object]:
    """The running event loop's thread-safe ``call_soon(fn, *args)`` (asyncio or trio)."""
    trio = sys.modules.get("trio")
    if trio is not None and trio.lowlevel.in_trio_run():
        return trio.lowlevel.current_trio_token().run_sync_soon  # type: ignore[no-any-return]
    import asyncio

    return asyncio.get_running_loop().call_soon_threadsafe


class LoopHandoff:
    """Hands items from Zenoh's threads to the event loop (see the module docstring).

    Create it in the event loop's thread; ``handler(fn)`` gives the Zenoh handler that runs
    ``fn(item)`` on the loop; ``close()`` (idempotent) makes later items be dropped.
    """

    def __init__(self) -> None:
        self._call_soon = make_call_soon()
        self._queue: deque[tuple[Callable[..., None], tuple[Any, ...]]] = deque()
        self._scheduled = False
        self.closed = False
        self.hops = 0
        """Wake-ups of the event loop so far (each drains every item queued by then)."""
        self.items = 0
        """Items handed over so far."""

    def post(self, fn: Callable[..., None], *args: Any) -> bool:
        """From any thread: run ``fn(*args)`` on the loop soon. False when the bridge is closed."""
        if self.closed:
            return False
        self._queue.append((fn, args))
        if not self._scheduled:
            self._scheduled = True
            try:
                self._call_soon(self._drain)
            except RuntimeError:  # the loop has ended (asyncio: closed; trio: RunFinishedError)
                self.closed = True
                return False
        return True

    def _drain(self) -> None:
        self._scheduled = False  # first: an item appended from now on schedules another drain
        self.hops += 1
        queue = self._queue
        while queue:
            fn, args = queue.popleft()
            self.items += 1
            try:
                fn(*args)
            except Exception:
                log.exception("arm_async.remote: a handler failed on %r", fn)

    def handler(self, fn: Callable[[Any], None]) -> Any:
        """A ``zenoh.handlers.Callback`` running ``fn(item)`` on the loop."""
        zenoh: Any = require_zenoh()
        post = self.post
        return zenoh.handlers.Callback(lambda item: post(fn, item), indirect=False)

    def query_handler(self, fn: Callable[[Any], None]) -> Any:
        """Like ``handler``, for a queryable: a query that cannot be handed over is finalised at once."""
        zenoh: Any = require_zenoh()
        post = self.post

        def on_query(query: Any) -> None:
            if not post(fn, query):
                query.drop()

        return zenoh.handlers.Callback(on_query, indirect=False)

    def close(self) -> None:
        self.closed = True
        self._queue.clear()


class Pending:
    """One request in flight: its replies (``(ok, payload bytes)``) and the end of the get."""

    __slots__ = ("done", "error", "first", "on_done", "replies")

    def __init__(self, on_done: Callable[[Pending], None] | None = None, first: bool = False) -> None:
        self.replies: list[tuple[bool, bytes]] = []
        self.done = anyio.Event()
        self.error: BaseException | None = None
        self.on_done = on_done
        self.first = first
        """Whether the first reply ends it (a query answered once: its end may come later)."""

    def reply(self, reply: Any) -> None:
        ok = reply.ok
        if ok is not None:
            self.replies.append((True, ok.payload.to_bytes()))
        else:
            self.replies.append((False, reply.err.payload.to_bytes()))
        if self.first:
            self.finish()

    def finish(self) -> None:
        if not self.done.is_set():
            self.done.set()
            if self.on_done is not None:
                self.on_done(self)

    def fail(self, error: BaseException) -> None:
        if not self.done.is_set():
            self.error = error
            self.finish()


def get(session: Any, bridge: LoopHandoff, key: str, payload: bytes, timeout: float,
        on_done: Callable[[Pending], None] | None = None, first: bool = False) -> Pending:
    """Send a query (non-blocking); its replies and its end arrive on the loop through ``bridge``
    (``on_done(pending)`` runs there at the end: with ``first``, at the first reply)."""
    zenoh: Any = require_zenoh()
    pending = Pending(on_done, first)
    post = bridge.post
    handler = zenoh.handlers.Callback(lambda r: post(pending.reply, r), lambda: post(pending.finish), indirect=False)
    try:
        session.get(key, handler, payload=payload, timeout=timeout)
    except zenoh.ZError as exc:
        pending.fail(ConnectionLost(f"cannot send to {key}: {_reason(exc)}"))
    return pending



class Tokens:
    """The keys of the liveliness tokens a liveliness query found."""

    __slots__ = ("done", "keys")

    def __init__(self) -> None:
        self.keys: list[str] = []
        self.done = anyio.Event()

    def reply(self, reply: Any) -> None:
        if reply.ok is not None:
            self.keys.append(str(reply.ok.key_expr))


def get_liveliness(session: Any, bridge: LoopHandoff, key: str, timeout: float = 2.0) -> Tokens:
    """Ask which liveliness tokens match ``key`` (non-blocking; ``await tokens.done.wait()``)."""
    zenoh: Any = require_zenoh()
    tokens = Tokens()
    post = bridge.post
    handler = zenoh.handlers.Callback(lambda r: post(tokens.reply, r), lambda: post(tokens.done.set), indirect=False)
    session.liveliness().get(key, handler, timeout=timeout)
    return tokens
