"""The lesson's nodes as coroutines: simple_mover and look_away."""

from __future__ import annotations

import itertools
import logging
import math

import anyio
import numpy as np
import pytest

from arm_async import CameraConfig, Frame, GoalStatus, look_away, simple_mover
from arm_async.events import Cause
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


async def test_look_away_waits_until_the_arm_has_stopped() -> None:
    """A small move that keeps the sky in view: look_away must wait until the arm is still. When
    that is is recomputed here from the measured joint states alone."""
    async with sim_arm(camera=SMALL_CAMERA) as arm:
        states = arm.joint_states(queue_size=10_000)
        arm.command(0.0, 0.05)  # a jerk-limited start: almost no motion for the first ticks
        results = await look_away(arm, max_moves=1)
        goal = next(e for e in arm.monitor.plans if e.cause is Cause.GOAL)
        log = [s for s in iter(states.receive_nowait, None) if s.stamp <= goal.tick * arm.dt]
        assert any(max(abs(v) for v in s.velocity) > 0.01 for s in log)  # it moved before the goal,
        last = log[-1]  # and when the goal came it had arrived and stopped
        assert last.position == pytest.approx((0.0, 0.05), abs=1e-3)
        assert max(abs(v) for v in last.velocity) <= 1e-3
        assert results[0].succeeded
        states.close()


async def test_look_away_ignores_an_image_that_is_not_uniform() -> None:
    async with sim_arm(camera=SMALL_CAMERA, start=(1.57, 1.57)) as arm:  # looking at the boards
        with arm.move_on_after(2.0):
            await look_away(arm, max_moves=1)
        assert not [e for e in arm.monitor.plans if e.cause is Cause.GOAL]


def test_uniform_is_the_lessons_every_byte_equals_the_first() -> None:
    grey = np.full((4, 4, 3), 178, np.uint8)
    red = np.zeros((4, 4, 3), np.uint8)
    red[..., 0] = 255
    assert Frame(0.0, 0, grey).is_uniform()
    assert not Frame(0.0, 0, red).is_uniform()  # one colour, but its bytes differ: not uniform
    almost = grey.copy()
    almost[3, 3, 2] = 180
    assert not Frame(0.0, 0, almost).is_uniform() and Frame(0.0, 0, almost).is_uniform(tolerance=2)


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


async def test_look_away_never_preempts_a_goal_it_did_not_send() -> None:
    """Issue 21, defect 2: a user goal sent at t = 0.121 s, while look_away watches the sky, was
    PREEMPTED by look_away's goal 12 ms later (a jerk-limited start has not moved yet). Any
    active goal holds look_away off; after it ends, look_away waits for a joint state that is
    still by its rule (recomputed here from the measured joint states)."""
    from arm_async.nodes import STILL_THRESHOLD, STILL_VELOCITY

    async with sim_arm(camera=SMALL_CAMERA) as arm:
        states = arm.joint_states(queue_size=10_000)
        results = []
        async with anyio.create_task_group() as tg:
            tg.start_soon(lambda: look_away(arm, on_result=results.append, max_moves=1))
            await arm.wait_until(0.121)
            mine = await arm.start_move(0.5, 0.5)
            result = await mine.wait()
            await arm.sleep(5.0)
            tg.cancel_scope.cancel()
        assert result.status is GoalStatus.SUCCEEDED, result
        ended = mine.accepted_at + result.time_elapsed
        theirs = [e for e in arm.monitor.plans if e.cause is Cause.GOAL and e.goal_id != mine.id]
        assert results and theirs  # look_away did move, later
        sent = theirs[0].tick * arm.dt
        assert sent > ended
        log = [s for s in iter(states.receive_nowait, None) if s.stamp <= sent]
        still = [
            b for a, b in itertools.pairwise(log)
            if b.stamp > ended and max(abs(v) for v in b.velocity) <= STILL_VELOCITY
            and max(abs(x - y) for x, y in zip(a.position, b.position, strict=True)) <= STILL_THRESHOLD
        ]
        assert still  # a still joint state between the end of the user's goal and look_away's
        states.close()


class _ScriptedArm:
    """What look_away reads of an arm, stepped by the test: joint states and frames published by
    hand, ``time`` and ``active_goal`` set by hand, and ``safe_move`` recording the sim time of
    each call (it then waits forever: the test ends look_away)."""

    joint_names = ("joint_1", "joint_2")
    camera = CameraConfig(width=16, height=16)

    def __init__(self) -> None:
        from arm_async.topics import Topic

        self.states: Topic = Topic("joint_states")
        self.images: Topic = Topic("frames")
        self.time = 0.0
        self.active_goal: object | None = None
        self.sent: list[float] = []

    def joint_states(self, queue_size: int = 10):
        return self.states.subscribe(queue_size)

    def frames(self, queue_size: int = 1):
        return self.images.subscribe(queue_size)

    async def safe_move(self, *target: float) -> None:
        self.sent.append(self.time)
        await anyio.sleep_forever()

    async def state(self, t: float, q: float, v: float) -> None:
        from arm_async import JointState

        self.time = t
        self.states.publish(JointState(t, self.joint_names, (q, 0.0), (v, 0.0), (0.0, 0.0)))
        await anyio.wait_all_tasks_blocked()

    async def frame(self, t: float) -> None:
        self.time = t
        self.images.publish(Frame(t, round(t * 30), np.zeros((2, 2, 3), np.uint8)))  # the sky: uniform
        await anyio.wait_all_tasks_blocked()


async def test_look_away_takes_no_joint_state_from_during_a_goal_as_still() -> None:
    """Issue 21, defect 2, at the edges, scripted state by state: (a) a joint state that is still
    by the rule but taken while somebody's goal was active does not make the arm still once the
    goal ends: a uniform frame then sends nothing, until a joint state taken after the goal says
    still; (b) a goal seen only by a frame (it started and ended between two joint states) holds
    look_away off just the same."""
    from arm_async.nodes import STILL_THRESHOLD, STILL_VELOCITY

    arm = _ScriptedArm()
    async with anyio.create_task_group() as tg:
        tg.start_soon(look_away, arm)  # type: ignore[arg-type]
        await anyio.wait_all_tasks_blocked()
        await arm.state(0.00, 1.0, 0.0)  # the first state and frame: look_away's start-up
        await arm.frame(0.00)
        # (a) somebody's goal moves the arm, then creeps: a state still by the rule, mid-goal.
        arm.active_goal = object()
        await arm.state(0.02, 1.1, 0.5)
        await arm.state(0.04, 1.1 + STILL_THRESHOLD / 2, STILL_VELOCITY / 2)
        arm.active_goal = None
        await arm.frame(0.05)
        assert arm.sent == []  # no joint state since the goal ended: not still yet
        await arm.state(0.06, 1.1 + STILL_THRESHOLD / 2, 0.0)
        await arm.frame(0.07)
        assert arm.sent == [0.07]
        tg.cancel_scope.cancel()

    arm = _ScriptedArm()
    async with anyio.create_task_group() as tg:
        tg.start_soon(look_away, arm)  # type: ignore[arg-type]
        await anyio.wait_all_tasks_blocked()
        await arm.state(0.00, 1.0, 0.0)
        await arm.frame(0.00)
        await arm.state(0.02, 1.0, 0.0)
        # (b) a goal between two joint states, seen by a frame only.
        arm.active_goal = object()
        await arm.frame(0.03)
        arm.active_goal = None
        await arm.frame(0.035)
        assert arm.sent == []
        await arm.state(0.04, 1.0, 0.0)
        await arm.frame(0.045)
        assert arm.sent == [0.045]
        tg.cancel_scope.cancel()
