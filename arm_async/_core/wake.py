"""Waking the realtime stepping task when a request arrives.

In realtime mode the stepping task steps a batch of control ticks at once, then sleeps until the
wall clock reaches the batch's end. A request (a goal, a cancel, a command, a parameter change, a
``call_in_sim``) made during that sleep calls ``Waker.wake``: the sleep ends at once and the request
applies at the tick boundary the arm has reached, before the next control tick is stepped, instead
of waiting up to a whole batch (5 ms) of wall time. The stepping task then sleeps on to the same
wall-clock deadline, so the pacing, and the lateness of every batch, are those of a plain sleep.

``sleep`` is one future and one timer on asyncio (what ``asyncio.sleep`` costs) and one event in a
deadline scope on trio. Everything runs on the event loop's thread: ``wake`` is synchronous.
"""

from __future__ import annotations

import asyncio
import sys
from collections.abc import Callable, Mapping
from typing import Any

from ..params import Params

__all__ = ("LiveParams", "Waker")


def _resolve(future: asyncio.Future[bool], woken: bool) -> None:
    if not future.done():
        future.set_result(woken)


class Waker:
    """An interruptible sleep for one task (the stepping task) and the call that interrupts it."""

    __slots__ = ("_event", "_future", "_trio", "woken")

    def __init__(self) -> None:
        self.woken = False
        """Whether ``wake`` was called since the last ``clear``."""
        self._future: asyncio.Future[bool] | None = None
        self._event: Any = None  # trio.Event while a trio sleep is on
        self._trio: Any = None

    def clear(self) -> None:
        """Forget earlier wakes: called right before the requests are applied."""
        self.woken = False

    def wake(self) -> None:
        """End the current (or the next) ``sleep`` early. Synchronous, on the loop's thread."""
        self.woken = True
        future = self._future
        if future is not None:
            _resolve(future, True)
        elif self._event is not None:
            self._event.set()

    async def sleep(self, seconds: float) -> bool:
        """Sleep ``seconds`` [s] of wall time, or less if woken; returns whether it was woken."""
        if self.woken:
            return True
        if self._trio is None:
            trio = sys.modules.get("trio")
            self._trio = trio if trio is not None and trio.lowlevel.in_trio_run() else False
        if self._trio:
            trio = self._trio
            self._event = event = trio.Event()
            try:
                with trio.move_on_after(seconds):
                    await event.wait()
            finally:
                self._event = None
            return self.woken
        loop = asyncio.get_running_loop()
        future: asyncio.Future[bool] = loop.create_future()
        self._future = future
        timer = loop.call_later(seconds, _resolve, future, False)
        try:
            return await future
        finally:
            timer.cancel()
            self._future = None


class LiveParams(Params):
    """An arm's live parameters: ``Params`` that call ``on_change()`` after every change (the
    stepping task's ``Waker.wake``, so a change reaches a streamed command at the next tick)."""

    def __init__(self, values: Mapping[str, object] | None = None, specs: Any = None) -> None:
        self.on_change: Callable[[], None] = lambda: None
        if specs is None:
            super().__init__(values)
        else:
            super().__init__(values, specs)

    def update(self, values: Mapping[str, object] | None = None, /, **kwargs: object) -> None:
        super().update(values, **kwargs)
        self.on_change()
