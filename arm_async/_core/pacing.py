"""Pacing: when the stepping task may step its next batch, how long the batch is, and the record.

Realtime mode. Batch after batch, sim time follows the wall clock from an anchor (the wall time
and tick at the start): a batch waits until the wall clock reaches its first tick (``wait``). How
late each batch starts is recorded (``record``; ``Arm.lateness``); when pacing falls more than
``MAX_CATCH_UP`` behind, it gives up catching up and re-anchors (``resyncs``).

Fast mode. A batch waits for fast mode's clock rule (``settle``: every other task blocked), unless
the rule still holds without yielding (``still_settled``). ``pace`` holds a fast arm to the wall
clock as well (``Arm.paced``), so an arm kept up after its work does not spin a core.

Either way a batch ends at the next tick somebody waits for (``batch_size``): a sleeper's deadline,
a goal's or a command stream's next check, a joint state, a camera period or a frame due.
"""

from __future__ import annotations

import itertools
import time
from collections import deque
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING

import anyio
import numpy as np
import numpy.typing as npt

from .clock import SimClock
from .settle import YIELD_EVERY, Conductor, conductor, runnable_probe

if TYPE_CHECKING:
    from .camera_feed import Camera

__all__ = ("FAST_BATCH", "LATENESS_KEPT", "MAX_CATCH_UP", "REALTIME_BATCH", "Pacing", "Statistics")

#: Longest batch of control ticks between two tick boundaries, fast and realtime.
FAST_BATCH = 20
REALTIME_BATCH = 5
#: How far behind the wall clock realtime pacing may fall before it gives up catching up [s].
MAX_CATCH_UP = 0.5
#: Batches whose lateness the record keeps (the newest).
LATENESS_KEPT = 100_000


@dataclass(frozen=True, slots=True)
class Statistics:
    """What the stepping task has done so far (``Arm.statistics()``).

    Attributes:
        ticks: Control ticks stepped.
        sim_time: Sim time [s].
        batches: Batches of ticks between tick boundaries.
        frames_rendered: Camera images rendered and published.
        frames_late: Frames published after their due time (realtime: the renderer fell behind).
        frames_skipped: Camera periods not rendered because the renderer was still busy (realtime).
        realtime: Whether the arm is paced to the wall clock.
        lateness_p50: Median lateness of a batch's first tick behind the wall clock [s] (realtime).
        lateness_p99: 99th percentile of that lateness [s] (realtime).
        lateness_max: Largest lateness [s] (realtime).
        resyncs: Times realtime pacing fell more than ``MAX_CATCH_UP`` behind and re-anchored.
        busy_waits: Fast-mode boundaries where a task that never blocked held the clock back for
            ``settle.MAX_WAIT`` of wall time (0 in a well-behaved program).
        command_errors: Commands that could not be planned (the arm braked instead).
        collision_brakes: Commands and stream ends refused by Safety rule 8 (the arm braked short of
            the collision instead), counted once per stop.
    """

    ticks: int
    sim_time: float
    batches: int
    frames_rendered: int
    frames_late: int
    frames_skipped: int
    realtime: bool
    lateness_p50: float
    lateness_p99: float
    lateness_max: float
    resyncs: int
    busy_waits: int
    command_errors: int
    collision_brakes: int = 0


