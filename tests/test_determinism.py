"""Fast mode is deterministic on both backends: programs whose tasks do not race each other give
bit-identical results, rerun after rerun (trio shuffles the order it runs woken tasks in)."""

from __future__ import annotations

import math

import anyio
import pytest

from arm_async import CameraConfig, GoalStatus, look_away, open_arm, simple_mover

RERUNS = 20  # per program without the camera
CAMERA_RERUNS = 5  # with it: each rerun starts a render process (about 0.6 s)


async def preempt_after_a_sleep() -> tuple:
    """The issue's program: a goal, a sim-time sleep, a second goal that preempts the first."""
    async with open_arm(camera=False) as arm:
        h = await arm.start_move(1.1, 0.7)
        await arm.sleep(0.4)
        h2 = await arm.start_move(0.3, 1.2)
        r = await h2.wait()
        first = await h.wait()
        return (r.time_elapsed, r.position, first.status, first.time_elapsed, arm.joint_state)


async def feedback_and_states_side_by_side() -> tuple:
    """One task moves the arm; two others only listen (feedback, joint states) and one probes
    MjData through call_in_sim at sim-time intervals."""
    async with open_arm(camera=False) as arm:
        feedback, states, probes = [], [], []

        async def listen_states() -> None:
            async with arm.joint_states(queue_size=1000) as sub:
                async for s in sub:
                    states.append((s.stamp, s.position))

        async def probe() -> None:
            while True:
                await arm.sleep(0.037)
                probes.append(await arm.call_in_sim(lambda m, d: (d.time, tuple(d.qpos))))

        async with anyio.create_task_group() as tg:
            tg.start_soon(listen_states)
            tg.start_soon(probe)
            for target in ((1.0, 0.5), (0.2, 1.4)):
                handle = await arm.start_move(*target)
                async for fb in handle.feedback(queue_size=1000):
                    feedback.append((fb.stamp, fb.progress, fb.position))
                await handle.wait()
            arm.command(0.6, 0.6)
            await arm.sleep(0.3)
            tg.cancel_scope.cancel()
        return tuple(feedback), tuple(states), tuple(probes)


async def lesson_nodes() -> tuple:
    """look_away on the camera while simple_mover-free sim time passes, then simple_mover."""
    params = {"max_joint_1_angle": 1.57, "max_joint_2_angle": 1.57}
    async with open_arm(camera=CameraConfig(width=32, height=24), params=params) as arm:
        results = await look_away(arm, max_moves=1)
        frames = []
        async with anyio.create_task_group() as tg:
            tg.start_soon(simple_mover, arm)

            async def watch() -> None:
                async with arm.frames(queue_size=100) as sub:
                    async for f in sub:
                        frames.append((f.stamp, f.seq, hash(f.image.tobytes())))

            tg.start_soon(watch)
            with arm.move_on_after(1.5):
                await arm.sleep(10.0)
            tg.cancel_scope.cancel()
        return tuple((r.status, r.time_elapsed, r.position) for r in results), tuple(frames), arm.joint_state


async def a_watcher_started_just_before_the_physics() -> tuple:
    """A frame watcher spawned right as the block begins, beside a command: on trio it is woken in
    the same scheduling batch as the stepping task, whose clock must still wait for it."""
    async with open_arm(camera=CameraConfig(width=16, height=16)) as arm:
        frames = []

        async def watch() -> None:
            async with arm.frames(queue_size=100) as sub:
                async for f in sub:
                    frames.append((f.stamp, f.seq))

        async with anyio.create_task_group() as tg:
            tg.start_soon(watch)
            arm.command(1.0, 0.5)
            await arm.sleep(0.5)
            tg.cancel_scope.cancel()
        return tuple(frames), arm.joint_state


PROGRAMS = [preempt_after_a_sleep, feedback_and_states_side_by_side, lesson_nodes,
            a_watcher_started_just_before_the_physics]


