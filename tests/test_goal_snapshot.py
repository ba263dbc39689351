"""A goal obeys the parameter snapshot taken by its ``start_move`` (docs/async-api.md): its
tolerances are read once, never live. Each test first shows that the changed value, had the goal
started with it, ends the goal otherwise: so a goal that read it live would fail the test."""

from __future__ import annotations

import pytest

from arm_async import GoalStatus
from arm_async.testing import sim_arm

pytestmark = pytest.mark.anyio


async def test_a_path_tolerance_lowered_under_a_running_goal_does_not_abort_it() -> None:
    async with sim_arm() as arm:
        arm.params["path_tolerance"] = 0.001
        strict = await arm.start_move(1.0, 1.0)  # the same motion under 0.001 rad: aborted
        result = await strict.wait()
        assert result.status is GoalStatus.ABORTED and "path_tolerance 0.001" in result.message
    async with sim_arm() as arm:
        handle = await arm.start_move(1.0, 1.0)
        await arm.sleep(0.1)
        arm.params["path_tolerance"] = 0.001
        result = await handle.wait()
        assert result.status is GoalStatus.SUCCEEDED, result.message
        assert handle.params.values["path_tolerance"] == 0.1 and arm.params["path_tolerance"] == 0.001


async def test_a_goal_time_tolerance_lowered_under_a_running_goal_does_not_abort_it() -> None:
    async with sim_arm() as arm:
        arm.params.update(goal_time_tolerance=0.0, goal_tolerance=1e-4, stopped_velocity=1e-4)
        strict = await arm.start_move(1.0, 1.0)  # not within 1e-4 rad, still, on the planned end's tick
        assert (await strict.wait()).status is GoalStatus.ABORTED
    async with sim_arm() as arm:
        handle = await arm.start_move(1.0, 1.0)
        await arm.sleep(0.1)
        arm.params.update(goal_time_tolerance=0.0, goal_tolerance=1e-4, stopped_velocity=1e-4)
        result = await handle.wait()
        assert result.status is GoalStatus.SUCCEEDED, result.message


@pytest.mark.parametrize("speed", [1e-6, 1e-4])
async def test_a_goal_speed_below_the_floor_moves_at_the_0_001_floor(speed: float) -> None:
    """docs/safety.md: a goal's speed scales its limits, never below 0.001 (rad/s, rad/s², rad/s³)."""
    from trajectories import JointLimits, State, plan_move

    async with sim_arm() as arm:
        start = arm.joint_state.position
        target = (start[0] + 0.001, start[1])
        handle = await arm.start_move(*target, speed=speed)
        floor = plan_move(State.at_rest(start), target, JointLimits.uniform(2, 1e-3, 1e-3, 1e-3)).duration
        assert handle.planned_duration == pytest.approx(floor, rel=1e-6)
        assert handle.cancel()
