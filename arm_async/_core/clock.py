"""The sim clock: control ticks, sim-time sleepers and sim-time deadlines.

Only the stepping task advances the clock. Other tasks wait on it (``sleep_until``) or arm a
deadline on it (``Deadline``: what ``Arm.move_on_after`` and friends cancel a scope with). Both are
stored in one heap ordered by tick, then by arrival, so waking is deterministic; a sleeper whose
task is cancelled, and a deadline that is disarmed, leaves the heap at once.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable

import anyio

from .._scopes import DeadlineScope

__all__ = ("Deadline", "SimCancelScope", "SimClock")


class _Entry:
    __slots__ = ("action", "error", "event", "seq", "tick")

    def __init__(self, tick: int, seq: int, action: Callable[[], None] | None) -> None:
        self.tick = tick
        self.seq = seq
        self.action = action
        self.event: anyio.Event | None = None if action is not None else anyio.Event()
        self.error: BaseException | None = None

    def __lt__(self, other: _Entry) -> bool:
        return (self.tick, self.seq) < (other.tick, other.seq)


class Deadline:
    """A callback armed on the sim clock (``SimClock.deadline``); ``disarm()`` is idempotent."""

    __slots__ = ("_clock", "_entry", "fired")

    def __init__(self, clock: SimClock, entry: _Entry) -> None:
        self._clock = clock
        self._entry = entry
        self.fired = False
        """Whether the callback ran."""

    def disarm(self) -> None:
        """Never run the callback (harmless after it ran)."""
        self._clock._remove(self._entry)


class SimClock:
    """Control ticks of ``dt`` seconds, and what waits on them.

    Args:
        dt: Control period = physics timestep [s].
    """

    __slots__ = ("_heap", "_seq", "dt", "tick")

    def __init__(self, dt: float) -> None:
        self.dt = dt
        self.tick = 0
        """Control ticks stepped so far."""
        self._heap: list[_Entry] = []
        self._seq = 0

    @property
    def time(self) -> float:
        """Sim time [s]."""
        return self.tick * self.dt

    def ticks_for(self, seconds: float) -> int:
        """Whole ticks covering ``seconds`` [s] (rounded up, tolerant to float rounding)."""
        return math.ceil(seconds / self.dt - 1e-9)

    @property
    def next_tick(self) -> int | None:
        """The earliest tick something waits for, or None."""
        return self._heap[0].tick if self._heap else None

    @property
    def waiting(self) -> int:
        """Sleepers and armed deadlines."""
        return len(self._heap)

    def _push(self, tick: int, action: Callable[[], None] | None) -> _Entry:
        self._seq += 1
        entry = _Entry(tick, self._seq, action)
        heapq.heappush(self._heap, entry)
        return entry

    def _remove(self, entry: _Entry) -> None:
        heap = self._heap
        for i, e in enumerate(heap):
            if e is entry:
                last = heap.pop()
                if i < len(heap):
                    heap[i] = last
                    heapq.heapify(heap)
                return

    async def sleep_until(self, tick: int) -> None:
        """Wait until control tick ``tick`` has been stepped (a checkpoint if it has)."""
        if tick <= self.tick:
            await anyio.lowlevel.checkpoint()
            return
        entry = self._push(tick, None)
        assert entry.event is not None
        try:
            await entry.event.wait()
        finally:
            if not entry.event.is_set():  # cancelled: leave the heap now
                self._remove(entry)
        if entry.error is not None:
            raise entry.error

    def deadline(self, tick: int, action: Callable[[], None]) -> Deadline:
        """Run ``action()`` in the stepping task once tick ``tick`` has been stepped."""
        handle: Deadline

        def fire() -> None:
            handle.fired = True
            action()

        handle = Deadline(self, self._push(tick, fire))
        return handle

    def wake_due(self) -> bool:
        """Wake sleepers and fire deadlines due at the current tick; returns whether any was."""
        heap, now, woke = self._heap, self.tick, False
        while heap and heap[0].tick <= now:
            entry = heapq.heappop(heap)
            if entry.action is not None:
                entry.action()
            else:
                assert entry.event is not None
                entry.event.set()
            woke = True
        return woke

    def close(self, error: BaseException) -> None:
        """Wake every sleeper with ``error``; drop every deadline."""
        heap, self._heap = self._heap, []
        for entry in heap:
            if entry.event is not None:
                entry.error = error
                entry.event.set()


class SimCancelScope(DeadlineScope):
    """A cancel scope whose deadline is sim time: ``Arm.move_on_after`` and friends.

    Use it like anyio's ``move_on_after``/``fail_after``: ``with arm.move_on_after(2.0):``. When
    the deadline's tick has been stepped the scope is cancelled (from the stepping task), so a goal
    awaited inside it is canceled and the arm brakes. With ``fail=True`` leaving the scope because
    of the deadline raises ``TimeoutError``.
    """

    __slots__ = ("_armed", "_clock", "_tick")

    def __init__(self, clock: SimClock, tick: int, *, fail: bool) -> None:
        super().__init__(fail=fail)
        self._clock = clock
        self._tick = tick
        self._armed: Deadline | None = None

    @property
    def deadline(self) -> float:
        """The deadline [sim s]."""
        return self._tick * self._clock.dt

    def _deadline(self) -> float:
        return self.deadline

    def _arm(self) -> None:
        if self._tick <= self._clock.tick:
            self._scope.cancel()
        else:
            self._armed = self._clock.deadline(self._tick, self._scope.cancel)

    def _disarm(self) -> bool:
        armed, self._armed = self._armed, None
        if armed is None:
            return True  # entered at or past its deadline
        armed.disarm()
        return armed.fired
