"""Security: loopback and no scouting by default; TLS and user/password through Zenoh's configuration,
with a throwaway certificate authority made here: a client without the credentials gets nothing and
changes nothing."""

from __future__ import annotations

import datetime
import ipaddress
import json

import anyio
import pytest
from remote_helpers import endpoint, free_port, zenoh

from arm_async.remote import ConnectionLost, InsecureListenWarning, connect, serve
from arm_async.remote._zenoh import is_loopback_endpoint, session_config
from arm_async.testing import sim_arm

pytestmark = pytest.mark.anyio


def make_certificates(folder) -> dict[str, str]:
    """A CA and a server certificate for 127.0.0.1 / localhost signed by it (EC P-256, valid one day)."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

    now = datetime.datetime.now(datetime.UTC)
    name = lambda cn: x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, cn)])
    valid = lambda b: b.not_valid_before(now - datetime.timedelta(minutes=5)).not_valid_after(
        now + datetime.timedelta(days=1)).serial_number(x509.random_serial_number())
    ca_key = ec.generate_private_key(ec.SECP256R1())
    ca = valid(x509.CertificateBuilder().subject_name(name("test-ca")).issuer_name(name("test-ca"))
               .public_key(ca_key.public_key())
               .add_extension(x509.BasicConstraints(ca=True, path_length=None), critical=True)
               .add_extension(x509.KeyUsage(False, False, False, False, False, True, True, False, False), critical=True)
               ).sign(ca_key, hashes.SHA256())
    key = ec.generate_private_key(ec.SECP256R1())
    leaf = valid(x509.CertificateBuilder().subject_name(name("arm-server")).issuer_name(ca.subject)
                 .public_key(key.public_key())
                 .add_extension(x509.SubjectAlternativeName([x509.IPAddress(ipaddress.ip_address("127.0.0.1")),
                                                             x509.DNSName("localhost")]), critical=False)
                 .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
                 .add_extension(x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH]), critical=False)
                 ).sign(ca_key, hashes.SHA256())
    files = {"ca": folder / "ca.pem", "cert": folder / "server.pem", "key": folder / "server.key",
             "users": folder / "users.txt"}
    files["ca"].write_bytes(ca.public_bytes(serialization.Encoding.PEM))
    files["cert"].write_bytes(leaf.public_bytes(serialization.Encoding.PEM))
    files["key"].write_bytes(key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                                               serialization.NoEncryption()))
    files["users"].write_text("operator:s3cret-pass\n")
    return {k: str(v) for k, v in files.items()}


def test_defaults_stay_on_this_machine_and_announce_nothing() -> None:
    conf = session_config("peer", listen=["tcp/127.0.0.1:7447"])
    assert json.loads(conf.get_json("scouting/multicast/enabled")) is False
    assert json.loads(conf.get_json("scouting/gossip/enabled")) is False
    assert json.loads(conf.get_json("listen/endpoints")) == ["tcp/127.0.0.1:7447"]
    assert json.loads(conf.get_json("transport/link/tx/lease")) == 1000
    import inspect

    assert inspect.signature(serve).parameters["listen"].default == "tcp/127.0.0.1:7447"
    assert [is_loopback_endpoint(e) for e in ("tcp/127.0.0.1:1", "tls/localhost:2", "tcp/[::1]:3", "tcp/0.0.0.0:4",
                                     "tcp/192.168.1.5:5", "udp/10.0.0.1:6")] == [True, True, True, False, False, False]
    # a configuration file's own choice wins over arm_async's defaults, the endpoints are the arguments'
    mine = session_config("client", connect=["tcp/127.0.0.1:9"], user={"transport/link/tx/lease": 5000})
    assert json.loads(mine.get_json("transport/link/tx/lease")) == 5000
    assert json.loads(mine.get_json("connect/endpoints")) == ["tcp/127.0.0.1:9"]


@pytest.mark.parametrize("anyio_backend", ["asyncio"])
async def test_another_interface_is_served_only_when_asked_and_with_a_warning() -> None:
    async with sim_arm(camera=False) as arm:
        with pytest.warns(InsecureListenWarning, match="anyone who reaches this port can drive the arm"):
            async with serve(arm, listen=f"tcp/0.0.0.0:{free_port()}"):
                pass


@pytest.mark.parametrize("anyio_backend", ["asyncio"])
async def test_tls_and_password_a_client_without_them_gets_nothing_and_changes_nothing(tmp_path) -> None:
    f = make_certificates(tmp_path)
    server_conf = {"transport/link/tls/listen_certificate": f["cert"],
                   "transport/link/tls/listen_private_key": f["key"],
                   "transport/auth/usrpwd/dictionary_file": f["users"]}
    tls = {"transport/link/tls/root_ca_certificate": f["ca"]}
    creds = {"transport/auth/usrpwd/user": "operator", "transport/auth/usrpwd/password": "s3cret-pass"}
    ep = endpoint("tls")
    async with sim_arm(camera=False, realtime=True) as arm, serve(arm, listen=ep, zenoh_config=server_conf) as server:
        before = dict(arm.params)
        refused = {
            "no credentials": tls,
            "a wrong password": {**tls, "transport/auth/usrpwd/user": "operator",
                                 "transport/auth/usrpwd/password": "guess"},
            "no root certificate": creds,
            "plain tcp": None,
        }
        for why, conf in refused.items():
            target = ep.replace("tls/", "tcp/") if conf is None else ep
            with pytest.raises(ConnectionLost, match="cannot reach"):
                async with connect(target, zenoh_config=conf or {}):
                    pytest.fail(f"connected with {why}")
        # A peer without credentials is refused too, silently: it retries, hears nothing, changes nothing
        # (and the same peer with them hears and changes: the probe itself works).
        async def probe(conf: dict) -> tuple[list[str], list]:
            peer = zenoh.open(session_config("peer", connect=[ep], user=conf))
            try:
                heard: list[str] = []
                sub = peer.declare_subscriber(server.keys.joint_states, lambda s: heard.append(str(s.key_expr)))
                await anyio.sleep(0.7)
                payload = b'{"v":1,"values":{"max_jerk":20}}'
                replies = await anyio.to_thread.run_sync(
                    lambda: [r for r in peer.get(server.keys.set_parameters, payload=payload, timeout=1.0)
                             if r.ok is not None])
                sub.undeclare()
            finally:
                peer.close()
            return heard, replies

        heard, replies = await probe(tls)
        assert heard == [] and replies == []
        assert dict(arm.params) == before and server.statistics().requests == 0
        assert max(abs(v) for v in arm.joint_state.velocity) == 0.0
        heard, replies = await probe({**tls, **creds})
        assert heard and len(replies) == 1 and arm.params["max_jerk"] == 20.0
        # With the certificate authority and the password: the whole API.
        async with connect(ep, zenoh_config={**tls, **creds}) as remote:
            remote.params["max_velocity"] = 0.5
            result = await remote.safe_move(0.2, 0.1)
            assert result.succeeded and arm.params["max_velocity"] == 0.5
            assert server.statistics().clients == 1