class Pacing:
    """The pacing of one arm's stepping task (``realtime`` or fast) on its sim ``clock``."""

    __slots__ = ("_conductor", "_lateness", "_lateness_max", "_recorded", "_resyncs", "_runnable", "_settled",
                 "_tick0", "_wall0", "_yielded", "batches", "busy_waits", "clock", "paced", "realtime")

    def __init__(self, clock: SimClock, realtime: bool) -> None:
        self.clock = clock
        self.realtime = realtime
        self.batches = 0
        """Batches stepped."""
        self.busy_waits = 0
        """Fast-mode settles that ran out of ``settle.MAX_WAIT``."""
        self._settled = False  # whether every other task was blocked at the last settle, with no yield since
        self._yielded = 0.0
        self._runnable: Callable[[], bool] = lambda: True  # settle.runnable_probe() once running
        self._conductor: Conductor | None = None
        self._wall0, self._tick0 = 0.0, 0  # realtime: the wall time [s] of tick _tick0
        self._lateness: deque[float] = deque(maxlen=LATENESS_KEPT)
        self._lateness_max = 0.0
        self._recorded = 0
        self._resyncs = 0
        self.paced: tuple[float, int] | None = None
        """Fast mode held to the wall clock: (wall [s], tick) at its start, or None."""

    # -- realtime --------------------------------------------------------------------------------

    def anchor(self) -> None:
        """Sim time follows the wall clock from now on (the stepping loop starts)."""
        self._wall0, self._tick0 = anyio.current_time(), self.clock.tick

    def wait(self) -> float:
        """Wall time [s] until the current tick's deadline (negative: it has passed)."""
        return self._wall0 + (self.clock.tick - self._tick0) * self.clock.dt - anyio.current_time()

    def record(self) -> None:
        """Record how late the batch about to be stepped starts; re-anchor when more than
        ``MAX_CATCH_UP`` late."""
        clock = anyio.current_time
        lateness = clock() - (self._wall0 + (self.clock.tick - self._tick0) * self.clock.dt)
        if lateness > MAX_CATCH_UP:
            self._wall0, self._tick0 = clock(), self.clock.tick
            self._resyncs += 1
        self._lateness.append(max(lateness, 0.0))
        self._lateness_max = max(self._lateness_max, lateness)
        self._recorded += 1

    def lateness_mark(self) -> int:
        """Batches whose lateness was recorded so far."""
        return self._recorded

    def lateness(self, since: int | None = None) -> npt.NDArray[np.float64]:
        """The lateness [s] of each batch recorded since ``since`` (a ``lateness_mark``; None:
        every one kept), oldest first, of those the record still keeps."""
        kept = self._lateness
        skip = 0 if since is None else max(since - (self._recorded - len(kept)), 0)
        return np.fromiter(itertools.islice(kept, skip, None), np.float64)

    # -- fast mode -------------------------------------------------------------------------------

    @contextmanager
    def conducted(self) -> Iterator[None]:
        """The stepping loop's block: a fast arm settles with the other fast arms of its event
        loop (their ``Conductor``) while it runs."""
        if self.realtime:
            yield
            return
        self._conductor = conductor()
        self._runnable = runnable_probe()
        self._conductor.join()
        try:
            yield
        finally:
            self._conductor.leave()

    def pace(self, on: bool) -> None:
        """Fast mode only: from now on (``on``) pace sim time to the wall clock, as realtime mode
        does, or (``not on``) race ahead again. A fast arm held after its work (``--hold``) steps
        at the wall clock's pace instead of spinning a core; the clock rule still holds."""
        self.paced = (anyio.current_time(), self.clock.tick) if on else None

    @contextmanager
    def held(self) -> Iterator[None]:
        """Pace a fast arm (``pace``) within the block, unless realtime or already paced."""
        if self.realtime or self.paced is not None:
            yield
            return
        self.pace(True)
        try:
            yield
        finally:
            self.pace(False)

    async def sleep_paced(self) -> None:
        """Fast mode held to the wall clock: sleep until the current tick's wall time."""
        assert self.paced is not None
        wall, tick = self.paced
        await anyio.sleep(max(wall + (self.clock.tick - tick) * self.clock.dt - anyio.current_time(), 0.0))
        self._settled = False  # others may have run meanwhile

    def unsettle(self) -> None:
        """Other tasks may have run (the stepping task waited): the clock rule must be checked again."""
        self._settled = False

    def still_settled(self) -> bool:
        """Whether the clock rule holds without yielding: nobody became runnable since the last
        settle and this task has not yielded since, so every other task (other arms' stepping
        tasks too, parked in the conductor) is still blocked."""
        return self._settled and time.perf_counter() - self._yielded < YIELD_EVERY and not self._runnable()

    async def settle(self) -> None:
        """Fast mode's clock rule (``settle``): return once every other task is blocked."""
        assert self._conductor is not None
        if not await self._conductor.settle():
            self.busy_waits += 1
        self._settled, self._yielded = True, time.perf_counter()

    # -- batches ---------------------------------------------------------------------------------

    def batch_size(self, ends: tuple[int | None, ...], camera: Camera) -> int:
        """Ticks to step now: at most a batch, up to the first of ``ends`` (ticks somebody waits
        for; None: nobody) and the camera's next period or frame due."""
        tick = self.clock.tick
        end = tick + (REALTIME_BATCH if self.realtime else FAST_BATCH)
        for due in ends:
            if due is not None:
                end = min(end, due)
        if camera.working:
            if camera.wanted:
                end = min(end, camera.next_tick)
            due = camera.due_tick()
            if due is not None and due > tick:  # (realtime: an overdue frame goes out when it is ready)
                end = min(end, due)
        return max(end - tick, 1)

    def statistics(self, camera: Camera, command_errors: int, collision_brakes: int = 0) -> Statistics:
        """The record so far, with the ``camera``'s counters and the follower's ``command_errors``
        and ``collision_brakes`` (Safety rule 8)."""
        lat = np.fromiter(self._lateness, float) if self._lateness else np.zeros(1)
        return Statistics(
            ticks=self.clock.tick,
            sim_time=self.clock.time,
            batches=self.batches,
            frames_rendered=camera.rendered,
            frames_late=camera.late,
            frames_skipped=camera.skipped,
            realtime=self.realtime,
            lateness_p50=float(np.percentile(lat, 50)),
            lateness_p99=float(np.percentile(lat, 99)),
            lateness_max=self._lateness_max,
            resyncs=self._resyncs,
            busy_waits=self.busy_waits,
            command_errors=command_errors,
            collision_brakes=collision_brakes,
        )
