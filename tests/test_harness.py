"""The test harness users get: the pytest plugin's fixtures, helpers and the safety monitor."""

from __future__ import annotations

import pytest

from arm_async import GoalStatus
from arm_async.testing import ConditionTimeout, SafetyMonitor, SafetyViolation, run_for, sim_arm, wait_for
from trajectories import JointLimits


@pytest.mark.asyncio
async def test_the_arm_fixture_is_fast_deterministic_and_monitored(arm) -> None:
    assert arm.time < 0.1 and not arm.realtime and arm.camera is None
    assert isinstance(arm.monitor, SafetyMonitor)
    result = await arm.safe_move(1.0, 2.0)
    assert result.status is GoalStatus.SUCCEEDED
    assert arm.monitor.ticks >= result.time_elapsed / arm.dt - 1
    commanded, measured = arm.monitor.arrays()
    assert commanded.shape[1] == 7 and measured.shape[1] == 5 and len(commanded) == arm.monitor.ticks


@pytest.mark.asyncio
async def test_the_factory_takes_open_arm_arguments(arm_factory) -> None:
    async with arm_factory(start=(1.0, 0.5), params={"max_velocity": 0.5}) as arm:
        assert arm.joint_state.position == pytest.approx((1.0, 0.5))
        result = await arm.safe_move(0.0, 0.0)
        assert result.time_elapsed >= 2.0


@pytest.mark.asyncio
async def test_wait_for_and_run_for_read_naturally(arm) -> None:
    handle = await arm.start_move(2.0, 0.0)
    state = await wait_for(arm, lambda s: s.position[0] > 1.0, within=5.0, what="joint_1 past 1 rad")
    assert state.position[0] > 1.0 and state.stamp < 2.0
    await handle.wait()
    await run_for(arm, 0.5)
    with pytest.raises(ConditionTimeout, match=r"joint_2 above 1 rad did not hold within 0.5 s of sim time"):
        await wait_for(arm, lambda s: s.position[1] > 1.0, within=0.5, what="joint_2 above 1 rad")


@pytest.mark.anyio
async def test_the_monitor_fails_the_test_at_the_violating_tick() -> None:
    with pytest.raises(SafetyViolation, match=r"t=\d+\.\d+ s: joint_1 acceleration .* exceeds the limit 0.1"):
        async with sim_arm() as arm:
            await arm.start_move(1.0, 1.0)

            def lower_the_bar(model, data) -> None:
                arm._core.limits_in_force = JointLimits.uniform(2, 0.1, 0.1, 0.1)

            await arm.call_in_sim(lower_the_bar)
            await arm.sleep(1.0)


@pytest.mark.anyio
async def test_the_monitor_checks_the_safe_zone() -> None:
    with pytest.raises(SafetyViolation, match="outside the safe zone"):
        async with sim_arm() as arm:
            await arm.start_move(1.0, 1.0)

            def shrink(model, data) -> None:
                arm._core.allowed_in_force = ((0.0, 0.0), (0.01, 0.01))

            await arm.call_in_sim(shrink)
            await arm.sleep(1.0)
