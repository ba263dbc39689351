"""The served arm's calls other than goals: ``info``, ``command``, ``get_parameters`` /
``set_parameters`` (with the ``parameter_events`` topic) and ``sleep``.

``info`` answers any payload, so that a client of another wire version learns ours. A parameter
event is published whenever the arm's parameters changed (here, or in the served process's own
code: the joint states stream checks at every state); its revision counts the changes. A ``sleep``
runs in a task of its own and holds its query open until the arm's clock gets there.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import anyio.abc

from .._inputs import seconds
from ..errors import ArmError
from . import wire
from ._server_queries import Replies

if TYPE_CHECKING:
    from ..arm import Arm

__all__ = ("ArmCalls",)


class ArmCalls:
    """The handlers of one server's ``info``, ``command``, parameter and ``sleep`` queries.

    Args:
        arm: The served arm.
        keys: The server's key expressions.
        pubs: The server's publishers (``parameter_events`` is used), declared once it runs.
        replies: Where replies go.
    """

    def __init__(self, arm: Arm, keys: wire.Keys, pubs: dict[str, Any], replies: Replies) -> None:
        self.arm = arm
        self.keys = keys
        self._pubs = pubs
        self._replies = replies
        self._reply, self._reply_error, self._hold = replies.reply, replies.error, replies.hold
        self.tg: anyio.abc.TaskGroup | None = None
        """The server's task group, where each sleep runs (set once the server runs)."""
        self._revision = 0
        self._params = arm.params.snapshot()
        self._info = wire.encode_info(self._describe())

    def _describe(self) -> wire.Info:
        from .. import __version__

        arm = self.arm
        cam = arm.camera
        camera = None if cam is None else {"width": cam.width, "height": cam.height, "rate": cam.rate,
                                           "fov": cam.fov, "shadows": cam.shadows, "name": cam.name}
        keys = self.keys.table()
        if camera is None:
            del keys["image"]  # (an arm without a camera publishes no frames: nothing to subscribe to)
        return wire.Info(
            wire=wire.WIRE_VERSION, version=__version__, prefix=self.keys.prefix, scene=arm.scene_name,
            joints=arm.joint_names, home=arm.home, dt=arm.dt, realtime=arm.realtime, camera=camera,
            specs=dict(arm.params.specs), keys=keys, stamp=0.0,
        )

    async def on_info(self, q: Any, payload: bytes) -> None:
        """``info``: what the server offers (``wire.Info``)."""
        self._reply(q, self._info)  # any payload: a client of another wire version learns ours

    async def on_command(self, q: Any, payload: bytes) -> None:
        """``command``: a direct joint command, answered with the arm's time."""
        target = wire.decode_command(payload)
        self.arm.command(*((target,) if isinstance(target, dict) else target))
        self._reply(q, wire.encode_stamp(self.arm.time))

    async def on_get_parameters(self, q: Any, payload: bytes) -> None:
        """``get_parameters``: every value, with the revision."""
        wire.decode_empty(payload, "get_parameters")
        self.check_params()
        self._reply(q, wire.encode_parameters(self.arm.params, self._revision, self.arm.time))

    async def on_set_parameters(self, q: Any, payload: bytes) -> None:
        """``set_parameters``: all the values or none (``ParameterError``), answered with every value."""
        values = wire.decode_set_parameters(payload)
        self.arm.params.update(values)  # ParameterError: nothing changed
        self.check_params()
        self._reply(q, wire.encode_parameters(self.arm.params, self._revision, self.arm.time))

    async def on_sleep(self, q: Any, payload: bytes) -> bool:
        """``sleep`` for seconds or until a time of the arm's clock: held open, answered at the end."""
        kind, value = wire.decode_sleep(payload)
        seconds(kind, value)
        self._hold()
        assert self.tg is not None
        self.tg.start_soon(self._sleep, q, kind, value)
        return True

    async def _sleep(self, q: Any, kind: str, value: float) -> None:
        try:
            if kind == "seconds":
                await self.arm.sleep(value)
            else:
                await self.arm.wait_until(value)
            self._reply(q, wire.encode_stamp(self.arm.time))
        except ArmError as exc:
            self._reply_error(q, wire.error_name(exc), str(exc))
        finally:
            self._replies.release()
            q.drop()

    def check_params(self) -> None:
        """Publish a parameter event when the parameters changed (here, or in the server's own code)."""
        snapshot = self.arm.params.snapshot()
        if snapshot is not self._params:
            self._params = snapshot
            self._revision += 1
            self._pubs["parameter_events"].put(wire.encode_parameters(snapshot.values, self._revision, self.arm.time))
