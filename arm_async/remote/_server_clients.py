"""Who is connected to a served arm: the clients whose liveliness token is alive.

Each client declares a token under the server's prefix (``wire.Keys.client_tokens``); the server's
liveliness subscriber (with history: the clients already there count too) adds it when it appears.
A token that lapses (the client's process died, its network went away) is handed on at once
(``lapsed``: the goal service cancels that client's goals, so the arm brakes, and refuses those
still waiting for the dispatcher).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from .errors import require_zenoh

__all__ = ("Clients",)


class Clients:
    """The live clients of one server; ``lapsed(client)`` runs when a client's token lapses."""

    def __init__(self, lapsed: Callable[[str], None]) -> None:
        self._clients: set[str] = set()
        self._lapsed = lapsed

    def __len__(self) -> int:
        return len(self._clients)

    @property
    def alive(self) -> frozenset[str]:
        """The ids of the clients whose liveliness token is alive."""
        return frozenset(self._clients)

    def on_client(self, sample: Any) -> None:
        """A liveliness sample (a ``zenoh.Sample``) of a client token: it appeared or lapsed."""
        zenoh: Any = require_zenoh()
        client = str(sample.key_expr).rsplit("/", 1)[-1]
        if sample.kind == zenoh.SampleKind.PUT:
            self._clients.add(client)
            return
        self._clients.discard(client)
        self._lapsed(client)
