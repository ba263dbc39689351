"""The live view's front door when control is on: the ``Origin`` check the SDK does not offer.

Browsers let any web page open a WebSocket to ``ws://127.0.0.1:8765``; what tells the pages apart
is the ``Origin`` header of the opening handshake, and foxglove-sdk (0.30) shows its callbacks a
client id only: no handshake, no headers, no connect callback. So with control on the SDK listens
on a private loopback port and this gate listens on the view's address. For each connection the
gate reads the HTTP upgrade request (``HEAD_LIMIT`` bytes and ``HANDSHAKE_TIMEOUT`` s at most;
with TLS it first does the TLS handshake), passes it on to the SDK, and when the SDK has accepted
it, looks at its ``Origin``:

- none (a native client: the Foxglove desktop app, a Python program) or an allowed one (the
  Foxglove web app by default): the gate *vouches* for the connection before passing on any of the
  client's own frames: it sends the SDK one ``getParameters`` request of its own whose id is a fresh
  secret token, the view's listener sees the token arrive with the SDK's client id, and from then
  on that client id may control the arm;
- any other web page: passed on without a voucher: it may watch, not control.

A connection made to the private port directly (a page that found it by scanning) has no voucher
either. After the handshake the gate copies bytes both ways untouched, on the event loop (a copy
per chunk, tens of microseconds; no thread).
"""

from __future__ import annotations

import logging
import secrets
import ssl
import urllib.parse
from collections.abc import Awaitable, Callable, Iterable
from typing import Any

import anyio
import anyio.abc
from anyio.streams.tls import TLSStream

__all__ = ("DEFAULT_ORIGINS", "HANDSHAKE_TIMEOUT", "HEAD_LIMIT", "Gate", "normalize_origin")

log = logging.getLogger("arm_async.viz")

#: The web pages allowed control by default: the Foxglove web app.
DEFAULT_ORIGINS = ("https://app.foxglove.dev",)
#: The longest HTTP upgrade request the gate reads [bytes].
HEAD_LIMIT = 16384
#: How long a connection may take for its TLS and WebSocket handshakes, and the SDK to take the
#: voucher [s of wall time].
HANDSHAKE_TIMEOUT = 5.0
_DEFAULT_PORTS = {"http": 80, "https": 443}


def normalize_origin(origin: str) -> str:
    """``origin`` as browsers send it: ``scheme://host[:port]``, lower case, the default port left out.

    Raises:
        ValueError: ``origin`` is not an http(s) origin (``null``, ``file://``, a path, ...).
    """
    try:
        parts = urllib.parse.urlsplit(origin.strip())
        port = parts.port
    except ValueError as exc:
        raise ValueError(f"not a web origin: {origin!r} ({exc}); give scheme://host[:port], "
                         f"e.g. {DEFAULT_ORIGINS[0]}") from None
    scheme = parts.scheme.lower()
    if scheme not in _DEFAULT_PORTS or not parts.hostname or parts.path not in ("", "/") or parts.query \
            or parts.fragment or parts.username is not None:
        raise ValueError(f"not a web origin: {origin!r}; give scheme://host[:port], e.g. {DEFAULT_ORIGINS[0]}")
    host = parts.hostname.lower()
    host = f"[{host}]" if ":" in host else host
    return f"{scheme}://{host}" + (f":{port}" if port is not None and port != _DEFAULT_PORTS[scheme] else "")


def _head(buffer: bytes) -> int:
    """Where the HTTP head ends in ``buffer`` (past its blank line), or -1."""
    end = buffer.find(b"\r\n\r\n")
    return -1 if end < 0 else end + 4


async def _read_head(stream: anyio.abc.ByteStream) -> tuple[bytes, bytes]:
    """An HTTP head and whatever came after it."""
    buffer = b""
    while (end := _head(buffer)) < 0:
        if len(buffer) > HEAD_LIMIT:
            raise ValueError(f"an HTTP head longer than {HEAD_LIMIT} bytes")
        buffer += await stream.receive()
    return buffer[:end], buffer[end:]


def _origins(head: bytes) -> list[str]:
    """The values of every ``Origin`` header of an HTTP head."""
    lines = head.decode("latin-1").split("\r\n")[1:]
    return [v.strip() for k, _, v in (line.partition(":") for line in lines) if k.strip().lower() == "origin"]


def _text_frame(text: str) -> bytes:
    """One client-to-server WebSocket text frame (masked, as RFC 6455 requires of clients)."""
    data = text.encode()
    if len(data) >= 1 << 16:
        raise ValueError("a frame this gate sends is short")
    mask = secrets.token_bytes(4)
    size = bytes([0x80 | len(data)]) if len(data) < 126 else bytes([0x80 | 126]) + len(data).to_bytes(2, "big")
    return b"\x81" + size + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data))


