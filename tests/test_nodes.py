"""The lesson's nodes as coroutines: simple_mover and look_away."""

from __future__ import annotations

import logging
import math

import anyio
import pytest

from arm_async import CameraConfig, GoalStatus, look_away, simple_mover
from arm_async.testing import sim_arm

pytestmark = pytest.mark.anyio

SMALL_CAMERA = CameraConfig(width=160, height=120)


async def test_simple_mover_streams_the_sine_and_the_arm_follows() -> None:
    async with sim_arm() as arm:
        errors = []
        async with anyio.create_task_group() as tg:
            tg.start_soon(simple_mover, arm)
            async with arm.joint_states(queue_size=1000) as states:
                async for s in states:
                    if s.stamp > 5.0:  # after the first half period's catch-up from rest
                        sine = math.sin(2 * math.pi * 0.1 * s.stamp) * math.pi / 2
                        errors.append(max(abs(q - sine) for q in s.position))
                    if s.stamp >= 25.0:
                        break
            tg.cancel_scope.cancel()
        # The arm tracks its jerk-limited reference tightly ...
        assert arm.monitor.max_tracking_error <= 0.01
        # ... and the reference runs alongside the sine, as close as the 1 rad/s limit allows
        # (the sine itself needs 0.987 rad/s).
        assert max(errors) <= 0.16
        assert sum(errors) / len(errors) <= 0.1


async def test_simple_mover_commands_at_10_hz_of_sim_time() -> None:
    async with sim_arm() as arm:
        seen = []
        real = arm.command

        def spy(j1: float, j2: float) -> None:
            seen.append((arm.time, j1, j2))
            real(j1, j2)

        arm.command = spy  # type: ignore[method-assign]
        with anyio.move_on_after(5):
            async with anyio.create_task_group() as tg:
                tg.start_soon(simple_mover, arm)
                await arm.sleep(1.0)
                tg.cancel_scope.cancel()
        times = [t - seen[0][0] for t, _, _ in seen]
        assert times[:4] == pytest.approx([0.0, 0.1, 0.2, 0.3])
        assert all(j1 == j2 for _, j1, j2 in seen)
        assert seen[5][1] == pytest.approx(math.sin(2 * math.pi * 0.1 * 0.5) * math.pi / 2)


async def test_look_away_moves_the_arm_off_the_sky_once(caplog: pytest.LogCaptureFixture) -> None:
    caplog.set_level(logging.WARNING, logger="arm_async")
    params = {"max_joint_1_angle": 1.57, "max_joint_2_angle": 1.57}
    async with sim_arm(camera=SMALL_CAMERA, params=params) as arm:
        results = []
        async with anyio.create_task_group() as tg:
            tg.start_soon(lambda: look_away(arm, on_result=results.append))
            await arm.sleep(8.0)  # far longer than one move: it must not re-trigger
            tg.cancel_scope.cancel()
        assert len(results) == 1 and results[0].status is GoalStatus.SUCCEEDED
        assert arm.joint_state.position == pytest.approx((1.57, 1.57), abs=0.01)
        async with arm.frames() as frames:
            assert not (await frames.receive()).is_uniform()
        warnings = [r.getMessage() for r in caplog.records if r.name == "arm_async.look_away"]
        assert len(warnings) == 1
        assert warnings[0].startswith("Camera detecting uniform image. Elapsed time to look at something nicer: 2.2")


async def test_look_away_waits_while_the_arm_moves() -> None:
    async with sim_arm(camera=SMALL_CAMERA) as arm:
        arm.command(0.0, 0.05)  # a small move that still looks at the sky
        started = []
        async with anyio.create_task_group() as tg:
            async def watch() -> None:
                started.append(await look_away(arm, max_moves=1))

            tg.start_soon(watch)
            await arm.sleep(0.1)
            assert not started  # moving: no goal yet
        result = started[0][0]
        assert result.succeeded and result.time_elapsed > 1.0


async def test_look_away_logs_a_preempted_move_and_keeps_watching(caplog: pytest.LogCaptureFixture) -> None:
    caplog.set_level(logging.WARNING, logger="arm_async.look_away")
    async with sim_arm(camera=SMALL_CAMERA) as arm:
        results = []
        async with anyio.create_task_group() as tg:
            tg.start_soon(lambda: look_away(arm, on_result=results.append))
            await arm.sleep(0.5)
            arm.command(0.0, 0.0)  # back to the sky, preempting look_away's goal
            await arm.sleep(8.0)
            tg.cancel_scope.cancel()
        assert [r.status for r in results][:2] == [GoalStatus.PREEMPTED, GoalStatus.SUCCEEDED]
        assert any("PREEMPTED" in r.getMessage() for r in caplog.records)


async def test_simple_mover_validates_its_arguments() -> None:
    async with sim_arm() as arm:
        with pytest.raises(ValueError, match="rate must be > 0"):
            await simple_mover(arm, rate=0)
        with pytest.raises(ValueError, match="amplitude must be a finite number"):
            await simple_mover(arm, amplitude=math.nan)
