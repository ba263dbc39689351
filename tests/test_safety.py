"""Safety regressions: brakes within the envelope, commands that cannot kill the arm.

Each test here failed on the code before the envelope existed (the defects of the issue "Safety
that is proven, not assumed"). Every arm carries the independent ``SafetyMonitor``; the tests also
recompute what they assert from the recorded motion, never from the core's own fields.
"""

from __future__ import annotations

import numpy as np
import pytest
from window_helpers import params_inside_the_window

from arm_async import GoalRejected, GoalStatus, InvalidCommand, PlanningError
from arm_async.events import Cause
from arm_async.testing import SafetyViolation, sim_arm

pytestmark = pytest.mark.anyio


def commanded(arm) -> np.ndarray:
    """Every tick's commanded (t, p1, p2, v1, v2, a1, a2), from the monitor's record."""
    return np.array(arm.monitor.commanded)


async def cruise_then_lower_the_limits(arm, a: float, j: float) -> None:
    """Cruise toward (3, 0) at 1 rad/s, then lower the limits and the zone under the moving arm and
    send a goal inside the new zone (the issue's scenario)."""
    await arm.start_move(3.0, 0.0)
    await arm.sleep(2.0)  # joint_1 near 1.65 rad, at 1 rad/s
    arm.params.update(max_velocity=0.5, max_acceleration=a, max_jerk=j, max_joint_1_angle=2.2)


@pytest.mark.parametrize("a,j", [(0.5, 10.0), (0.05, 0.05)])
async def test_a_cancel_after_lowering_the_limits_brakes_inside_the_zone(a: float, j: float) -> None:
    async with sim_arm() as arm:
        await cruise_then_lower_the_limits(arm, a, j)
        handle = await arm.start_move(2.1, 0.0)
        await arm.sleep(0.1)
        assert handle.cancel()
        result = await handle.wait()
        await arm.sleep(1.0)
        assert result.status is GoalStatus.CANCELED
        ref = commanded(arm)
        assert ref[:, 1].max() <= 2.2 + 1e-9  # never past the zone the motion was allowed
        assert np.abs(ref[:, 3]).max() <= 1.0 + 1e-9  # never faster than the old limit
        assert abs(arm.joint_state.velocity[0]) <= 0.01


async def test_leaving_open_arm_after_lowering_the_limits_brakes_inside_the_zone() -> None:
    async with sim_arm() as arm:
        await cruise_then_lower_the_limits(arm, 0.05, 0.05)
        await arm.start_move(2.1, 0.0)
        await arm.sleep(0.1)
    ref = commanded(arm)
    assert ref[:, 1].max() <= 2.2 + 1e-9
    assert abs(ref[-1, 3]) == 0.0 and arm.joint_state.velocity[0] == pytest.approx(0.0, abs=0.01)


async def test_an_abort_after_lowering_the_limits_brakes_inside_the_zone() -> None:
    async with sim_arm() as arm:
        await cruise_then_lower_the_limits(arm, 0.05, 0.05)
        arm.params["path_tolerance"] = 0.01
        handle = await arm.start_move(2.1, 0.0)

        def hold_back(model, data, torque: float = -40.0) -> None:  # more than the 30 N·m servo
            data.qfrc_applied[0] = torque

        await arm.call_in_sim(hold_back)
        result = await handle.wait()
        await arm.call_in_sim(lambda m, d: hold_back(m, d, 0.0))
        await arm.sleep(2.0)
        assert result.status is GoalStatus.ABORTED and "path_tolerance" in result.message
        assert commanded(arm)[:, 1].max() <= 2.2 + 1e-9


async def test_commands_at_the_bound_never_end_the_arm() -> None:
    async with sim_arm(start=(999.5, 0.0)) as arm:
        arm.command(999.99, 0.0)
        await arm.sleep(0.1)
        arm.command(1000.0, 0.0)  # the stream would aim past +1000
        await arm.sleep(0.1)
        arm.command(1000.0, 0.0)
        await arm.sleep(2.0)
        assert arm.statistics().command_errors == 0
        # A fast stream straight at the bound stops at it instead of passing through.
        for k in range(20):
            arm.command(999.4 + 0.03 * k, 0.0)
            await arm.sleep(0.1)
        await arm.sleep(3.0)
        ref = commanded(arm)
        assert ref[:, 1].max() <= 1000.0
        assert arm.joint_state.position[0] == pytest.approx(999.97, abs=1e-3)
        arm.params.update(min_joint_1_angle=990.0, max_joint_1_angle=1000.0)
        assert (await arm.safe_move(999.0, 0.0)).succeeded  # the arm is alive and controllable


