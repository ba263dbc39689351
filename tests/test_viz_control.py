"""Who may move the arm through the live view: read-only by default, control on request, web pages
kept out by their Origin, and what serving beyond loopback takes (a warning; TLS)."""

from __future__ import annotations

import json
import logging
import warnings

import pytest

pytest.importorskip("foxglove", reason="the viz extra (foxglove-sdk) is not installed")
pytest.importorskip("websockets", reason="the viz extra (websockets) is not installed")

import anyio

from arm_async import open_arm
from arm_async.viz import foxglove
from arm_async.viz.wsclient import Client, connect, op_is, service_call

PARAMS = {"max_joint_1_angle": 1.57, "max_joint_2_angle": 1.57}
MOVE = {"joint_1": 0.3, "joint_2": 0.3}  # the reviewer's call


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


def table(arm) -> dict:
    """The parameters as the arm has them, as the protocol carries them (tuples are lists)."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in arm.params.items()}


async def hello(ws) -> tuple[Client, dict]:
    """serverInfo, then whatever the server advertises at once (half a second of it)."""
    client = Client(ws)
    info = await client.expect(op_is("serverInfo"))
    with anyio.move_on_after(0.5):
        while True:
            client.backlog.append(await client.recv(0.5))
    return client, info


async def parameters(client: Client, request_id: str) -> dict:
    await client.send({"op": "getParameters", "id": request_id, "parameterNames": []})
    reply = await client.expect(op_is("parameterValues", id=request_id))
    return {p["name"]: p["value"] for p in reply["parameters"]}


async def try_to_set(client: Client, request_id: str) -> dict:
    """Ask for max_velocity 0.5 (valid): the reply's value, and the status the server sent with it."""
    await client.send({"op": "setParameters", "id": request_id,
                       "parameters": [{"name": "max_velocity", "value": 0.5, "type": "float64"}]})
    reply = await client.expect(op_is("parameterValues", id=request_id))
    return {p["name"]: p["value"] for p in reply["parameters"]}


@pytest.mark.anyio
async def test_by_default_the_view_is_read_only_it_advertises_no_service_and_refuses_parameter_sets() -> None:
    async with open_arm(camera=False, params=PARAMS) as arm, foxglove(arm, port=0) as live:
        assert live.control is False
        before = arm.joint_state.position
        async with connect(live.url) as ws:
            client, info = await hello(ws)
            assert "services" not in info["capabilities"] and client.services == {}  # nothing to call
            assert await parameters(client, "g1") == table(arm)  # watching is free: the values are there
            assert await try_to_set(client, "s1") == {"max_velocity": 1.0}  # the old value
            status = await client.expect(lambda m: m.get("op") == "status" and m.get("id") == "arm_async/parameters")
            assert "read-only" in status["message"] and "--foxglove-control" in status["message"]
            assert "control=True" in status["message"]
            for sid in range(1, 4):  # a call to any service id, advertised or not, is refused
                await ws.send(service_call(sid, 50 + sid, json.dumps(MOVE).encode()))
                reply = await client.expect(lambda m: m.get("callId") == 50 + sid)  # noqa: B023
                assert reply["op"] == "serviceCallFailure"
            await arm.sleep(0.3)
        assert arm.params["max_velocity"] == 1.0
        assert arm.joint_state.position == pytest.approx(before, abs=1e-9) and arm.active_goal is None


@pytest.mark.anyio
async def test_with_control_on_the_view_advertises_both_services_and_sets_parameters(caplog) -> None:
    caplog.set_level(logging.INFO, logger="arm_async.viz")
    async with open_arm(camera=False, params=PARAMS) as arm, foxglove(arm, port=0, control=True) as live:
        assert live.control is True
        assert any("control on" in r.getMessage() for r in caplog.records)
        async with connect(live.url) as ws:  # a native client: no Origin header
            client, info = await hello(ws)
            assert {"services", "parameters", "time"} <= set(info["capabilities"])
            assert sorted(client.services) == ["/arm_mover/cancel", "/arm_mover/safe_move"]
            assert {s["type"] for s in client.services.values()} == {"arm_async.SafeMove", "arm_async.Cancel"}
            assert await parameters(client, "g1") == table(arm)
            assert await try_to_set(client, "s1") == {"max_velocity": 0.5}
            with anyio.fail_after(5):
                while arm.params["max_velocity"] != 0.5:
                    await anyio.sleep(0.01)
            assert await parameters(client, "g2") == table(arm)
            reply = await client.call("/arm_mover/safe_move", MOVE, 1)
            assert reply["op"] == "serviceCallResponse"
        assert arm.joint_state.position == pytest.approx((0.3, 0.3), abs=0.01)  # it moved


