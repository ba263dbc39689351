"""arm_async beyond one process: an arm served over Eclipse Zenoh, and a ``RemoteArm`` with the API of ``Arm``.

``async with arm_async.serve(arm):`` exposes an open arm; ``async with arm_async.connect(endpoint) as arm:``
reaches it from another process or machine. The wire (key expressions, payloads, their ROS 2
counterparts) is ``arm_async.remote.wire`` and ``docs/wire.md``. Needs the ``remote`` extra
(``pip install 'arm_async[remote]'``); importing this package does not import Zenoh, using it does.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ._zenoh import InsecureListenWarning
    from .client import RemoteArm, connect
    from .errors import Busy, ConnectionLost, MissingExtra, ProtocolError, ServeError, UnknownGoal
    from .handles import RemoteCancelScope, RemoteGoalHandle
    from .params import RemoteParams
    from .server import Server, ServerStatistics, serve
    from .wire import WIRE_VERSION

__all__ = (
    "WIRE_VERSION",
    "Busy",
    "ConnectionLost",
    "InsecureListenWarning",
    "MissingExtra",
    "ProtocolError",
    "RemoteArm",
    "RemoteCancelScope",
    "RemoteGoalHandle",
    "RemoteParams",
    "ServeError",
    "Server",
    "ServerStatistics",
    "UnknownGoal",
    "connect",
    "serve",
)

_MODULES = {
    "InsecureListenWarning": "._zenoh",
    "RemoteArm": ".client", "connect": ".client",
    "RemoteCancelScope": ".handles", "RemoteGoalHandle": ".handles", "RemoteParams": ".params",
    **{name: ".errors" for name in ("Busy", "ConnectionLost", "MissingExtra", "ProtocolError", "ServeError",
                                    "UnknownGoal")},
    "Server": ".server", "ServerStatistics": ".server", "serve": ".server",
    "WIRE_VERSION": ".wire",
}


def __getattr__(name: str) -> Any:
    if name not in _MODULES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(_MODULES[name], __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