async def test_a_sparse_stream_near_the_bound_counts_the_coast_in_its_run_out() -> None:
    """Samples 0.5 s apart at 0.5 rad/s, ending 0.5 rad short of +1000: between two samples a pass
    coasts on until the stream counts as stopped (1.5 periods), then brakes. The follower must count
    that coast when it decides whether a sample is too close to the bound to pass through; a
    run-out without it passes through 999.5 rad and is clipped at +1000, braking far beyond the
    limits (the sim_arm monitor fails the arm)."""
    async with sim_arm(start=(996.5, 0.0)) as arm:
        for k in range(1, 13):  # 996.75 ... 999.5
            arm.command(996.5 + 0.25 * k, 0.0)
            await arm.sleep(0.5)
        await arm.sleep(3.0)
        assert arm.statistics().command_errors == 0
        assert commanded(arm)[:, 1].max() < 1000.0
        assert arm.joint_state.position[0] == pytest.approx(999.5, abs=1e-3)


async def test_a_command_that_cannot_be_followed_is_rejected_at_call_time_changing_nothing() -> None:
    async with sim_arm() as arm:
        arm.command(0.3, 0.3)
        await arm.sleep(0.2)
        arm.params["max_velocity"] = 0.01  # 2000 rad at 0.01 rad/s: far past the longest plan
        with pytest.raises(InvalidCommand, match="longer than the longest plan"):
            arm.command(-999.0, 0.0)
        await arm.sleep(3.0)
        assert arm.joint_state.position == pytest.approx((0.3, 0.3), abs=0.002)


async def test_a_planning_failure_on_the_command_path_brakes_and_is_raised_by_the_next_command(monkeypatch) -> None:
    from arm_async._core.envelope import Envelope

    async with sim_arm() as arm:
        arm.command(2.0, 2.0)
        await arm.sleep(1.0)  # moving
        real = Envelope.plan_command

        def failing(self, aim, velocity, limits):
            raise PlanningError("simulated ruckig failure")

        monkeypatch.setattr(Envelope, "plan_command", failing)
        arm.command(0.5, 0.5)
        await arm.sleep(1.5)
        monkeypatch.setattr(Envelope, "plan_command", real)
        assert arm.statistics().command_errors == 1
        assert arm.joint_state.velocity == pytest.approx((0.0, 0.0), abs=0.01)  # it braked
        brakes = [e for e in arm.monitor.plans if e.cause is Cause.BRAKE]
        assert brakes and brakes[-1].message == "command failed"
        with pytest.raises(InvalidCommand, match="could not be followed .*simulated ruckig failure.*braked"):
            arm.command(0.5, 0.5)
        arm.command(0.5, 0.5)  # raised once: the arm takes commands again
        await arm.sleep(3.0)
        assert arm.joint_state.position == pytest.approx((0.5, 0.5), abs=0.002)


async def test_two_commands_in_one_tick_count_as_one_sample_of_the_stream() -> None:
    async with sim_arm() as arm:
        arm.command(0.0, 0.0)
        await arm.sleep(0.1)
        arm.command(0.02, 0.0)
        arm.command(0.05, 0.0)  # same tick: replaces the sample above
        await arm.sleep(0.001)
        passes = [e for e in arm.monitor.plans if e.cause is Cause.COMMAND]
        assert passes[-1].kind.name == "PASS"  # still one stream: it passes through
        # at the stream's velocity (0.05 rad in 0.1 s), aiming one period ahead.
        assert passes[-1].target == pytest.approx((0.1, 0.0))


async def test_a_command_stream_that_ends_a_hair_off_its_target_keeps_the_jerk_limit() -> None:
    """The soak fuzzer's script (2000 examples, trio; asyncio alike): the stream of samples 0.3 s
    apart ends in a pass-through that ruckig finishes 0.86 nrad short; the monitor (attached by
    ``sim_arm``) checks every tick's jerk by finite differences of the commanded positions."""
    script = ([(0.0, 1, 0.0)] * 5 + [(1.4196483870567858, 5, 0.1)] + [(0.0, 1, 0.0)] * 4
              + [(0.9580467649499496, 5, 0.1)] + [(0.0, 1, 0.0)] * 4 + [(1e-05, 6, 0.3), (0.0, 4, 0.3)])
    async with sim_arm(camera=False, start=(0.0, 0.0)) as arm:
        for q2, samples, period in script:
            p1 = arm.joint_state.position[0]
            for k in range(samples):
                arm.command(p1 * (1 - (k + 1) / samples), q2)
                if period:
                    await arm.sleep(period)
        await arm.sleep(0.5)
        assert arm.joint_state.position == pytest.approx((0.0, 0.0), abs=1e-3)


# -- each goal's parameters are those set at its start_move call (issue 21, defect 4) -----------


