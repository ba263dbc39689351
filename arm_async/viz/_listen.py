"""Where the live view listens: the loopback check, the errors of a port it cannot take, its TLS
identity (the certificate and key files, for the SDK and for the gate)."""

from __future__ import annotations

import ipaddress
import os
import ssl

__all__ = ("is_loopback_host", "listen_error", "tls_identity")


def is_loopback_host(host: str) -> bool:
    """Whether ``host`` is reachable only from this machine (127.0.0.0/8, ::1, localhost)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def listen_error(host: str, port: int, exc: BaseException) -> OSError:
    """Why the view cannot listen on ``host:port``, saying how to pick another port when it is in use."""
    if "in use" in str(exc) or "os error 98" in str(exc) or getattr(exc, "errno", None) == 98:
        return OSError(f"cannot serve the live view on {host}:{port}: the port is in use (another live view?); "
                       "pick another with port=... (CLI: --foxglove-port), or port=0 for any free one")
    return OSError(f"cannot serve the live view on {host}:{port}: {exc}")


def tls_identity(tls: tuple[str | os.PathLike[str], str | os.PathLike[str]] | None,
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
