"""The arm's parameters in the live view: read by any client, set by the ones allowed control.

A set is validated on the SDK's thread against a copy of the values the event loop keeps current
(``values``), with the arm's own rule (``arm.params.update``: a set with any bad value changes
nothing), then applied on the event loop; a refused set is answered with a status message, which
is published from the event loop, never from an SDK callback.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from ..errors import ParameterError
from ._access import NO_CONTROL, READ_ONLY, Access
from ._portal import Portal

if TYPE_CHECKING:
    from ..interface import LocalArmLike

__all__ = ("STATUS_PARAMETERS", "Parameters", "parameter")

#: Status ids of the view's messages to the app.
STATUS_PARAMETERS = "arm_async/parameters"


def parameter(name: str, value: Any) -> Any:
    """A parameter's value as the SDK sends it: a float, or an array of floats."""
    from foxglove import Parameter, ParameterType

    if isinstance(value, tuple):
        return Parameter(name, value=[float(x) for x in value], type=ParameterType.Float64Array)
    return Parameter(name, value=float(value), type=ParameterType.Float64)


class Parameters:
    """The parameters' values as the event loop last saw them, their gets, sets and updates."""

    def __init__(self, arm: LocalArmLike, portal: Portal, access: Access) -> None:
        self.arm = arm
        self.access = access
        """Who may set them."""
        self.portal = portal
        self.specs = arm.params.specs
        self.values: Mapping[str, Any] = dict(arm.params.snapshot().values)
        """The parameters as the event loop last saw them (replaced whole, never mutated)."""
        self._snapshot = arm.params.snapshot()
        self.server: Any = None
        """The SDK's server, once it runs (status messages and parameter updates go to it)."""

    # -- on the SDK's threads -----------------------------------------------------------------

    def get(self, param_names: list[str]) -> list[Any]:
        """The values of ``param_names`` (every parameter when empty), as last seen."""
        values = self.values
        return [parameter(n, values[n]) for n in (param_names or list(values)) if n in values]

    def set(self, client_id: int, parameters: list[Any]) -> list[Any]:
        """Validate a set from ``client_id`` and hand it to the event loop; the values it leaves."""
        from ..params import Params

        values = self.values
        changes: dict[str, Any] = {}
        problem = None if self.access.may_control(client_id) else NO_CONTROL if self.access.control else READ_ONLY
        for p in parameters if problem is None else ():
            if p.name not in self.specs:
                problem = f"unknown parameter {p.name!r}; valid names: {', '.join(self.specs)}"
                break
            changes[p.name] = p.get_value()
        if problem is None and changes:
            try:
                checked = Params(values, self.specs)  # the arm's own rule, on a copy: never the arm
                checked.update(changes)
            except ParameterError as exc:
                problem = str(exc)
            else:
                values = dict(checked.snapshot().values)
                self.portal.call(self._apply, changes)
        if problem is not None:  # published from the event loop: never from an SDK callback
            self.portal.call(self._status, f"parameters not set, nothing changed: {problem}", "Warning")
            values = self.values
        return [parameter(p.name, values[p.name]) for p in parameters if p.name in values]

    def _status(self, message: str, level: str) -> None:
        from foxglove.websocket import StatusLevel

        if self.server is not None:
            self.server.publish_status(message, getattr(StatusLevel, level), id=STATUS_PARAMETERS)

    # -- on the event loop ---------------------------------------------------------------------

    def _apply(self, changes: dict[str, Any]) -> None:
        try:
            self.arm.params.update(changes)
        except ParameterError as exc:  # the values changed meanwhile (code set them): say so
            self._status(f"parameters not set, nothing changed: {exc}", "Warning")
        self.sync()

    def sync(self) -> None:
        """Keep ``values`` current and tell subscribed clients when the parameters changed."""
        snapshot = self.arm.params.snapshot()
        if snapshot is self._snapshot:
            return
        old, self._snapshot = self.values, snapshot
        self.values = dict(snapshot.values)
        changed = [k for k, v in self.values.items() if old.get(k) != v]
        if changed and self.server is not None:
            self.server.publish_parameter_values([parameter(k, self.values[k]) for k in changed])