class Gate:
    """The front door: serves ``listener`` into the SDK's server on ``127.0.0.1:upstream_port``.

    Args:
        listener: Where clients connect (the view's address).
        upstream_port: The SDK server's private loopback port.
        origins: The web pages allowed control (normalized with ``normalize_origin``).
        vouch: On the event loop: a fresh token, and what to await until the SDK has taken it.
        ssl_context: TLS for the clients (``wss://``), or None.
    """

    def __init__(self, listener: anyio.abc.Listener[Any], upstream_port: int, origins: Iterable[str],
                 vouch: Callable[[str | None], tuple[str, Callable[[], Awaitable[Any]]]],
                 ssl_context: ssl.SSLContext | None = None) -> None:
        self.listener = listener
        self.upstream_port = upstream_port
        self.origins = frozenset(normalize_origin(o) for o in origins)
        self._vouch = vouch
        self._ssl = ssl_context
        self._warned: set[str] = set()

    def allowed(self, origins: list[str]) -> bool:
        """Whether a handshake with these ``Origin`` headers may control the arm."""
        if not origins:
            return True  # a native client: browsers always send Origin
        if len(origins) > 1:
            return False
        try:
            return normalize_origin(origins[0]) in self.origins
        except ValueError:  # "null", "file://", garbage
            return False

    async def serve(self) -> None:
        """Serve until cancelled."""
        async with self.listener:
            await self.listener.serve(self._handle)

    async def _handle(self, stream: anyio.abc.ByteStream) -> None:
        try:
            await self._connection(stream)
        except Exception as exc:  # one connection's end never ends the view
            if _expected(exc):
                log.debug("live view gate: a connection ended: %r", exc)
            else:
                log.exception("live view gate: a connection failed")
        finally:
            await anyio.aclose_forcefully(stream)

    async def _connection(self, stream: anyio.abc.ByteStream) -> None:
        with anyio.fail_after(HANDSHAKE_TIMEOUT):
            if self._ssl is not None:
                stream = await TLSStream.wrap(stream, server_side=True, ssl_context=self._ssl,
                                              standard_compatible=False)
            request, early = await _read_head(stream)
            origins = _origins(request)
            upstream = await anyio.connect_tcp("127.0.0.1", self.upstream_port)
        async with upstream, anyio.create_task_group() as tg:
            with anyio.fail_after(HANDSHAKE_TIMEOUT):
                await upstream.send(request)
                response, after = await _read_head(upstream)
                await stream.send(response + after)
                accepted = response.startswith(b"HTTP/1.1 101")
                tg.start_soon(_pipe, upstream, stream, tg.cancel_scope)  # the server's frames, from here on
                if accepted and self.allowed(origins):
                    token, taken = self._vouch(origins[0] if origins else None)
                    await upstream.send(_text_frame(
                        f'{{"op": "getParameters", "parameterNames": [], "id": "{token}"}}'))
                    await taken()  # before any frame of the client's own
                elif accepted:
                    self._warn(origins)
            if early:
                await upstream.send(early)
            await _pipe(stream, upstream, tg.cancel_scope)

    def _warn(self, origins: list[str]) -> None:
        said = " ".join(origins)
        if said not in self._warned:
            self._warned.add(said)
            log.warning("the live view: a web page at Origin %s connected; it may watch, not control "
                        "(to allow it: --foxglove-origin %s; code: viz.foxglove(..., origins=[...]))",
                        said, origins[0] if len(origins) == 1 else "ORIGIN")


_EXPECTED = (OSError, ValueError, ssl.SSLError, TimeoutError, anyio.EndOfStream, anyio.BrokenResourceError,
             anyio.ClosedResourceError)


def _expected(exc: BaseException) -> bool:
    """Whether ``exc`` (or every exception of a group) is how a client or the network ends a connection."""
    if isinstance(exc, BaseExceptionGroup):
        return all(_expected(e) for e in exc.exceptions)
    return isinstance(exc, _EXPECTED)


async def _pipe(src: anyio.abc.ByteStream, dst: anyio.abc.ByteStream, scope: anyio.CancelScope) -> None:
    """Copy ``src`` to ``dst`` until either ends; then end the connection."""
    try:
        async for chunk in src:
            await dst.send(chunk)
    except (OSError, ssl.SSLError, anyio.BrokenResourceError, anyio.ClosedResourceError):
        pass
    finally:
        scope.cancel()
