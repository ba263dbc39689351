"""A small client of the Foxglove WebSocket protocol (subprotocol ``foxglove.sdk.v1``), on the
``websockets`` package: what the bench runs in a separate process as "a connected client", and
what the tests drive the live view with. Run ``python -m arm_async.viz.wsclient URL --seconds S``
to subscribe to every channel for S seconds and print what arrived (JSON).
"""

from __future__ import annotations

import argparse
import asyncio
import base64
import json
import struct
import sys
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # websockets is the viz extra's, imported where it is used
    import websockets.asyncio.client

__all__ = ("SUBPROTOCOL", "Client", "connect", "op_is", "service_call")

SUBPROTOCOL = "foxglove.sdk.v1"
#: Messages a client keeps unread at most.
BACKLOG = 500


def parse_binary(b: bytes) -> dict[str, Any]:
    """A server→client binary frame as a dict (``op`` = messageData, time, serviceCallResponse)."""
    op = b[0]
    if op == 0x01:
        sub, log_time = struct.unpack_from("<IQ", b, 1)
        return {"op": "messageData", "subscriptionId": sub, "logTime": log_time, "payload": bytes(b[13:])}
    if op == 0x02:
        return {"op": "time", "timestamp": struct.unpack_from("<Q", b, 1)[0]}
    if op == 0x03:
        sid, cid, n = struct.unpack_from("<III", b, 1)
        return {"op": "serviceCallResponse", "serviceId": sid, "callId": cid, "encoding": b[13:13 + n].decode(),
                "payload": bytes(b[13 + n:])}
    return {"op": f"binary-0x{op:02x}", "raw": bytes(b)}


def service_call(service_id: int, call_id: int, payload: bytes, encoding: str = "json") -> bytes:
    """A client→server service call request frame."""
    enc = encoding.encode()
    return struct.pack("<BIII", 0x02, service_id, call_id, len(enc)) + enc + payload


def op_is(name: str, **fields: Any) -> Callable[[dict[str, Any]], bool]:
    """A predicate for ``Client.expect``: the message's ``op`` and the given fields."""
    return lambda m: m.get("op") == name and all(m.get(k) == v for k, v in fields.items())


class Client:
    """One connection: a single reader with a backlog (only one coroutine may ``recv``)."""

    def __init__(self, ws: Any) -> None:
        self.ws = ws
        self.backlog: list[dict[str, Any]] = []
        self.channels: dict[str, dict[str, Any]] = {}
        """Advertised channels by topic."""
        self.services: dict[str, dict[str, Any]] = {}
        """Advertised services by name."""
        self._subs: dict[int, str] = {}
        self._next = 1

    def _note(self, m: dict[str, Any]) -> None:
        if m.get("op") == "advertise":
            self.channels.update({c["topic"]: c for c in m["channels"]})
        elif m.get("op") == "advertiseServices":
            self.services.update({s["name"]: s for s in m["services"]})

    async def recv(self, timeout: float) -> dict[str, Any]:
        raw = await asyncio.wait_for(self.ws.recv(), timeout)
        m = parse_binary(raw) if isinstance(raw, bytes) else json.loads(raw)
        if m.get("op") == "messageData":
            m["topic"] = self._subs.get(m["subscriptionId"])
        self._note(m)
        return m

    async def expect(self, pred: Callable[[dict[str, Any]], bool], timeout: float = 5.0) -> dict[str, Any]:
        """The first message (queued or new) that ``pred`` accepts; TimeoutError after ``timeout`` s."""
        for i, m in enumerate(self.backlog):
            if pred(m):
                return self.backlog.pop(i)
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError("no matching message")
            m = await self.recv(left)
            if pred(m):
                return m
            self.backlog.append(m)
            if len(self.backlog) > BACKLOG:  # drop the oldest data message; keep control messages
                data = next((i for i, b in enumerate(self.backlog) if b.get("op") == "messageData"), 0)
                del self.backlog[data]

    async def wait_for_channels(self, *topics: str, timeout: float = 5.0) -> None:
        deadline = time.monotonic() + timeout
        while not all(t in self.channels for t in topics):
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"not advertised: {[t for t in topics if t not in self.channels]}")
            m = await self.recv(left)
            if m.get("op") != "messageData":
                self.backlog.append(m)

    async def send(self, obj: Any) -> None:
        await self.ws.send(json.dumps(obj) if not isinstance(obj, (bytes, str)) else obj)

    async def subscribe(self, *topics: str) -> dict[str, int]:
        """Subscribe to ``topics``; returns their subscription ids."""
        await self.wait_for_channels(*topics)
        subs = []
        for topic in topics:
            sid, self._next = self._next, self._next + 1
            self._subs[sid] = topic
            subs.append({"id": sid, "channelId": self.channels[topic]["id"]})
        await self.send({"op": "subscribe", "subscriptions": subs})
        return {self._subs[s["id"]]: s["id"] for s in subs}

    async def call(self, service: str, request: Any, call_id: int, timeout: float = 30.0) -> dict[str, Any]:
        """Call ``service`` with a JSON ``request`` (or raw bytes); the response or the failure."""
        sid = self.services[service]["id"]
        payload = request if isinstance(request, bytes) else json.dumps(request).encode()
        await self.ws.send(service_call(sid, call_id, payload))
        return await self.expect(lambda m: m.get("callId") == call_id
                                 and m.get("op") in ("serviceCallResponse", "serviceCallFailure"), timeout)

    def decoder(self, topic: str) -> Callable[[bytes], Any]:
        """A decoder of ``topic``'s payloads (protobuf through mcap-protobuf-support, or JSON)."""
        ch = self.channels[topic]
        if ch["encoding"] == "json":
            return json.loads
        from mcap.records import Schema
        from mcap_protobuf.decoder import DecoderFactory

        schema = Schema(id=ch["id"], name=ch["schemaName"], encoding="protobuf", data=base64.b64decode(ch["schema"]))
        return DecoderFactory().decoder_for("protobuf", schema)  # type: ignore[return-value]


