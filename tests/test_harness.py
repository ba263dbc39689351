"""The test harness users get: the pytest plugin's fixtures, helpers and the safety monitor."""

from __future__ import annotations

import pytest

from arm_async import GoalStatus, Params
from arm_async.events import Cause, GoalRequested, PlanStarted
from arm_async.params import ParamSet
from arm_async.testing import ConditionTimeout, SafetyMonitor, SafetyViolation, run_for, sim_arm, wait_for
from trajectories import JointLimits, PlanKind, SafeZone, State


@pytest.mark.asyncio
async def test_the_arm_fixture_is_fast_deterministic_and_monitored(arm) -> None:
    assert arm.time < 0.1 and not arm.realtime and arm.camera is None
    assert isinstance(arm.monitor, SafetyMonitor)
    result = await arm.safe_move(1.0, 2.0)
    assert result.status is GoalStatus.SUCCEEDED
    assert arm.monitor.ticks >= result.time_elapsed / arm.dt - 1
    commanded, measured = arm.monitor.arrays()
    assert commanded.shape[1] == 7 and measured.shape[1] == 7 and len(commanded) == arm.monitor.ticks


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


# -- the monitor as an oracle: fed by hand, it must refuse what the rules forbid ----------------

DT = 0.001
#: What a hand-made event says is in force: deliberately wrong, since the oracle must never read it
#: (it recomputes the limits and the zone in force from the event's public facts).
TOLD = (JointLimits.uniform(2, 99.0, 99.0, 99.0), SafeZone.widest(2))


def params(**values) -> ParamSet:
    return Params(values).snapshot()


def monitor_at(position=(0.0, 0.0), **values) -> SafetyMonitor:
    monitor = SafetyMonitor(DT, ("joint_1", "joint_2"))
    monitor.on_attach(0, State.at_rest(position), params(**values))
    return monitor


def goal(monitor: SafetyMonitor, tick: int, speed: float = 1.0, **values) -> None:
    """A start_move call with ``values`` set and ``speed``, then its plan starting at ``tick``.
    The plan's event says it was planned with the defaults at full speed: the oracle must not
    believe it (it takes what the call asked for)."""
    monitor.on_request(GoalRequested(1, (0.0, 0.0), True, speed, params(**values), tick * DT))
    monitor.on_event(PlanStarted(tick, Cause.GOAL, PlanKind.MOVE, 1, params(), 1.0, (0.0, 0.0), *TOLD))


def run(monitor: SafetyMonitor, samples, first_tick: int = 1) -> None:
    for k, (p, v, a) in enumerate(samples):
        monitor.on_tick(first_tick + k, (list(p), list(v), list(a)), list(p), [0.0, 0.0], [0.0, 0.0])


def ramp(p0: float, v: float, ticks: int):
    """Joint 1 at constant velocity ``v`` from ``p0``: a reference consistent with itself."""
    return [((p0 + v * DT * (k + 1), 0.0), (v, 0.0), (0.0, 0.0)) for k in range(ticks)]


def test_the_oracle_refuses_a_reference_outside_the_goals_zone() -> None:
    monitor = monitor_at((0.49, 0.0), max_joint_1_angle=1.0)
    goal(monitor, 0, max_joint_1_angle=0.5, max_velocity=1.0)
    run(monitor, ramp(0.49, 0.0, 3))  # inside: fine
    with pytest.raises(SafetyViolation,
                       match=r"t=0.004 s: commanded joint_1 = 0.500100000 rad is outside the safe zone"):
        run(monitor, [((0.5001, 0.0), (0.0, 0.0), (0.0, 0.0))], first_tick=4)


def test_the_oracle_widens_the_zone_only_to_where_the_motion_started() -> None:
    monitor = monitor_at((2.0, 0.0))
    goal(monitor, 0, max_joint_1_angle=1.0)  # the arm starts outside the new zone
    run(monitor, [((2.0, 0.0), (0.0, 0.0), (0.0, 0.0))])  # where it is: allowed
    with pytest.raises(SafetyViolation, match="outside the safe zone"):
        run(monitor, [((2.0 + 1e-6, 0.0), (0.0, 0.0), (0.0, 0.0))], first_tick=2)  # further out: not


