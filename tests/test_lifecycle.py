"""The goal life cycle as ROS 2 defines it, cancel semantics, and sim-time cancel scopes."""

from __future__ import annotations

import math
from itertools import pairwise

import anyio
import pytest

from arm_async import GoalRejected, GoalStatus, SimulationError, open_arm
from arm_async.events import Cause, GoalChanged
from arm_async.goals import TRANSITIONS
from arm_async.testing import sim_arm

pytestmark = pytest.mark.anyio

A, E, C = GoalStatus.ACCEPTED, GoalStatus.EXECUTING, GoalStatus.CANCELING
S, X, AB, P = GoalStatus.SUCCEEDED, GoalStatus.CANCELED, GoalStatus.ABORTED, GoalStatus.PREEMPTED

#: rcl's goal state machine, written out from the ROS 2 design, plus our PREEMPTED.
ROS2 = {(A, E), (A, C), (E, C), (E, S), (E, AB), (C, S), (C, AB), (C, X), (E, P), (C, P)}


def test_the_transition_table_is_ros2s() -> None:
    assert {(a, b) for a, bs in TRANSITIONS.items() for b in bs} == ROS2


class Statuses:
    """An observer recording each goal's statuses as the stepping task announces them."""

    def __init__(self) -> None:
        self.seen: dict[int, list[GoalStatus]] = {}

    def on_attach(self, tick, reference, params) -> None:
        pass

    def on_event(self, event) -> None:
        if isinstance(event, GoalChanged):
            self.seen.setdefault(event.goal_id, [A]).append(event.status)

    def on_tick(self, *args) -> None:
        pass

    def assert_valid(self) -> None:
        for goal, statuses in self.seen.items():
            for a, b in pairwise(statuses):
                assert (a, b) in ROS2, f"goal #{goal}: {a.name} -> {b.name} is not a ROS 2 transition"


async def test_every_status_change_is_a_ros2_transition() -> None:
    async with sim_arm() as arm:
        statuses = Statuses()
        arm.add_observer(statuses)
        done = await arm.start_move(0.5, 0.5)  # succeeds
        assert (await done.wait()).succeeded
        canceled = await arm.start_move(2.0, 2.0)
        await arm.sleep(0.3)
        canceled.cancel()
        await canceled.wait()
        preempted = await arm.start_move(3.0, 3.0)
        await arm.sleep(0.3)
        await arm.start_move(0.0, 0.0)
        arm.command(0.2, 0.2)  # preempts the last goal
        await arm.sleep(0.5)
        pending = await arm.start_move(1.0, 1.0)
    assert statuses.seen[done.id] == [A, E, S]
    assert statuses.seen[canceled.id] == [A, E, C, X]  # announced when the brake starts
    assert statuses.seen[preempted.id] == [A, E, P]
    assert statuses.seen[pending.id] == [A, E, C, X]  # closing the arm cancels it
    statuses.assert_valid()


async def test_cancel_says_whether_it_requested_and_turns_canceling_at_once() -> None:
    async with sim_arm() as arm:
        handle = await arm.start_move(2.0, 2.0)
        assert handle.status is E
        await arm.sleep(0.5)
        tick = round(arm.time / arm.dt)
        assert handle.cancel() is True and handle.status is C
        assert handle.cancel() is False and handle.status is C
        result = await handle.wait()
        assert result.status is X and handle.cancel() is False
        brake = next(e for e in arm.monitor.plans if e.cause is Cause.BRAKE)
        assert brake.tick == tick and brake.goal_id == handle.id


async def test_a_canceled_goal_that_is_then_preempted_ends_canceled() -> None:
    async with sim_arm() as arm:
        goal = await arm.start_move(3.0, 3.0)
        await arm.sleep(0.8)
        goal.cancel()
        second = await arm.start_move(0.0, 0.0)  # before the brake ends
        result = await goal.wait()
        assert result.status is X and result.message == f"canceled; preempted by goal #{second.id} before it stopped"
        command = await arm.start_move(3.0, 3.0)
        await arm.sleep(0.5)
        command.cancel()
        arm.command(1.0, 1.0)
        assert (await command.wait()).status is X


async def test_a_goal_whose_plan_fails_is_rejected_not_accepted() -> None:
    async with sim_arm(params={"max_joint_1_angle": 1000.0, "max_velocity": 0.1}) as arm:
        running = await arm.start_move(0.5, 0.5)
        arm.params["max_velocity"] = 0.01
        with pytest.raises(GoalRejected, match=r"cannot be planned: .*limited to 3600 s"):
            await arm.start_move(999.0, 0.0)  # 999 rad at 0.01 rad/s
        assert running.status is E  # undisturbed
        assert (await running.wait()).succeeded