def connect(url: str, *, origin: str | None = None, ssl: Any = None,
            open_timeout: float = 10.0) -> websockets.asyncio.client.connect:
    """``async with connect(url) as ws: client = Client(ws)``.

    Args:
        origin: The ``Origin`` header to send, as a browser sends its page's (None: none, as a
            native client).
        ssl: An ``ssl.SSLContext`` for a ``wss://`` URL (None: the default one).
        open_timeout: How long the opening handshake may take [s].
    """
    from websockets.asyncio.client import connect as ws_connect
    from websockets.typing import Origin, Subprotocol

    return ws_connect(url, subprotocols=[Subprotocol(SUBPROTOCOL)], max_size=None, max_queue=64,
                      origin=None if origin is None else Origin(origin), ssl=ssl, open_timeout=open_timeout)


async def _connect_retrying(url: str, within: float) -> Any:
    deadline = time.monotonic() + within
    while True:
        try:
            return await connect(url).__aenter__()
        except OSError:
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.05)


async def _watch(url: str, seconds: float, wait: float) -> dict[str, Any]:
    """Subscribe to every channel (connecting within ``wait`` s) for ``seconds`` of wall time, or
    until the server goes away; count what arrives."""
    from websockets.exceptions import ConnectionClosed

    counts: dict[str, int] = {}
    sizes: dict[str, int] = {}
    print(json.dumps({"event": "ready"}), flush=True)  # imported: from here on it costs what a client costs
    ws = await _connect_retrying(url, wait)
    try:
        client = Client(ws)
        await client.expect(op_is("serverInfo"))
        end = time.monotonic() + 1.0
        while time.monotonic() < end and not client.channels:  # advertise comes right after serverInfo
            try:
                await client.recv(end - time.monotonic())
            except TimeoutError:
                break
        await client.subscribe(*client.channels)
        print(json.dumps({"event": "subscribed", "topics": sorted(client.channels)}), flush=True)
        end = time.monotonic() + seconds
        while (left := end - time.monotonic()) > 0:
            try:
                m = await client.recv(left)
            except (TimeoutError, ConnectionClosed):
                break
            if m.get("op") == "messageData":
                topic = m["topic"]
                counts[topic] = counts.get(topic, 0) + 1
                sizes[topic] = sizes.get(topic, 0) + len(m["payload"])
    finally:
        await ws.close()
    return {"event": "done", "messages": counts, "bytes": sizes}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m arm_async.viz.wsclient", description=__doc__.splitlines()[0])
    parser.add_argument("url")
    parser.add_argument("--seconds", type=float, default=5.0, help="how long to watch [s of wall time]")
    parser.add_argument("--wait", type=float, default=10.0, help="how long to keep trying to connect [s]")
    args = parser.parse_args(argv)
    print(json.dumps(asyncio.run(_watch(args.url, args.seconds, args.wait))), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
