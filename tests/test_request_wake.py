"""Realtime: a request made while the stepping task waits for the wall clock applies at once, not
at the end of the batch (5 ms later). Run on trio's MockClock, so wall time is exact and the test
deterministic: wall time passes only while every task waits, never while one computes."""

from __future__ import annotations

from typing import Any

import anyio
import pytest

from arm_async import open_arm
from arm_async.events import Cause, PlanStarted

trio = pytest.importorskip("trio")
from trio.testing import MockClock

#: Wall offsets [s] at which the requests are made: spread over a batch's 5 ms.
OFFSETS = (0.0003, 0.0011, 0.0017, 0.0024, 0.0029, 0.0036, 0.0043, 0.0048)


class Applied:
    """An observer of the arm: the (wall time, event) of every plan, as the stepping task starts it."""

    def __init__(self) -> None:
        self.plans: list[tuple[float, PlanStarted]] = []

    def on_attach(self, *args: object) -> None:
        pass

    def on_event(self, event: object) -> None:
        if isinstance(event, PlanStarted):
            self.plans.append((trio.current_time(), event))

    def on_tick(self, *args: object) -> None:
        pass

    def after(self, wall: float, cause: Cause) -> tuple[float, PlanStarted]:
        return next((w, e) for w, e in self.plans if w >= wall and e.cause is cause)


def run(fn: Any) -> None:
    anyio.run(fn, backend="trio", backend_options={"clock": MockClock(autojump_threshold=0)})


def test_a_goal_a_cancel_a_command_and_a_call_apply_within_one_tick_of_wall_time() -> None:
    async def main() -> None:
        applied = Applied()
        async with open_arm(realtime=True, camera=False) as arm:
            arm.add_observer(applied)
            await arm.sleep(0.05)
            for k, offset in enumerate(OFFSETS):
                # A goal: accepted (and EXECUTING) at the tick the arm has reached, within one tick
                # of wall time (before: at the end of the batch, up to 5 ms later).
                await trio.sleep(offset)
                wall, submitted = trio.current_time(), arm.time
                handle = await arm.start_move(0.5 + 0.1 * k, 0.5)
                assert trio.current_time() - wall <= arm.dt, (offset, trio.current_time() - wall)
                assert handle.accepted_at == submitted
                # A cancel: the brake starts within one tick of wall time, at the tick reached.
                await trio.sleep(offset + 0.01)
                wall, tick = trio.current_time(), round(arm.time / arm.dt)
                handle.cancel()
                await trio.sleep(0.005)
                at, brake = applied.after(wall, Cause.BRAKE)
                assert at - wall <= arm.dt and brake.tick == tick, (offset, at - wall, brake.tick, tick)
                await handle.wait()
                # A streamed command: followed from the tick reached.
                await trio.sleep(offset)
                wall, tick = trio.current_time(), round(arm.time / arm.dt)
                arm.command(0.2, 0.2 + 0.05 * k)
                await trio.sleep(0.005)
                at, follow = applied.after(wall, Cause.COMMAND)
                assert at - wall <= arm.dt and follow.tick == tick, (offset, at - wall, follow.tick, tick)
                # A call in the stepping task.
                await trio.sleep(offset)
                wall = trio.current_time()
                await arm.call_in_sim(lambda m, d: None)
                assert trio.current_time() - wall <= arm.dt, (offset, trio.current_time() - wall)
                await arm.sleep(0.3)

    run(main)

