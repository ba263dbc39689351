"""The safe_move action: the lesson's story, every status, cancel, preemption, parameters."""

from __future__ import annotations

import logging
import math

import anyio
import numpy as np
import pytest

from arm_async import (
    GoalRejected,
    GoalStatus,
    MoveCanceled,
    MovePreempted,
    ParameterError,
)
from arm_async.events import Cause
from arm_async.scene import scenes_folder
from arm_async.testing import sim_arm

pytestmark = pytest.mark.anyio


async def test_the_lessons_story(caplog: pytest.LogCaptureFixture) -> None:
    caplog.set_level(logging.INFO, logger="arm_async")
    async with sim_arm(params={"max_joint_2_angle": 1.0}) as arm:
        result = await arm.safe_move(1.57, 1.57)
        assert result.status is GoalStatus.SUCCEEDED
        assert result.target == (1.57, 1.0) and result.clamped == (False, True)
        assert result.position == pytest.approx((1.57, 1.0), abs=0.01)
        messages = [r.getMessage() for r in caplog.records if r.name == "arm_async.arm_mover"]
        assert "GoToPositionRequest Received - j1:1.57, j2:1.57" in messages
        assert "j2 is out of bounds, valid range (0,1), clamping to: 1" in messages
        warning = next(r for r in caplog.records if "out of bounds" in r.getMessage())
        assert warning.levelno == logging.WARNING and warning.sim_time == pytest.approx(0.0)

        arm.params["max_joint_2_angle"] = 1.57  # rosparam set /arm_mover/max_joint_2_angle 1.57
        result = await arm.safe_move(1.57, 1.57)
        assert result.position == pytest.approx((1.57, 1.57), abs=0.01)
        assert result.clamped == (False, False)
        assert arm.monitor.max_tracking_error <= 0.01


async def test_time_elapsed_is_close_to_the_optimal_duration() -> None:
    async with sim_arm() as arm:
        for target in ((1.57, 1.57), (0.2, 3.0), (3.0, 0.1)):
            result = await arm.safe_move(*target)
            assert result.planned_duration > 0.5
            assert result.planned_duration <= result.time_elapsed <= 1.05 * result.planned_duration
            assert result.message == "reached the target"
            assert all(abs(a - b) <= arm.params["goal_tolerance"] for a, b in zip(result.position, target, strict=True))


async def test_feedback_runs_until_the_goal_ends() -> None:
    async with sim_arm() as arm:
        handle = await arm.start_move(1.0, 0.5)
        assert handle.status is GoalStatus.EXECUTING
        feedback = [fb async for fb in handle.feedback(queue_size=1000)]
        result = await handle.wait()
        assert result.status is GoalStatus.SUCCEEDED and handle.done and handle.result is result
        assert len(feedback) >= 0.9 * result.planned_duration / 0.02
        progress = [fb.progress for fb in feedback]
        assert progress == sorted(progress) and 0 <= progress[0] and progress[-1] == pytest.approx(1.0)
        assert all(fb.tracking_error <= 0.01 for fb in feedback)
        assert feedback[-1].time_remaining == 0.0
        assert all(fb.status is GoalStatus.EXECUTING for fb in feedback)


async def test_cancel_from_another_task_brakes_at_the_next_tick() -> None:
    async with sim_arm() as arm:
        handle = await arm.start_move(3.0, 3.0)
        canceled_at: list[int] = []

        async def canceller() -> None:
            await arm.sleep(1.0)
            canceled_at.append(round(arm.time / arm.dt))
            assert handle.cancel() is True
            assert handle.status is GoalStatus.CANCELING  # at once, not at the next tick
            assert handle.cancel() is False  # already requested

        async with anyio.create_task_group() as tg:
            tg.start_soon(canceller)
            statuses = {fb.status async for fb in handle.feedback()}
        result = await handle.wait()
        assert GoalStatus.CANCELING in statuses
        assert result.status is GoalStatus.CANCELED and "braked to a stop" in result.message
        brake = next(e for e in arm.monitor.plans if e.cause is Cause.BRAKE)
        assert brake.tick == canceled_at[0]  # planned at that boundary: its first setpoint is the next tick's
        commanded = np.array(arm.monitor.commanded)
        k = int(np.flatnonzero(np.isclose(commanded[:, 0], (brake.tick + 1) * arm.dt))[0])
        speeds = np.abs(commanded[k - 1 :, 3:5]).max(axis=1)
        assert speeds[1] < speeds[0]  # the commanded speed falls from the very next tick on
        assert arm.joint_state.velocity == pytest.approx((0.0, 0.0), abs=0.02)
        assert result.position[0] < 3.0 - 0.5  # stopped short of the target
        assert handle.cancel() is False  # harmless after the end
        assert handle.result is result


