"""The live view's one way across the thread boundary: a callable handed to the event loop.

The SDK's callbacks run on its Rust threads and never touch the arm; what they need done is handed
to the event loop by ``Portal.call`` (asyncio's ``call_soon_threadsafe``, trio's
``TrioToken.run_sync_soon``), without waiting.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import anyio.lowlevel

__all__ = ("Portal",)


class Portal:
    """Hands a callable to the event loop from any thread, without waiting (asyncio or trio)."""

    def __init__(self) -> None:
        # anyio's own token of the running loop (no sniffio: anyio does not need it, only trio
        # brings it): asyncio's loop, or trio's TrioToken. Each has its thread-safe "call soon".
        loop: Any = anyio.lowlevel.current_token().native_token
        self._call: Callable[..., Any] = getattr(loop, "run_sync_soon", None) or loop.call_soon_threadsafe
        self.open = True

    def call(self, fn: Callable[..., Any], *args: Any) -> bool:
        """Run ``fn(*args)`` soon on the event loop; False when the loop is gone or the view closed."""
        if not self.open:
            return False
        try:
            self._call(fn, *args)
        except RuntimeError:  # the loop has closed (trio: RunFinishedError)
            return False
        return True