def test_the_oracle_refuses_speed_and_jerk_above_the_limits_in_force() -> None:
    monitor = monitor_at(max_velocity=0.5)
    with pytest.raises(SafetyViolation, match="joint_1 velocity 0.6 exceeds the limit in force 0.5"):
        run(monitor, [((0.0, 0.0), (0.6, 0.0), (0.0, 0.0))])
    # Samples that claim rest, but positions that jump: the finite differences catch it.
    monitor = monitor_at(max_velocity=0.5)
    with pytest.raises(SafetyViolation, match="joint_1 mean velocity"):
        run(monitor, [((0.001, 0.0), (0.0, 0.0), (0.0, 0.0))])
    monitor = monitor_at(max_jerk=10.0)
    smooth = [((0.5 * 1.0 * (k * DT) ** 2, 0.0), (0.0, 0.0), (0.0, 0.0)) for k in range(1, 4)]  # a = 1, no jerk
    run(monitor, smooth)
    with pytest.raises(SafetyViolation, match="joint_1 mean jerk"):
        run(monitor, [((0.5 * (4 * DT) ** 2 + 5e-8, 0.0), (0.0, 0.0), (0.0, 0.0))], first_tick=4)


def test_the_oracle_keeps_the_old_limits_while_a_lowered_limit_cannot_admit_the_state() -> None:
    monitor = monitor_at(max_velocity=1.0)
    run(monitor, ramp(0.0, 1.0, 5))  # cruising at 1 rad/s
    goal(monitor, 5, max_velocity=0.5)  # lowered under the moving arm: not admitted
    assert monitor.limits[0] == (1.0, 1.0)
    run(monitor, ramp(0.005, 1.0, 5), first_tick=6)  # still at 1 rad/s while it brakes: allowed
    goal(monitor, 10, max_velocity=0.5)
    assert monitor.limits[0] == (1.0, 1.0)
    monitor = monitor_at(max_velocity=1.0)
    run(monitor, ramp(0.0, 0.2, 5))
    goal(monitor, 5, max_velocity=0.5)  # 0.2 rad/s is admitted: the new limits apply at once
    assert monitor.limits[0] == (0.5, 0.5)
    with pytest.raises(SafetyViolation, match="velocity 0.6 exceeds the limit in force 0.5"):
        run(monitor, [((0.0012, 0.0), (0.6, 0.0), (0.0, 0.0))], first_tick=6)


def test_the_oracle_scales_a_goals_limits_by_its_speed() -> None:
    monitor = monitor_at()
    goal(monitor, 0, speed=0.5, max_velocity=1.0)
    assert monitor.limits[0] == (0.5, 0.5)
    goal(monitor, 0, speed=1e-4, max_velocity=1.0)
    assert monitor.limits[0] == (1e-3, 1e-3)  # never below the documented floor


def test_a_brake_keeps_the_limits_and_zone_in_force() -> None:
    monitor = monitor_at()
    goal(monitor, 0, max_joint_1_angle=1.0, max_velocity=0.8)
    before = (monitor.limits, monitor.zone)
    monitor.on_event(PlanStarted(3, Cause.BRAKE, PlanKind.BRAKE, 1, None, 1.0, (0.0, 0.0), *TOLD, "canceled"))
    assert (monitor.limits, monitor.zone) == before


def test_the_oracle_refuses_a_goal_whose_call_it_never_saw() -> None:
    monitor = monitor_at()
    with pytest.raises(SafetyViolation, match="goal #7 started, but its start_move call was never seen"):
        monitor.on_event(PlanStarted(0, Cause.GOAL, PlanKind.MOVE, 7, params(), 1.0, (0.0, 0.0), *TOLD))


@pytest.mark.anyio
async def test_the_monitor_fails_the_arm_at_the_violating_tick() -> None:
    """A monitor whose zone is narrower than the arm's (a deliberately wrong oracle) must stop the
    arm with a SafetyViolation at the first tick it is broken, ending the open_arm block."""

    class Narrow(SafetyMonitor):
        def on_event(self, event) -> None:
            super().on_event(event)
            self._zone = ((0.0, 0.0), (0.2, 0.2))

    with pytest.raises(SafetyViolation, match=r"t=0\.\d+ s: commanded joint_1 = 0.200\d+ rad is outside"):
        async with sim_arm(monitor=False) as arm:
            arm.add_observer(Narrow(arm.dt, arm.joint_names))
            await arm.safe_move(1.0, 1.0)