EVIL = "http://evil.example.com"


async def refused_everything(client: Client, ws, arm, control: bool) -> None:
    """Every way to move the arm or change it, tried; each refused; the arm as it was."""
    start, before = arm.joint_state.position, dict(arm.params)
    for k, (name, request) in enumerate([("/arm_mover/safe_move", MOVE), ("/arm_mover/safe_move", {"target": [0.3, 0.3]}),
                                         ("/arm_mover/cancel", {})]):
        if control:
            reply = await client.call(name, request, k)
            assert reply["op"] == "serviceCallFailure" and "may watch, not control" in reply["message"]
    for sid in range(1, 4):  # any service id at all
        await ws.send(service_call(sid, 50 + sid, json.dumps(MOVE).encode()))
        assert (await client.expect(lambda m: m.get("callId") == 50 + sid))["op"] == "serviceCallFailure"  # noqa: B023
    assert await try_to_set(client, "set") == {"max_velocity": 1.0}
    status = await client.expect(lambda m: m.get("op") == "status" and m.get("id") == "arm_async/parameters")
    assert ("--foxglove-origin" if control else "--foxglove-control") in status["message"]
    await arm.sleep(0.5)
    assert arm.active_goal is None and dict(arm.params) == before
    assert arm.joint_state.position == pytest.approx(start, abs=1e-9) == (0.0, 0.0)  # it never moved


@pytest.mark.anyio
@pytest.mark.parametrize("control", [False, True], ids=["read-only", "control"])
async def test_a_web_page_cannot_move_the_arm_or_set_a_parameter(control: bool, caplog) -> None:
    async with open_arm(camera=False, params=PARAMS) as arm, foxglove(arm, port=0, control=control) as live:
        async with connect(live.url, origin=EVIL) as ws:
            client, _ = await hello(ws)
            assert await parameters(client, "g") == table(arm)  # it may watch
            await refused_everything(client, ws, arm, control)
        if control:
            assert any(EVIL in r.getMessage() and "--foxglove-origin" in r.getMessage() for r in caplog.records)


@pytest.mark.anyio
async def test_the_private_port_behind_the_gate_gives_no_control() -> None:
    """A page that finds the SDK's own port by scanning gets no voucher: it may watch only."""
    async with open_arm(camera=False, params=PARAMS) as arm, foxglove(arm, port=0, control=True) as live:
        assert live.server.port != live.port
        async with connect(f"ws://127.0.0.1:{live.server.port}") as ws:  # not even an Origin
            client, _ = await hello(ws)
            await refused_everything(client, ws, arm, True)


@pytest.mark.anyio
@pytest.mark.parametrize(("origins", "origin"), [
    ((), None),  # a native client, whatever the list
    (("https://app.foxglove.dev",), "https://app.foxglove.dev"),  # the default: Foxglove's web app
    (("http://localhost:3000", "https://example.org"), "http://LOCALHOST:3000"),
    (("https://example.org:443/",), "https://example.org"),
], ids=["native", "foxglove-app", "configured", "normalized"])
async def test_an_allowed_origin_may_move_the_arm(origins, origin) -> None:
    kwargs = {"origins": origins} if origins else {}
    async with open_arm(camera=False, params=PARAMS) as arm, \
            foxglove(arm, port=0, control=True, **kwargs) as live:
        async with connect(live.url, origin=origin) as ws:
            client, _ = await hello(ws)
            reply = await client.call("/arm_mover/safe_move", MOVE, 1)
            assert reply["op"] == "serviceCallResponse", reply
            assert await try_to_set(client, "s") == {"max_velocity": 0.5}
        assert arm.joint_state.position == pytest.approx((0.3, 0.3), abs=0.01)


@pytest.mark.anyio
async def test_the_foxglove_app_is_refused_when_the_list_does_not_name_it() -> None:
    async with (
        open_arm(camera=False, params=PARAMS) as arm,
        foxglove(arm, port=0, control=True, origins=["http://localhost:3000"]) as live,
        connect(live.url, origin="https://app.foxglove.dev") as ws,
    ):
        client, _ = await hello(ws)
        await refused_everything(client, ws, arm, True)


