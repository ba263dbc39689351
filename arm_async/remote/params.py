"""``RemoteParams``: the served arm's parameters as a ``RemoteArm`` sees them, the ``Params`` of ``Arm``
over the wire.

Reads are served from the latest values the server announced; a change is checked here with the
rules of ``Params``, then sent, and ``wait_applied`` says when (and whether) the server applied it.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from typing import TYPE_CHECKING

import anyio

from ..errors import ParameterError
from ..params import Params, ParamSpec, Value
from . import wire
from .errors import ProtocolError

if TYPE_CHECKING:
    from . import _zenoh
    from ._clock import HeardClock
    from ._link import Link

__all__ = ("RemoteParams",)

log = logging.getLogger("arm_async.remote")


class RemoteParams(Params):
    """The served arm's parameters: read like a dict, set with the validation of ``Params``.

    Reading gives the latest values the server announced (``parameter_events``). Setting checks the
    whole set here (a bad value raises ``ParameterError`` at once and changes nothing), then sends
    the change; the server applies changes and goals in the order they were sent, so a goal sent
    after a change obeys it. ``await wait_applied()`` waits until the server has applied every change
    sent from here, and raises the ``ParameterError`` of one it refused (another client's change
    made it invalid meanwhile), after which the values are the server's again.
    """

    def __init__(self, link: Link, clock: HeardClock, values: Mapping[str, Value], specs: Mapping[str, ParamSpec],
                 revision: int) -> None:
        super().__init__(None, specs)
        Params.update(self, values)
        self._link = link
        self._clock = clock
        self._revision = revision
        self._in_flight = 0
        self._failures: list[ParameterError] = []
        self._idle = anyio.Event()
        self._idle.set()

    def update(self, values: Mapping[str, object] | None = None, /, **kwargs: object) -> None:
        """Set several parameters at once on the served arm: all of them, or (on any error) none."""
        self._link.check()
        changes = dict(values or {}, **kwargs)
        Params.update(self, changes)
        self._in_flight += 1
        if self._idle.is_set():
            self._idle = anyio.Event()
        payload = wire.encode_set_parameters({name: self._values[name] for name in changes})
        self._link.send(self._link.keys.set_parameters, payload, self._applied)

    async def wait_applied(self) -> None:
        """Wait until the server has applied every change sent from here; raise the first refusal."""
        await self._idle.wait()
        self._link.check()
        if self._failures:
            error, self._failures = self._failures[0], []
            raise error

    def _applied(self, pending: _zenoh.Pending) -> None:
        self._in_flight -= 1
        ok, data = pending.replies[0] if pending.replies else (False, b"")
        if ok:
            try:
                values, revision, stamp = wire.decode_parameters(data)
            except ProtocolError as exc:
                log.warning("bad set_parameters reply: %s", exc)
            else:
                self._clock.saw(stamp)
                self._set(values, revision, force=True)
        elif pending.replies:
            error = self._link.error_from(data, "params.update")
            log.warning("the served arm refused a parameter change: %s", error)
            self._failures.append(error if isinstance(error, ParameterError) else ParameterError(str(error)))
            self._link.send(self._link.keys.get_parameters, wire.dump({}), self._resync)
        if self._in_flight == 0:
            self._idle.set()

    def _resync(self, pending: _zenoh.Pending) -> None:
        if pending.replies and pending.replies[0][0]:
            values, revision, _ = wire.decode_parameters(pending.replies[0][1])
            self._set(values, revision, force=True)

    def _set(self, values: Mapping[str, Value], revision: int, force: bool = False) -> None:
        """Values from the server (a reply, or an event): newer ones, and while no change of ours is
        in flight (a reply is newer than the change it answers)."""
        if revision < self._revision or (self._in_flight and not force):
            return
        self._revision = revision
        self._values = {k: tuple(v) if isinstance(v, (list, tuple)) else float(v) for k, v in values.items()
                        if k in self.specs}
        self._snapshot = None