async def test_safe_move_raises_a_typed_error_carrying_the_result() -> None:
    async with sim_arm() as arm:
        async def cancel_soon(handle_box: list) -> None:
            await arm.sleep(0.3)
            handle_box[0].cancel()

        handle = await arm.start_move(2.0, 2.0)
        box = [handle]
        async with anyio.create_task_group() as tg:
            tg.start_soon(cancel_soon, box)
            result = await handle.wait()  # never raises for an outcome
        assert result.status is GoalStatus.CANCELED

        async def preempt() -> None:
            await arm.sleep(0.3)
            await arm.start_move(0.5, 0.5)

        async with anyio.create_task_group() as tg:
            tg.start_soon(preempt)
            with pytest.raises(MovePreempted) as info:
                await arm.safe_move(3.0, 3.0)
        assert info.value.result.status is GoalStatus.PREEMPTED
        assert "preempted by goal #" in info.value.result.message

        async def close_soon() -> None:
            await arm.sleep(0.3)
            await arm.aclose()  # closing the arm cancels the goal and brakes

        async with anyio.create_task_group() as tg:
            tg.start_soon(close_soon)
            with pytest.raises(MoveCanceled) as canceled:
                await arm.safe_move(0.0, 0.0)
        assert canceled.value.result.status is GoalStatus.CANCELED


async def test_preemption_is_continuous_and_ends_the_old_goal_when_the_new_starts() -> None:
    async with sim_arm() as arm:
        first = await arm.start_move(3.0, 0.2)
        await arm.sleep(0.8)  # at full speed now
        second = await arm.start_move(0.5, 2.0)
        assert first.done  # ended at the tick the new goal started
        old = first.result
        assert old.status is GoalStatus.PREEMPTED and old.message == f"preempted by goal #{second.id}"
        assert old.time_elapsed == pytest.approx(0.8)
        await arm.sleep(0.01)
        commanded = np.array(arm.monitor.commanded)
        k = int(np.flatnonzero(np.isclose(commanded[:, 0], 0.8))[0])
        before, after = commanded[k, 3:5], commanded[k + 1, 3:5]  # velocity at the switch
        assert np.abs(after - before).max() <= 2.0 * arm.dt + 1e-9  # no jump: within a_max * dt
        assert before[0] == pytest.approx(1.0, abs=1e-6)  # it was at full speed
        result = await second.wait()
        assert result.status is GoalStatus.SUCCEEDED
        # The monitor checked every tick for jumps in position, velocity and acceleration.
        assert arm.monitor.ticks > 1000


async def test_a_command_preempts_a_goal() -> None:
    async with sim_arm() as arm:
        handle = await arm.start_move(3.0, 3.0)
        await arm.sleep(0.5)
        arm.command(0.0, 0.0)
        result = await handle.wait()
        assert result.status is GoalStatus.PREEMPTED and "joint command" in result.message
        await arm.sleep(3.0)
        assert arm.joint_state.position == pytest.approx((0.0, 0.0), abs=0.002)


async def test_two_racing_goals_the_later_wins() -> None:
    async with sim_arm() as arm:
        results = {}

        async def go(name: str, target: tuple[float, float]) -> None:
            handle = await arm.start_move(*target)
            results[name] = await handle.wait()

        async with anyio.create_task_group() as tg:
            tg.start_soon(go, "a", (1.0, 1.0))
            tg.start_soon(go, "b", (2.0, 2.0))
        statuses = sorted(r.status.name for r in results.values())
        assert statuses == ["PREEMPTED", "SUCCEEDED"]
        loser = next(r for r in results.values() if r.status is GoalStatus.PREEMPTED)
        # Preempted at the first tick boundary after the other arrived (trio may run one batch
        # between the two tasks' first steps): it barely moved.
        assert loser.time_elapsed <= 0.02 + 1e-9


async def test_cancelling_the_awaiting_task_cancels_the_goal_and_propagates() -> None:
    async with sim_arm() as arm:
        finished = []

        async def mover() -> None:
            await arm.safe_move(3.0, 3.0)
            finished.append(True)  # never reached

        async with anyio.create_task_group() as tg:
            tg.start_soon(mover)
            await arm.sleep(0.8)
            tg.cancel_scope.cancel()
        assert not finished
        await arm.sleep(1.5)
        assert arm.joint_state.velocity == pytest.approx((0.0, 0.0), abs=0.01)
        assert arm.joint_state.position[0] < 2.0  # braked, did not carry on to the target

        start = arm.time
        with pytest.raises(TimeoutError), arm.fail_after(1.0):  # a sim-time timeout around a slow move
            await arm.safe_move(0.0, 0.0, speed=0.01)
        assert arm.time == pytest.approx(start + 1.0)  # exactly at the deadline
        await arm.sleep(2.0)
        assert arm.joint_state.velocity == pytest.approx((0.0, 0.0), abs=0.01)