def test_origins_are_compared_as_browsers_send_them() -> None:
    from arm_async.viz.gate import normalize_origin

    assert normalize_origin("HTTPS://App.Foxglove.dev/") == "https://app.foxglove.dev"
    assert normalize_origin("http://localhost:80") == "http://localhost"
    assert normalize_origin("http://[::1]:8080") == "http://[::1]:8080"
    for bad in ["null", "file://", "app.foxglove.dev", "https://app.foxglove.dev/x", "ws://a", "https://u@a", ""]:
        with pytest.raises(ValueError, match="not a web origin"):
            normalize_origin(bad)


@pytest.mark.anyio
async def test_a_bad_origin_in_the_list_is_refused_before_serving() -> None:
    async with open_arm(camera=False) as arm:
        with pytest.raises(ValueError, match="not a web origin: 'app.foxglove.dev'"):
            async with foxglove(arm, port=0, control=True, origins=["app.foxglove.dev"]):
                pass


def throwaway_certificate(folder) -> tuple:
    """A self-signed certificate for 127.0.0.1 and its PKCS#8 key (PEM files), and a client
    context that trusts it."""
    import datetime
    import ipaddress
    import ssl

    pytest.importorskip("cryptography", reason="the test extra (cryptography) is not installed")
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import NameOID

    now = datetime.datetime.now(datetime.UTC)
    key = ec.generate_private_key(ec.SECP256R1())
    name = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, "arm-live-view")])
    cert = (x509.CertificateBuilder().subject_name(name).issuer_name(name).public_key(key.public_key())
            .serial_number(x509.random_serial_number()).not_valid_before(now - datetime.timedelta(minutes=5))
            .not_valid_after(now + datetime.timedelta(days=1))
            .add_extension(x509.SubjectAlternativeName([x509.IPAddress(ipaddress.ip_address("127.0.0.1"))]),
                           critical=False)
            .add_extension(x509.BasicConstraints(ca=True, path_length=None), critical=True)
            .sign(key, hashes.SHA256()))
    cert_file, key_file = folder / "live.pem", folder / "live.key"
    cert_file.write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    key_file.write_bytes(key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                                           serialization.NoEncryption()))
    client = ssl.create_default_context(cafile=str(cert_file))
    return (cert_file, key_file), client


@pytest.mark.anyio
@pytest.mark.parametrize("control", [False, True], ids=["read-only: the SDK's TLS", "control: the gate's TLS"])
async def test_the_view_serves_wss_with_a_certificate(control: bool, tmp_path) -> None:
    from websockets.exceptions import InvalidMessage

    tls, trusting = throwaway_certificate(tmp_path)
    async with open_arm(camera=False, params=PARAMS) as arm, foxglove(arm, port=0, control=control, tls=tls) as live:
        assert live.url == f"wss://127.0.0.1:{live.port}" and "wss%3A%2F%2F" in live.app_url()
        async with connect(live.url, ssl=trusting) as ws:
            client, _ = await hello(ws)
            assert await parameters(client, "g") == table(arm)
            if control:
                assert (await client.call("/arm_mover/safe_move", MOVE, 1))["op"] == "serviceCallResponse"
        if control:
            async with connect(live.url, ssl=trusting, origin=EVIL) as ws:  # the gate reads Origin inside TLS
                client, _ = await hello(ws)
                reply = await client.call("/arm_mover/safe_move", {"joint_1": 0.0}, 2)
                assert reply["op"] == "serviceCallFailure" and "may watch, not control" in reply["message"]
        with pytest.raises((OSError, InvalidMessage, TimeoutError)):  # plain ws:// gets nothing
            async with connect(f"ws://127.0.0.1:{live.port}", open_timeout=3) as ws:
                pass
        assert arm.joint_state.position == pytest.approx((0.3, 0.3) if control else (0.0, 0.0), abs=0.01)


@pytest.mark.anyio
async def test_a_bad_certificate_is_refused_before_serving(tmp_path) -> None:
    (tmp_path / "junk.pem").write_text("not a certificate")
    async with open_arm(camera=False) as arm:
        with pytest.raises(ValueError, match="tls: cannot use certificate .*junk.pem.*PEM files"):
            async with foxglove(arm, port=0, tls=(tmp_path / "junk.pem", tmp_path / "junk.pem")):
                pass


