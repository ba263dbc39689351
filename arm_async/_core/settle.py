"""Fast mode's clock rule: sim time advances only while every other task is blocked.

This is what trio's ``MockClock(autojump_threshold=0)`` does for its virtual clock, and what makes
fast mode deterministic on both backends: whatever order the event loop runs woken tasks in, each
of them has run up to its next wait before the physics moves on, so it sees the same sim time and
state, and its requests apply at the same tick. Tasks waiting on wall-clock things (a socket, an
``anyio.sleep``) count as blocked: sim time races ahead of them.

A task that never blocks (it spins on ``await anyio.sleep(0)``) would hold the clock forever; after
``MAX_WAIT`` seconds of wall time the stepping task goes on anyway, and counts it.

When no task has become runnable since the stepping task last settled, and it has not yielded
since (nothing was published to a waiting receiver, no sleeper woke), every other task is still
blocked: the rule holds without yielding at all, so a lone arm skips the yield (``runnable_probe`` tells),
except once every ``YIELD_EVERY`` seconds of wall time so that the event loop still serves I/O and
signals. (Only since a settle: on trio, tasks woken together with the stepping task wait in a batch
that ``runnable_probe`` cannot see.)
"""

from __future__ import annotations

import asyncio
import sys
import time
from collections.abc import Callable

import anyio
from anyio.lowlevel import RunVar

__all__ = ("MAX_WAIT", "YIELD_EVERY", "Conductor", "conductor", "runnable_probe", "settle")

#: Longest wall time [s] one settle waits for busy tasks before the physics goes on regardless.
MAX_WAIT = 0.05
#: Longest wall time [s] a lone arm in fast mode steps without yielding to the event loop.
YIELD_EVERY = 0.005


def runnable_probe() -> Callable[[], bool]:
    """A function telling whether some task other than the current one may be ready to run (True
    when unsure), for the event loop running now: its backend is looked up once, since a stepping
    task asks at every tick boundary."""
    trio = sys.modules.get("trio")
    if trio is not None and trio.lowlevel.in_trio_run():
        statistics = trio.lowlevel.current_statistics
        return lambda: statistics().tasks_runnable > 0
    ready = getattr(asyncio.get_running_loop(), "_ready", None)  # the loop's own queue, for its life
    if ready is None:
        return lambda: True
    return lambda: bool(ready)


async def settle() -> bool:
    """Return once every other task is blocked; False when ``MAX_WAIT`` ran out first."""
    trio = sys.modules.get("trio")
    if trio is not None and trio.lowlevel.in_trio_run():
        import trio.testing

        with trio.move_on_after(MAX_WAIT):
            await trio.testing.wait_all_tasks_blocked()
            return True
        return False
    loop = asyncio.get_running_loop()
    ready = getattr(loop, "_ready", None)
    if ready is None:  # not the standard event loop: use its public, slower equivalent
        with anyio.move_on_after(MAX_WAIT):
            await anyio.wait_all_tasks_blocked()
            return True
        return False
    # On the standard loop a task that can run has a callback in the ready queue. When this task
    # resumes from a yield and the queue is empty, every other task is waiting on a future.
    await asyncio.sleep(0)
    if not ready:
        return True
    deadline = time.perf_counter() + MAX_WAIT
    while True:
        await asyncio.sleep(0)
        if not ready:
            return True
        if time.perf_counter() > deadline:
            return False


class _Waiter:
    __slots__ = ("event", "lead")

    def __init__(self) -> None:
        self.event = anyio.Event()
        self.lead = False


class Conductor:
    """The fast-mode arms of one event loop, settling together.

    Each arm's stepping task waits for every *other* task to block, so two arms in one loop would
    each wait for the other forever. Instead they park here: the last to arrive leads, waits for
    every task that is not a parked stepping task to block, then releases them all. Each arm's own
    sim time stays its own; an arm whose tasks do not touch another arm stays deterministic.
    """

    __slots__ = ("leading", "members", "waiting")

    def __init__(self) -> None:
        self.members = 0
        self.waiting: list[_Waiter] = []
        self.leading = False

    def join(self) -> None:
        """A fast-mode stepping task starts."""
        self.members += 1

    def leave(self) -> None:
        """A fast-mode stepping task ends; if the others are all parked, one of them now leads."""
        self.members -= 1
        self._promote()

    def _promote(self) -> None:
        if self.waiting and not self.leading and len(self.waiting) >= self.members:
            first = self.waiting[0]
            first.lead = True
            self.leading = True
            first.event.set()

    async def settle(self) -> bool:
        """``settle()`` for one member: returns once every task but the parked members is blocked."""
        if self.members <= 1 and not self.waiting:
            return await settle()
        me = _Waiter()
        self.waiting.append(me)
        self._promote()
        if not me.lead:
            await me.event.wait()
        if not me.lead:
            return True
        try:
            ok = await settle()
        finally:
            waiting, self.waiting = self.waiting, []
            self.leading = False
            for other in waiting:
                if other is not me:
                    other.event.set()
        return ok


_CONDUCTOR: RunVar[Conductor] = RunVar("arm_async_conductor")


def conductor() -> Conductor:
    """The ``Conductor`` of the running event loop (created on first use)."""
    try:
        return _CONDUCTOR.get()
    except LookupError:
        value = Conductor()
        _CONDUCTOR.set(value)
        return value