async def test_a_parameter_set_inside_the_start_move_window_does_not_reach_the_goal() -> None:
    """Between the call and the tick that plans the goal, the limits are raised and the zone
    widened: the goal obeys the call's (recomputed here from the commanded positions alone)."""
    async with sim_arm(params={"max_velocity": 0.2, "max_joint_1_angle": 1.0}) as arm:
        with params_inside_the_window(arm, {"max_velocity": 1.0, "max_joint_1_angle": 6.0}):
            handle = await arm.start_move(3.0, 0.0)  # clamped to the call's zone: 1.0
        assert arm.params["max_velocity"] == 1.0 and arm.params["max_joint_1_angle"] == 6.0  # set meanwhile
        result = await handle.wait()
        assert result.succeeded and handle.target == (1.0, 0.0)
        ref = commanded(arm)
        speed = np.abs(np.diff(ref[:, 1])) / arm.dt
        assert 0.19 < speed.max() <= 0.2 * (1 + 1e-9) + 1e-9  # cruised at the call's 0.2 rad/s
        assert ref[:, 1].max() <= 1.0 + 1e-10
        assert arm.joint_state.position[0] == pytest.approx(1.0, abs=0.01)


async def test_the_monitor_catches_a_core_that_plans_with_the_live_parameters(monkeypatch) -> None:
    """The issue's mutant: the supervisor plans each goal with the parameters live when it decides
    instead of the goal's snapshot (snapshot max_velocity 0.2, planned with 1.0). A monitor that
    took the limits from the core's own events passed it; it must fail the arm."""
    from arm_async._core.supervisor import Supervisor

    real = Supervisor._decide

    def live(self, request) -> None:
        request.params = core.params.snapshot()  # the mutant: what is set now, not at the call
        real(self, request)

    monkeypatch.setattr(Supervisor, "_decide", live)
    with pytest.raises(SafetyViolation, match="exceeds the limit in force 0.2"):
        async with sim_arm(params={"max_velocity": 0.2}) as arm:
            core = arm._core
            with params_inside_the_window(arm, {"max_velocity": 1.0}):
                handle = await arm.start_move(3.0, 0.0)
            await handle.wait()


# -- the zone of a goal, widened only to where the reference started (Safety rule 3) ------------


async def test_a_goal_from_outside_its_zone_goes_toward_it_never_further_out(caplog) -> None:
    """At rest outside the new zone: the goal is accepted, its motion stays within the zone widened
    to where it started (recomputed from the commanded positions), and a cancel on the way brakes
    inside that widened zone, with no complaint from the envelope."""
    import logging

    caplog.set_level(logging.ERROR, logger="arm_async")
    async with sim_arm(start=(2.0, 0.5)) as arm:
        arm.params.update(max_joint_1_angle=1.0, max_joint_2_angle=1.0)
        handle = await arm.start_move(0.5, 0.6)
        await arm.sleep(0.8)
        assert handle.cancel()
        assert (await handle.wait()).status is GoalStatus.CANCELED
        result = await arm.safe_move(0.5, 0.6)
        assert result.succeeded
        ref = commanded(arm)
        assert ref[:, 1].max() <= 2.0 + 1e-10 and ref[:, 1].min() >= 0.0 - 1e-10  # joint_1: [0, 1] ∪ [1, 2]
        assert ref[:, 2].max() <= 1.0 + 1e-10 and ref[:, 2].min() >= 0.0 - 1e-10  # joint_2: inside [0, 1]
    assert not [r for r in caplog.records if "leaves the zone in force" in r.getMessage()]


async def test_a_goal_that_would_carry_the_arm_further_out_of_its_zone_is_rejected() -> None:
    """Moving away from the new zone (a command stream past it): stopping takes the arm further
    out than where it is, so a goal there would leave its zone widened to the start: rejected,
    and the motion before it goes on (then it is accepted once the arm is at rest)."""
    async with sim_arm() as arm:
        for k in range(30):  # a stream at about 1 rad/s toward +3
            arm.command(0.1 * k, 0.0)
            await arm.sleep(0.1)
        assert arm.joint_state.velocity[0] > 0.5
        arm.params.update(max_joint_1_angle=1.0)
        with pytest.raises(GoalRejected, match="too fast toward a bound"):
            await arm.start_move(0.5, 0.0)
        assert arm.joint_state.velocity[0] > 0.5  # the motion before it went on
        await arm.sleep(3.0)
        assert arm.joint_state.position[0] == pytest.approx(2.9, abs=1e-3)  # the stream's last sample
        result = await arm.safe_move(0.5, 0.0)
        assert result.succeeded and commanded(arm)[-1, 1] == pytest.approx(0.5, abs=1e-6)
