"""The reliability suite: random interleavings, bad input, faults, bursts, determinism, memory."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import anyio
import pytest

from arm_async import (
    ArmClosed,
    CameraConfig,
    ConfigError,
    GoalRejected,
    GoalStatus,
    InvalidCommand,
    LaunchConfig,
    ParameterError,
    SceneError,
    SimulationError,
    open_arm,
)
from arm_async.testing import sim_arm

# -- bad input, table-driven ------------------------------------------------------------------

BAD_CALLS = [
    ("start_move nan", lambda arm: arm.start_move(math.nan, 0.0), GoalRejected, "joint_1 must be finite"),
    ("start_move inf", lambda arm: arm.start_move(0.0, -math.inf), GoalRejected, "joint_2 must be finite"),
    ("start_move 1e300", lambda arm: arm.start_move(1e300, 0.0), GoalRejected, r"in \[-1000, 1000\] rad"),
    ("start_move None", lambda arm: arm.start_move(None, 0.0), GoalRejected, "must be a number"),
    ("start_move str", lambda arm: arm.start_move("1", 0.0), GoalRejected, "must be a number"),
    ("start_move bool", lambda arm: arm.start_move(True, 0.0), GoalRejected, "must be a number"),
    ("start_move arity", lambda arm: arm.start_move(1.0), GoalRejected,
     r"takes 2 joint angles \[rad\] \(joint_1, joint_2\)"),
    ("start_move unknown joint", lambda arm: arm.start_move({"elbow": 1.0}), GoalRejected, "unknown joint 'elbow'"),
    ("command arity", lambda arm: arm.command(1.0, 2.0, 3.0), InvalidCommand, "takes 2 joint angles"),
    ("command unknown joint", lambda arm: arm.command({"joint_3": 1.0}), InvalidCommand, "unknown joint 'joint_3'"),
    ("speed 0", lambda arm: arm.start_move(1.0, 1.0, speed=0), GoalRejected, r"speed must be finite and in \(0, 1\]"),
    ("speed 2", lambda arm: arm.start_move(1.0, 1.0, speed=2.0), GoalRejected, r"speed must"),
    ("clamp str", lambda arm: arm.start_move(1.0, 1.0, clamp="no"), GoalRejected, "clamp must be True or False"),
    ("command nan", lambda arm: arm.command(math.nan, 0.0), InvalidCommand, "joint_1 must be finite"),
    ("command str", lambda arm: arm.command(0.0, "x"), InvalidCommand, "joint_2 must be a number"),
    ("param unknown", lambda arm: arm.params.update(max_joint_3_angle=1.0), ParameterError, "unknown parameter"),
    ("param negative limit", lambda arm: arm.params.update(max_jerk=-1.0), ParameterError,
     r"max_jerk must be finite and in"),
    ("param lower > upper", lambda arm: arm.params.update(min_joint_2_angle=2.0, max_joint_2_angle=1.0),
     ParameterError, "min_joint_2_angle .* must be <="),
    ("param None", lambda arm: arm.params.update(max_velocity=None), ParameterError, "must be a number"),
    ("param bool", lambda arm: arm.params.update(goal_tolerance=True), ParameterError, "must be a number"),
    ("param str", lambda arm: arm.params.update(goal_tolerance="0.1"), ParameterError, "must be a number"),
    ("sleep negative", lambda arm: arm.sleep(-1.0), ValueError, r"must be finite and in \[0, inf\] s"),
    ("deadline negative", lambda arm: arm.move_on_after(-1.0), ValueError, r"must be finite and in \[0, inf\] s"),
    ("queue size", lambda arm: arm.joint_states(queue_size=0), ValueError, "queue_size must be an int >= 1"),
]


@pytest.mark.anyio
@pytest.mark.parametrize("name,call,error,message", BAD_CALLS, ids=[c[0] for c in BAD_CALLS])
async def test_bad_input_gets_its_typed_error_and_disturbs_nothing(name, call, error, message) -> None:
    async with sim_arm() as arm:
        arm.params["max_joint_1_angle"] = 3.0
        handle = await arm.start_move(2.0, 1.0)
        planned, params = handle.planned_duration, dict(arm.params)
        await arm.sleep(0.3)
        with pytest.raises(error, match=message):
            result = call(arm)
            if hasattr(result, "__await__"):
                await result
        assert dict(arm.params) == params
        assert handle.status is GoalStatus.EXECUTING
        result = await handle.wait()
        assert result.succeeded and result.planned_duration == planned


@pytest.mark.anyio
async def test_bad_open_arm_arguments() -> None:
    with pytest.raises(InvalidCommand, match="start joint_1 must be finite"):
        async with open_arm(start=(math.nan, 0.0), camera=False):
            pass
    with pytest.raises(InvalidCommand, match=r"start must be 2 joint angles \[rad\] \(joint_1, joint_2\)"):
        async with open_arm(start=(0.0,), camera=False):
            pass
    with pytest.raises(ParameterError, match="unknown parameter"):
        async with open_arm(params={"speed": 1.0}, camera=False):
            pass
    with pytest.raises(SceneError, match="unknown scene"):
        async with open_arm("no_such_scene"):
            pass
    with pytest.raises(ValueError, match=r"camera width must be an int in \[16, 4096\]"):
        CameraConfig(width=0)
    with pytest.raises(TypeError, match="camera must be a bool or a CameraConfig"):
        async with open_arm(camera="yes"):  # type: ignore[arg-type]
            pass


@pytest.mark.parametrize(
    "text,key",
    [
        ("[arm_mover]\nmax_joint_1_angle = 'a'\n", "max_joint_1_angle"),
        ("[arm_mover]\nmax_velocity = -1\n", "max_velocity"),
        ("[arm_mover]\nmax_velocity = true\n", "max_velocity"),
        ("[arm_mover]\nmax_joint_9_angle = 1\n", "max_joint_9_angle"),
        ("[camera]\nrate = 'fast'\n", "rate"),
        ("[look_away]\ntarget = ['a', 1]\n", "target"),
        ("[look_away]\ntolerance = -3\n", "tolerance"),
        ("[arm]\nscene = 3\n", "scene"),
    ],
)
def test_wrong_types_in_a_config_file_name_the_key(tmp_path, text: str, key: str) -> None:
    f = tmp_path / "launch.toml"
    f.write_text(text)
    with pytest.raises(ConfigError, match=rf"launch.toml: .*{key}"):
        LaunchConfig.load(f)


# -- faults ----------------------------------------------------------------------------------

@pytest.mark.anyio
async def test_diverging_physics_aborts_goals_and_reports_without_hanging(monkeypatch, tmp_path) -> None:
    monkeypatch.chdir(tmp_path)  # MuJoCo logs its divergence warning to ./MUJOCO_LOG.TXT
    async with sim_arm(monitor=False) as arm:
        handle = await arm.start_move(3.0, 3.0)
        await arm.sleep(0.2)

        def blow_up(model, data) -> None:
            data.qvel[0] = math.nan

        await arm.call_in_sim(blow_up)
        result = await handle.wait()
        assert result.status is GoalStatus.ABORTED and "simulation error" in result.message
        assert isinstance(arm.fault, SimulationError)
        with pytest.raises(SimulationError, match="diverged"):
            await arm.sleep(0.1)
        with pytest.raises(SimulationError):
            await arm.start_move(0.0, 0.0)
        async with arm.joint_states() as states:
            assert [s async for s in states] == []  # streams ended


@pytest.mark.anyio
async def test_a_huge_injected_force_is_caught(monkeypatch, tmp_path) -> None:
    monkeypatch.chdir(tmp_path)
    async with sim_arm(monitor=False) as arm:
        handle = await arm.start_move(1.0, 1.0)

        def shove(model, data) -> None:
            data.qfrc_applied[1] = 1e300

        await arm.call_in_sim(shove)
        result = await handle.wait()
        assert result.status is GoalStatus.ABORTED
        assert arm.fault is not None


@pytest.mark.anyio
async def test_a_frame_subscriber_that_never_reads_costs_nothing_but_its_queue() -> None:
    async with open_arm(camera=CameraConfig(width=64, height=48)) as arm:
        never_read = arm.frames(queue_size=2)
        result = await arm.safe_move(1.0, 1.0)
        await arm.sleep(3.0)
        assert len(never_read._queue) == 2
        assert never_read.dropped == arm.statistics().frames_rendered - 2
        assert arm.statistics().frames_rendered == pytest.approx(arm.time * 30, abs=2)
        assert result.succeeded
        never_read.close()


@pytest.mark.anyio
async def test_ten_thousand_goals_and_cancels_in_a_burst_do_not_deadlock() -> None:
    async with sim_arm(monitor=False) as arm:
        handles = []

        async def goal(i: int) -> None:
            handles.append(await arm.start_move(0.5 + (i % 7) * 0.1, 0.5))

        with anyio.fail_after(120):
            async with anyio.create_task_group() as tg:
                for i in range(10_000):
                    tg.start_soon(goal, i)
            for handle in handles:
                for _ in range(3):
                    handle.cancel()
            results = [await h.wait() for h in handles]
        assert len(results) == 10_000
        assert all(r.status.terminal for r in results)
        final = await arm.safe_move(1.0, 1.0)
        assert final.succeeded


@pytest.mark.anyio
async def test_closing_while_awaiting_many_goals_leaves_none_waiting() -> None:
    results = []
    async with open_arm(camera=False) as arm:
        async def mover(t: float) -> None:
            handle = await arm.start_move(t, t)
            results.append(await handle.wait())

        async with anyio.create_task_group() as tg:
            for k in range(20):
                tg.start_soon(mover, 0.1 * k)
            await arm.sleep(0.2)
            await arm.aclose()
        with pytest.raises(ArmClosed):
            await arm.start_move(0.0, 0.0)
    assert len(results) == 20 and all(r.status.terminal for r in results)


#: This environment's script (a bare "arm-async" could be another checkout's, first on PATH).
ARM_ASYNC = str(Path(sys.executable).with_name("arm-async"))


def test_the_cli_is_deterministic_run_to_run() -> None:
    runs = [
        subprocess.run([ARM_ASYNC, "move", "1.2", "0.7", "--from", "0.1", "0.2"], capture_output=True,
                       text=True, check=True).stdout
        for _ in range(2)
    ]
    assert runs[0] == runs[1]


# -- memory ---------------------------------------------------------------------------------

@pytest.mark.soak
@pytest.mark.anyio
async def test_ten_thousand_goals_do_not_grow_memory() -> None:
    from arm_async.bench import rss_bytes

    async with open_arm(camera=False) as arm:
        for i in range(500):
            await arm.safe_move(0.1 + 0.001 * (i % 2), 0.1)
        before = rss_bytes()
        for i in range(10_000):
            await arm.safe_move(0.1 + 0.001 * (i % 2), 0.1)
        growth = rss_bytes() - before
    print(f"RSS growth over 10,000 goals: {growth / 2**20:.2f} MB")
    assert growth < 5 * 2**20


@pytest.mark.anyio
async def test_five_hundred_goals_leave_no_python_memory_behind() -> None:
    """The short, default-run version of the soak below: Python allocations that outlive their
    goal (a handle, a heap entry, a subscription kept somewhere) add up to well over 50 kB."""
    import gc
    import tracemalloc

    async with open_arm(camera=False) as arm:
        for i in range(200):  # warm-up: caches, interned objects, the allocator
            await arm.safe_move(0.1 + 0.001 * (i % 2), 0.1)
        gc.collect()
        tracemalloc.start()
        try:
            before = tracemalloc.get_traced_memory()[0]
            for i in range(500):
                handle = await arm.start_move(0.1 + 0.001 * (i % 2), 0.1)
                async with handle.feedback() as feedback:
                    async for _ in feedback:
                        pass
                with arm.move_on_after(5.0):
                    await handle.wait()
            gc.collect()
            grown = tracemalloc.get_traced_memory()[0] - before
        finally:
            tracemalloc.stop()
    assert grown < 50_000, f"{grown} bytes left behind by 500 goals"