async def test_feedback_progress_stays_put_while_canceling() -> None:
    async with sim_arm() as arm:
        handle = await arm.start_move(3.0, 3.0)
        feedback = handle.feedback(queue_size=1000)
        await arm.sleep(1.0)
        handle.cancel()
        await handle.wait()
        items = [fb async for fb in feedback]
        canceling = [fb for fb in items if fb.status is C]
        executing = [fb for fb in items if fb.status is E]
        assert canceling and executing
        assert {fb.progress for fb in canceling} == {canceling[0].progress}
        assert executing[-1].progress <= canceling[0].progress < 0.5  # a third of the way, not 1.0
        assert canceling[-1].time_remaining == 0.0 and canceling[0].time_remaining > 0.3  # the brake's


# -- sim-time cancel scopes ---------------------------------------------------------------------


@pytest.mark.parametrize("realtime", [False, True])
async def test_move_on_after_cancels_at_the_sim_deadline_and_the_arm_brakes(realtime: bool) -> None:
    async with open_arm(camera=False, realtime=realtime) as arm:
        start = arm.time
        with arm.move_on_after(0.3) as scope:
            await arm.safe_move(3.0, 3.0)
        assert scope.cancel_called and scope.cancelled_caught and scope.deadline == pytest.approx(start + 0.3)
        assert arm.time == pytest.approx(start + 0.3, abs=0.0051 if realtime else 1e-9)
        await arm.sleep(1.0)
        assert arm.joint_state.velocity == pytest.approx((0.0, 0.0), abs=0.01)
        assert arm.joint_state.position[0] < 0.5  # braked, did not go on to 3


async def test_fail_after_raises_timeout_error_and_move_on_at_past_deadline_cancels_at_once() -> None:
    async with sim_arm() as arm:
        with pytest.raises(TimeoutError, match="sim-time deadline"), arm.fail_after(0.2):
            await arm.sleep(5.0)
        assert arm.time == pytest.approx(0.2)
        with arm.fail_after(1.0):  # not reached: nothing raised
            await arm.sleep(0.5)
        with arm.move_on_at(0.1) as past:
            await arm.sleep(1.0)
        assert past.cancelled_caught and arm.time == pytest.approx(0.7)
        with arm.move_on_after(0.5) as scope:
            scope.cancel()  # cancelled by hand, not by the deadline
            await arm.sleep(1.0)
        assert scope.cancelled_caught
        with pytest.raises(ValueError, match="seconds must be finite"):
            arm.move_on_after(math.nan)
        assert arm._core.clock.waiting == 0  # disarmed deadlines left nothing behind


async def test_a_cancelled_sleep_leaves_nothing_in_the_clock() -> None:
    async with sim_arm() as arm:
        for _ in range(100):
            with anyio.move_on_after(0):  # cancelled at once
                await arm.sleep(10.0)
        with arm.move_on_after(0.1):
            await arm.sleep(10.0)
        assert arm._core.clock.waiting == 0
        await arm.sleep(0.5)


# -- faults -------------------------------------------------------------------------------------


async def test_a_diverged_arm_runs_no_queued_call_and_starts_no_queued_goal(monkeypatch, tmp_path) -> None:
    monkeypatch.chdir(tmp_path)  # MuJoCo logs its divergence warning to ./MUJOCO_LOG.TXT
    ran = []
    async with sim_arm(monitor=False) as arm:
        await arm.call_in_sim(lambda m, d: d.qvel.__setitem__(0, math.nan))
        results = []

        async def later_call() -> None:
            try:
                await arm.call_in_sim(lambda m, d: ran.append(True))
            except SimulationError as exc:
                results.append(exc)

        async with anyio.create_task_group() as tg:
            tg.start_soon(later_call)
        assert not ran and results and isinstance(results[0], SimulationError)
        with pytest.raises(SimulationError):
            await arm.start_move(1.0, 1.0)


async def test_when_the_block_and_the_stepping_task_both_fail_both_are_raised() -> None:
    class Exploding:
        def on_attach(self, *a) -> None:
            pass

        def on_event(self, event) -> None:
            pass

        def on_tick(self, tick, *a) -> None:
            if tick == 50:
                raise RuntimeError("observer failed")

    with pytest.raises(BaseExceptionGroup) as info:
        async with open_arm(camera=False) as arm:
            arm.add_observer(Exploding())
            arm.command(1.0, 1.0)
            await arm.sleep(0.02)
            raise KeyError("the block failed first")  # then braking to close runs into tick 50
    kinds = {type(e) for e in info.value.exceptions}
    assert kinds == {KeyError, RuntimeError}


async def test_an_error_that_only_follows_the_crash_rides_as_context() -> None:
    class Exploding:
        def on_attach(self, *a) -> None:
            pass

        def on_event(self, event) -> None:
            pass

        def on_tick(self, tick, *a) -> None:
            raise RuntimeError("observer failed")

    with pytest.raises(RuntimeError, match="observer failed") as info:
        async with open_arm(camera=False) as arm:
            arm.add_observer(Exploding())
            await arm.safe_move(1.0, 1.0)  # the goal is aborted when the stepping task dies
    assert info.value.__context__ is not None