@pytest.mark.parametrize("backend", ["asyncio", "trio"])
@pytest.mark.parametrize("program", PROGRAMS, ids=lambda p: p.__name__)
def test_reruns_are_bit_identical(program, backend: str) -> None:
    first = anyio.run(program, backend=backend)
    reruns = CAMERA_RERUNS if program in (lesson_nodes, a_watcher_started_just_before_the_physics) else RERUNS
    for _ in range(reruns - 1):
        assert anyio.run(program, backend=backend) == first
    if program is preempt_after_a_sleep:
        assert first[2] is GoalStatus.PREEMPTED and first[3] == pytest.approx(0.4)


def test_both_backends_agree_on_a_program_without_concurrency() -> None:
    assert anyio.run(preempt_after_a_sleep, backend="asyncio") == anyio.run(preempt_after_a_sleep, backend="trio")


def test_two_arms_in_one_loop_do_not_couple() -> None:
    """An arm gives the same motion whether another arm runs beside it in the same event loop."""

    async def alone() -> tuple:
        return await preempt_after_a_sleep()

    async def beside_another() -> tuple:
        out = []
        async with anyio.create_task_group() as tg:
            async def other() -> None:
                async with open_arm(camera=False) as arm2:
                    arm2.command(2.0, 1.0)
                    await arm2.sleep(1.3)
                    await arm2.safe_move(0.5, 0.5)

            tg.start_soon(other)
            out.append(await preempt_after_a_sleep())
        return out[0]

    for backend in ("asyncio", "trio"):
        assert anyio.run(beside_another, backend=backend) == anyio.run(alone, backend=backend)

    async def eight_arms() -> list[int]:
        busy = []

        async def one(k: int) -> None:
            async with open_arm(camera=False) as arm:
                await arm.safe_move(0.1 * k, 0.2)
                busy.append(arm.statistics().busy_waits)

        async with anyio.create_task_group() as tg:
            for k in range(8):
                tg.start_soon(one, k)
        return busy

    assert anyio.run(eight_arms) == [0] * 8  # the arms settle together, never waiting on each other
    assert not math.isnan(anyio.run(alone)[0])


async def _wall_clock_pokes() -> tuple[int, int, int]:
    """A task woken by the wall clock reads sim time, yields a few times, reads it again; the
    camera (tiny, rendering at 500 Hz) makes the stepping task wait for frames meanwhile. The
    frames go to a queue nobody reads, so publishing them wakes no task."""
    samples = moved = 0
    async with open_arm(camera=CameraConfig(width=16, height=16, rate=500.0)) as arm:

        async def poke() -> None:
            nonlocal samples, moved
            while True:
                await anyio.sleep(0.0002)  # wall clock: the physics runs on meanwhile
                t0 = arm.time
                for _ in range(3):
                    await anyio.lowlevel.checkpoint()
                samples += 1
                moved += arm.time != t0

        async with arm.frames(), anyio.create_task_group() as tg:
            tg.start_soon(poke)
            await arm.safe_move(1.2, 1.0)
            tg.cancel_scope.cancel()
        return samples, moved, arm.statistics().frames_rendered


@pytest.mark.parametrize("backend", ["asyncio", "trio"])
def test_a_task_woken_by_the_wall_clock_runs_to_its_next_wait_before_the_physics_moves(backend: str) -> None:
    """The clock rule holds for a task that did not wake by sim time: once it runs, sim time
    stands still until it waits again, even when it woke while the stepping task waited for a
    frame (on trio it then shares a batch with the stepping task, which ``runnable`` cannot see)."""
    samples, moved, frames = anyio.run(_wall_clock_pokes, backend=backend)
    assert frames > 200, frames  # ... and the stepping task waited for frames meanwhile
    assert samples > 200, samples  # the poker ran while the arm moved ...
    assert moved == 0, f"sim time moved under a running task in {moved} of {samples} pokes"