BAD = [math.nan, math.inf, -math.inf, 1e300, "1.0", None, True, [1.0], object()]


@pytest.mark.parametrize("bad", BAD, ids=repr)
async def test_rejected_inputs_leave_the_running_goal_untouched(bad) -> None:
    async with sim_arm() as arm:
        handle = await arm.start_move(1.5, 1.5)
        planned = handle.planned_duration
        params = dict(arm.params)
        if isinstance(bad, list):  # a one-value sequence: the wrong number of joint angles
            with pytest.raises(GoalRejected, match="takes 2 joint angles"):
                await arm.safe_move(bad)
        with pytest.raises(GoalRejected, match="joint_1 must be"):
            await arm.safe_move(bad, 0.0)
        with pytest.raises(GoalRejected, match="joint_2 must be"):
            await arm.start_move(0.0, bad)
        with pytest.raises(GoalRejected, match=r"speed must be (a number|finite and) in \(0, 1\]"):
            await arm.start_move(0.0, 0.0, speed=bad if not isinstance(bad, float) or math.isfinite(bad) else 0.0)
        assert handle.status is GoalStatus.EXECUTING
        result = await handle.wait()
        assert result.status is GoalStatus.SUCCEEDED and result.planned_duration == planned
        assert dict(arm.params) == params


async def test_clamp_false_rejects_an_out_of_zone_target() -> None:
    async with sim_arm(params={"max_joint_1_angle": 1.57}) as arm:
        with pytest.raises(GoalRejected, match=r"joint_1 target 2 rad is outside the safe zone \[0, 1.57\]"):
            await arm.start_move(2.0, 0.5, clamp=False)
        result = await arm.safe_move(1.0, 0.5, clamp=False)
        assert result.succeeded


async def test_speed_scales_the_limits_for_one_goal() -> None:
    async with sim_arm() as arm:
        full = await arm.safe_move(1.0, 1.0)
        slow = await arm.safe_move(0.0, 0.0, speed=0.25)
        assert slow.planned_duration > 2.5 * full.planned_duration


def obstacle_scene(tmp_path) -> str:
    """simple_arm with a wall that starts far away (a mocap body): Safety rule 8 plans around the
    scene as it starts, so the wall stepping into the path afterwards (``wall_in_the_way``) is an
    obstruction only tracking can find."""
    robot = scenes_folder() / "simple_arm" / "simple_arm.xml"
    path = tmp_path / "obstacle.xml"
    path.write_text(f"""<mujoco>
  <include file="{robot}"/>
  <worldbody>
    <body name="wall" mocap="true" pos="5 5 1.1">
      <geom name="wall" type="box" size="0.05 0.05 0.4" rgba="1 0 0 1"/>
    </body>
  </worldbody>
</mujoco>""")
    return str(path)


async def wall_in_the_way(arm) -> None:
    """Move the wall into the path of the goal to (1.5, 1.57) from (0, 1.57)."""
    await arm.call_in_sim(lambda m, d: d.mocap_pos.__setitem__(0, (0.35, 0.55, 1.1)))


async def test_an_obstructed_arm_aborts_with_the_path_tolerance_reason(tmp_path) -> None:
    async with sim_arm(scene=obstacle_scene(tmp_path), start=(0.0, 1.57)) as arm:
        handle = await arm.start_move(1.5, 1.57)
        await wall_in_the_way(arm)
        result = await handle.wait()
        assert result.status is GoalStatus.ABORTED
        assert "exceeds path_tolerance 0.1 rad: the arm is obstructed" in result.message
        assert result.time_elapsed < result.planned_duration


async def test_a_goal_not_reached_in_time_aborts(tmp_path) -> None:
    params = {"path_tolerance": 10.0, "goal_time_tolerance": 0.5}
    async with sim_arm(scene=obstacle_scene(tmp_path), start=(0.0, 1.57), params=params) as arm:
        handle = await arm.start_move(1.5, 1.57)
        await wall_in_the_way(arm)
        result = await handle.wait()
        assert result.status is GoalStatus.ABORTED
        assert "0.5 s after the planned end" in result.message
        assert result.time_elapsed == pytest.approx(result.planned_duration + 0.5, abs=0.05)


async def test_leaving_open_arm_cancels_goals_and_brakes() -> None:
    async with sim_arm() as arm:
        handle = await arm.start_move(3.0, 3.0)
        await arm.sleep(0.7)
    result = handle.result
    assert result is not None and result.status is GoalStatus.CANCELED
    assert arm.joint_state.velocity == pytest.approx((0.0, 0.0), abs=0.02)


