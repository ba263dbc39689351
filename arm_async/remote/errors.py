"""Errors of the remote arm: a lost server, and a payload that breaks the wire's rules."""

from __future__ import annotations

from ..errors import ArmError

__all__ = ("Busy", "ConnectionLost", "MissingExtra", "ProtocolError", "ServeError", "UnknownGoal", "require_zenoh")


class ConnectionLost(ArmError, ConnectionError):
    """The served arm cannot be reached: it was never there, it stopped serving, its process died or
    its network went away. Every wait of a ``RemoteArm`` raises it within about a second of the loss
    (the liveliness of the server's token); the connection stays unusable: open a new one with
    ``arm_async.connect``."""


class ProtocolError(ArmError, ValueError):
    """A payload does not follow the wire (``docs/wire.md``): too large, not JSON, another wire
    version, a missing or unknown field, a value of the wrong type or not finite."""


class ServeError(ArmError, OSError):
    """A server cannot listen where it was asked to (the port is taken, the address is not this machine's)."""


class Busy(ArmError, RuntimeError):
    """The server has too many requests waiting or queries open; nothing was done: retry later."""


class UnknownGoal(ArmError, LookupError):
    """The server has no goal of that id (never sent there, or its result has expired)."""


class MissingExtra(ArmError, ImportError):
    """eclipse-zenoh is not installed: ``pip install 'arm_async[remote]'``."""


def require_zenoh() -> object:
    """Import and return the ``zenoh`` module, or raise ``MissingExtra`` naming the extra to install."""
    try:
        import zenoh
    except ImportError as exc:
        raise MissingExtra(
            "serving or reaching an arm over the network needs eclipse-zenoh: pip install 'arm_async[remote]' "
            "(from a clone: pip install '.[remote]')"
        ) from exc
    return zenoh