@pytest.mark.anyio
@pytest.mark.parametrize("control", [False, True], ids=["read-only", "control"])
async def test_listening_beyond_loopback_warns(control: bool) -> None:
    from arm_async.remote import InsecureListenWarning

    async with open_arm(camera=False) as arm:
        with pytest.warns(InsecureListenWarning, match="anyone who reaches it can watch the arm") as caught:
            async with foxglove(arm, host="0.0.0.0", port=0, control=control) as live:
                assert live.url.startswith("ws://0.0.0.0:")
        assert ("can move it" in str(caught[0].message)) is control
        with warnings.catch_warnings():
            warnings.simplefilter("error", InsecureListenWarning)
            async with foxglove(arm, port=0, control=control):  # loopback: no warning
                pass


def test_the_command_line_view_across_processes() -> None:
    """``arm-async move ... --foxglove --foxglove-control --foxglove-origin ...`` in its own process:
    a page not named watches and moves nothing, the named page and a native client move the arm;
    checked from the view's own joint-state channel."""
    import asyncio
    import os
    import signal
    import subprocess
    import sys

    pytest.importorskip("mcap_protobuf", reason="the viz extra (mcap-protobuf-support) is not installed")

    async def joints(client: Client) -> tuple[float, ...]:
        client.backlog.clear()
        msg = await client.expect(lambda m: m.get("topic") == "/joint_states", 10)
        return tuple(j.position for j in client.decoder("/joint_states")(msg["payload"]).joints)

    async def drive(url: str) -> None:
        async with connect(url, origin="https://app.foxglove.dev") as ws:  # not named: watches only
            client, _ = await hello(ws)
            await client.subscribe("/joint_states")
            start = await joints(client)
            reply = await client.call("/arm_mover/safe_move", MOVE, 1)
            assert reply["op"] == "serviceCallFailure" and "may watch, not control" in reply["message"]
            await asyncio.sleep(0.5)
            assert await joints(client) == pytest.approx(start, abs=1e-6)
            assert start == pytest.approx((0.2, 0.2), abs=0.01)
        for k, origin in enumerate(["http://localhost:3000", None]):
            async with connect(url, origin=origin) as ws:
                client, _ = await hello(ws)
                await client.subscribe("/joint_states")
                target = 0.4 + 0.1 * k
                reply = await client.call("/arm_mover/safe_move", {"joint_1": target, "joint_2": target}, 2)
                assert json.loads(reply["payload"])["status"] == "SUCCEEDED"
                assert await joints(client) == pytest.approx((target, target), abs=0.01)

    proc = subprocess.Popen(
        [sys.executable, "-m", "arm_async.cli", "move", "0.2", "0.2", "--foxglove", "--foxglove-port", "0",
         "--foxglove-control", "--foxglove-origin", "http://localhost:3000"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        url, line = None, ""
        while "holding" not in line:  # the move has ended: the view stays up until Ctrl-C
            line = proc.stdout.readline()
            assert line, "the command ended early"
            if "live view: " in line:
                url = line.split("live view: ")[1].split()[0]
        assert url is not None
        asyncio.run(drive(url))
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)
        proc.stdout.close()


@pytest.mark.anyio
async def test_connections_that_are_not_websockets_do_not_disturb_the_gate(monkeypatch) -> None:
    """Garbage, an endless head, a silent client: each ends at the gate (HANDSHAKE_TIMEOUT for
    the silent one) while a real client is served meanwhile."""
    from arm_async.viz import gate

    monkeypatch.setattr(gate, "HANDSHAKE_TIMEOUT", 0.5)
    async with open_arm(camera=False, params=PARAMS) as arm, foxglove(arm, port=0, control=True) as live:
        silent = await anyio.connect_tcp("127.0.0.1", live.port)
        junk = await anyio.connect_tcp("127.0.0.1", live.port)
        await junk.send(b"\x16\x03\x01 not http at all\r\n\r\n")
        endless = await anyio.connect_tcp("127.0.0.1", live.port)
        await endless.send(b"GET / HTTP/1.1\r\n" + b"X-Pad: " + b"a" * (gate.HEAD_LIMIT + 10))
        async with connect(live.url) as ws:
            client, _ = await hello(ws)
            assert (await client.call("/arm_mover/safe_move", MOVE, 1))["op"] == "serviceCallResponse"
        for stream in (silent, endless):
            with anyio.fail_after(3):  # the gate hangs up on each
                with pytest.raises((anyio.EndOfStream, anyio.BrokenResourceError, ConnectionResetError)):
                    while True:
                        await stream.receive()
        for stream in (silent, junk, endless):
            await stream.aclose()
        assert arm.joint_state.position == pytest.approx((0.3, 0.3), abs=0.01)