async def test_parameters_apply_to_the_next_goal_not_the_running_one() -> None:
    async with sim_arm() as arm:
        handle = await arm.start_move(3.0, 3.0)
        arm.params.update(max_joint_1_angle=1.0, max_joint_2_angle=1.0)
        result = await handle.wait()
        assert result.target == (3.0, 3.0) and result.succeeded
        nxt = await arm.safe_move(3.0, 3.0)
        assert nxt.target == (1.0, 1.0)


async def test_a_tighter_zone_while_moving_fast_is_refused_not_overshot() -> None:
    async with sim_arm() as arm:
        running = await arm.start_move(3.0, 0.0)
        await arm.sleep(1.3)  # about 1 rad, at full speed toward 3
        arm.params["max_joint_1_angle"] = arm.joint_state.position[0] + 0.05
        with pytest.raises(GoalRejected, match="too fast toward a bound"):
            await arm.start_move(0.5, 0.0)
        assert running.status is GoalStatus.EXECUTING  # the refused goal disturbed nothing
        assert (await running.wait()).succeeded


def test_params_validation_is_atomic_and_names_the_range() -> None:
    from arm_async import Params

    p = Params()
    assert p["max_joint_1_angle"] == pytest.approx(2 * math.pi) and p["min_joint_2_angle"] == 0.0
    with pytest.raises(ParameterError, match="unknown parameter 'max_joint_3_angle'; valid names: min_joint_1_angle"):
        p["max_joint_3_angle"] = 1.0
    with pytest.raises(ParameterError, match=r"max_velocity must be finite and in \[0.01, 1\] rad/s"):
        p["max_velocity"] = -1.0
    for bad in (math.nan, math.inf, "1.0", None, True):
        with pytest.raises(ParameterError, match="max_joint_2_angle"):
            p["max_joint_2_angle"] = bad
    with pytest.raises(ParameterError, match=r"min_joint_1_angle \(2\) must be <= max_joint_1_angle \(1\)"):
        p.update(min_joint_1_angle=2.0, max_joint_1_angle=1.0)
    before = dict(p)
    with pytest.raises(ParameterError):
        p.update(max_joint_1_angle=1.0, max_jerk=0.0)  # one bad value: nothing changes
    assert dict(p) == before
    p.update(min_joint_1_angle=-1.0, max_joint_1_angle=1.0)
    assert (p["min_joint_1_angle"], p["max_joint_1_angle"]) == (-1.0, 1.0)
    with pytest.raises(ParameterError, match="cannot be deleted"):
        del p["max_velocity"]
    p.reset()
    assert dict(p) == dict(Params())


async def test_a_goals_parameter_snapshot_cannot_be_written_through() -> None:
    async with sim_arm() as arm:
        handle = await arm.start_move(0.5, 0.5)
        with pytest.raises(TypeError):
            handle.params.values["max_joint_1_angle"] = 500.0  # type: ignore[index]
        with pytest.raises(TypeError):
            arm.params.snapshot().values["max_joint_1_angle"] = 500.0  # type: ignore[index]
        assert (await handle.wait()).succeeded
        import copy
        import pickle

        for kept in (pickle.loads(pickle.dumps(handle.params)), copy.deepcopy(handle.params)):
            assert kept == handle.params  # an observer may keep or log a snapshot ...
            with pytest.raises(TypeError):
                kept.values["max_joint_1_angle"] = 500.0  # type: ignore[index]  # ... still read-only
        # The zone of the next goal is still the one the parameters say (the lesson's 2 pi).
        nxt = await arm.safe_move(400.0, 0.0)
        assert nxt.target == (pytest.approx(2 * math.pi), 0.0)


def test_params_load_from_toml(tmp_path) -> None:
    from arm_async import Params

    f = tmp_path / "arm.toml"
    f.write_text("[arm_mover]\nmin_joint_1_angle = 0\nmax_joint_1_angle = 1.57\nmax_joint_2_angle = 1.57\n")
    p = Params()
    p.load(f)
    assert p["max_joint_2_angle"] == 1.57
    f.write_text("[arm_mover]\nmax_joint_2_angle = 'high'\n")
    with pytest.raises(ParameterError, match=r"arm.toml: max_joint_2_angle must be a number"):
        p.load(f)
    assert p["max_joint_2_angle"] == 1.57


async def test_a_mapping_that_names_no_joint_is_refused_nothing_to_move() -> None:
    async with sim_arm() as arm:
        handle = await arm.start_move(1.0, 1.0)
        with pytest.raises(GoalRejected, match="names no joint, so there is nothing to move"):
            await arm.safe_move({})
        assert handle.status is GoalStatus.EXECUTING  # the running goal is undisturbed
        assert (await handle.wait()).status is GoalStatus.SUCCEEDED
