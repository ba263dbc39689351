"""Who may control the arm through the live view: the ``control`` switch, and the clients the gate
(``arm_async.viz.gate``) vouched for.

The gate hands the SDK a one-time token as the id of a ``getParameters`` request of its own; the
view's listener sees it arrive with the SDK's client id (``redeem``), and from then on that client
may call the services and set parameters (``may_control``).
"""

from __future__ import annotations

import secrets
from collections.abc import Awaitable, Callable

import anyio

from ._portal import Portal

__all__ = ("NO_CONTROL", "READ_ONLY", "VOUCH", "Access")

#: Why a read-only view refuses a parameter set (the app shows it).
READ_ONLY = ("the live view is read-only: serve it with control to set parameters and call safe_move "
             "(CLI: --foxglove-control; code: viz.foxglove(arm, control=True))")
#: Why a connection of a view with control on may not control (the app shows it).
NO_CONTROL = ("this connection may watch, not control: it comes from a web page whose Origin is not allowed "
              "control (allow it: --foxglove-origin ORIGIN; code: viz.foxglove(arm, control=True, origins=[...])), "
              "or not through the live view's port")
#: The id prefix of the gate's vouchers (``gate.py``).
VOUCH = "arm_async/vouch/"


class Access:
    """The control switch and the clients allowed control, on both sides of the thread boundary."""

    def __init__(self, portal: Portal, *, control: bool = False) -> None:
        self.control = control
        """Whether clients may call the services and set parameters at all."""
        self.portal = portal
        self.controllers: dict[int, str | None] = {}
        """The SDK's ids of the clients the gate vouched for, and their Origin (None: a native client)."""
        self._vouchers: dict[str, tuple[str | None, anyio.Event]] = {}

    # -- on the SDK's threads -----------------------------------------------------------------

    def may_control(self, client_id: int) -> bool:
        """Whether this client may call the services and set parameters (the gate vouched for it)."""
        return self.control and client_id in self.controllers

    def redeem(self, request_id: str, client_id: int) -> None:
        """The gate's voucher ``request_id`` (a ``getParameters`` id) arrived from ``client_id``:
        that client may control (an unknown or spent voucher grants nothing)."""
        voucher = self._vouchers.pop(request_id, None)
        if voucher is not None:
            self.controllers[client_id] = voucher[0]
            self.portal.call(voucher[1].set)

    # -- on the event loop ---------------------------------------------------------------------

    def vouch(self, origin: str | None) -> tuple[str, Callable[[], Awaitable[None]]]:
        """A one-time token for the gate to send as a ``getParameters`` id, and what to await until
        the SDK has shown it to ``on_get_parameters`` (which grants control to that client id)."""
        token = VOUCH + secrets.token_urlsafe(24)
        taken = anyio.Event()
        self._vouchers[token] = (origin, taken)

        async def wait() -> None:
            try:
                await taken.wait()
            finally:
                self._vouchers.pop(token, None)

        return token, wait
