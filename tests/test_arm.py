"""open_arm, the stepping task and the arm's streams, on asyncio and trio."""

from __future__ import annotations

import math
import threading

import anyio
import numpy as np
import pytest

import arm_async
from arm_async import ArmClosed, CameraConfig, InvalidCommand, RenderError, open_arm
from arm_async.testing import sim_arm

pytestmark = pytest.mark.anyio


def test_mujoco_gl_defaults_to_egl_before_mujoco_is_imported() -> None:
    import subprocess
    import sys

    code = (
        "import os, sys; import arm_async; "
        "print(os.environ.get('MUJOCO_GL'), 'mujoco' in sys.modules); "  # importing arm_async loads nothing
        "from arm_async import open_arm; "
        "print(os.environ['MUJOCO_GL'], 'mujoco' in sys.modules)"
    )
    env = {k: v for k, v in __import__("os").environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["None", "False", "egl", "True"]
    env["MUJOCO_GL"] = "osmesa"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split()[2] == "osmesa"  # the user's choice wins


async def test_joint_states_stream_at_50_hz_of_sim_time() -> None:
    async with open_arm(camera=False) as arm:
        stamps = []
        with arm.fail_after(1.0):  # five states at 50 Hz: a stream that never delivers fails here
            async with arm.joint_states() as states:
                async for state in states:
                    stamps.append(state.stamp)
                    if len(stamps) == 5:
                        break
        assert np.diff(stamps) == pytest.approx([0.02] * 4)
        assert state.name == ("joint_1", "joint_2")
        assert state.position == pytest.approx((0.0, 0.0), abs=1e-6)
        assert len(state.velocity) == 2 and len(state.effort) == 2


async def test_frames_stream_at_the_camera_rate_with_read_only_images() -> None:
    async with open_arm(camera=CameraConfig(width=160, height=120, rate=10.0)) as arm:
        frames = []
        with arm.fail_after(2.0):  # three periods of 0.1 s: a camera that never delivers fails here
            async with arm.frames(queue_size=5) as sub:
                async for frame in sub:
                    frames.append(frame)
                    if len(frames) == 3:
                        break
        assert [f.seq for f in frames] == [frames[0].seq + k for k in range(3)]
        assert np.diff([f.stamp for f in frames]) == pytest.approx([0.1, 0.1])
        image = frames[0].image
        assert image.shape == (120, 160, 3) and image.dtype == np.uint8
        with pytest.raises(ValueError):
            image[0, 0, 0] = 1
        assert frames[0].is_uniform()  # looking at the sky


async def test_no_rendering_without_a_frame_subscriber() -> None:
    async with open_arm() as arm:
        await arm.sleep(1.0)
        assert arm.statistics().frames_rendered == 0
        async with arm.frames() as sub:
            await sub.receive()
        # The next frame went to the renderer as this one was delivered (one camera period of
        # latency): it comes in, and then nothing more is drawn.
        await arm.sleep(0.1)
        rendered = arm.statistics().frames_rendered
        assert rendered <= 2
        await arm.sleep(1.0)
        assert arm.statistics().frames_rendered == rendered


async def test_abandoned_subscription_stops_the_camera() -> None:
    async with open_arm() as arm:
        async for _ in arm.frames():
            break
        await arm.sleep(0.1)  # the frame already with the renderer comes in (one camera period)
        rendered = arm.statistics().frames_rendered
        assert rendered <= 2
        await arm.sleep(0.5)
        assert arm.statistics().frames_rendered == rendered


async def test_a_stalled_subscriber_only_loses_its_oldest_items() -> None:
    async with open_arm() as arm:
        states = arm.joint_states(queue_size=3)
        frames = arm.frames(queue_size=2)
        await arm.sleep(2.0)  # 100 joint states and 60 frames published meanwhile
        assert states.dropped >= 95 and frames.dropped >= 55
        latest = [states.receive_nowait() for _ in range(3)]
        assert [s.stamp for s in latest] == pytest.approx([1.96, 1.98, 2.0])
        assert states.receive_nowait() is None
        states.close()
        frames.close()


async def test_sleep_and_wait_until_run_on_sim_time() -> None:
    async with open_arm(camera=False) as arm:
        await arm.sleep(0.25)
        assert arm.time == pytest.approx(0.25)
        await arm.wait_until(1.0)
        assert arm.time == pytest.approx(1.0)
        await arm.wait_until(0.5)  # already past: only a checkpoint (the sim may run one batch)
        assert 1.0 <= arm.time <= 1.02 + 1e-9
        for bad in (-1.0, math.nan, math.inf, "1", None, True):
            with pytest.raises(ValueError, match="must be"):
                await arm.sleep(bad)


async def test_command_is_followed_jerk_limited() -> None:
    async with sim_arm() as arm:
        arm.command(0.5, -0.5)
        await arm.sleep(0.001)
        assert arm.joint_state.position == pytest.approx((0.0, 0.0), abs=1e-3)  # no step
        await arm.sleep(3.0)
        assert arm.joint_state.position == pytest.approx((0.5, -0.5), abs=0.002)
        assert arm.monitor.max_tracking_error <= 0.01


@pytest.mark.parametrize(
    "bad", [(math.nan, 0.0), (0.0, math.inf), (-math.inf, 0.0), (1e300, 0.0), ("1", 0.0), (None, 0.0), (True, 0.0)]
)
async def test_bad_commands_raise_and_change_nothing(bad) -> None:
    async with sim_arm() as arm:
        arm.command(0.3, 0.3)
        await arm.sleep(0.2)
        with pytest.raises(InvalidCommand, match="joint_"):
            arm.command(*bad)
        await arm.sleep(2.0)
        assert arm.joint_state.position == pytest.approx((0.3, 0.3), abs=0.002)


async def test_same_fast_program_is_bit_identical() -> None:
    async def script() -> tuple[list, list]:
        async with open_arm(camera=CameraConfig(width=64, height=48)) as arm:
            states, frames = [], []

            async def watch() -> None:
                async with arm.frames(queue_size=100) as sub:
                    async for f in sub:
                        frames.append((f.stamp, f.seq, f.image.tobytes()))

            async with anyio.create_task_group() as tg:
                tg.start_soon(watch)
                async with arm.joint_states(queue_size=1000) as js:
                    arm.command(1.0, 0.5)
                    await arm.sleep(1.0)
                    await arm.safe_move(0.2, 1.2)
                    states.extend((s.stamp, s.position, s.velocity, s.effort) for s in
                                  iter(js.receive_nowait, None))
                tg.cancel_scope.cancel()
            return states, frames

    first, second = await script(), await script()
    assert first == second
    assert len(first[0]) > 50 and len(first[1]) > 20


async def test_camera_off_needs_no_renderer() -> None:
    async with open_arm(camera=False) as arm:
        with pytest.raises(RenderError, match="camera=True"):
            arm.frames()
        assert arm.camera is None


async def test_closing_twice_and_leaving_by_exception_are_clean() -> None:
    threads = threading.active_count()
    async with open_arm() as arm:
        await arm.aclose()
        await arm.aclose()
        with pytest.raises(ArmClosed):
            arm.command(0.1, 0.1)
        with pytest.raises(ArmClosed):
            await arm.sleep(0.1)
    with pytest.raises(ZeroDivisionError):
        async with open_arm() as arm:
            arm.command(1.0, 1.0)
            await arm.sleep(0.3)
            raise ZeroDivisionError("the user's code failed")
    assert arm.joint_state.velocity == pytest.approx((0.0, 0.0), abs=0.05)  # braked before closing
    assert threading.active_count() == threads


async def test_streams_end_when_the_arm_closes() -> None:
    async with open_arm(camera=False) as arm:
        sub = arm.joint_states(queue_size=10)
        await arm.sleep(1.0)  # 50 joint states: the queue keeps the newest 10
    with anyio.fail_after(5):  # an iteration that never ends fails here instead of hanging
        got = [state.stamp async for state in sub]
    assert got == pytest.approx([0.82 + 0.02 * k for k in range(10)])  # what was queued, then the end
    with pytest.raises(anyio.EndOfStream):
        await sub.receive()


async def test_call_in_sim_reads_and_changes_mjdata() -> None:
    async with open_arm(camera=False) as arm:
        nq = await arm.call_in_sim(lambda m, d: m.nq)
        assert nq == 2
        with pytest.raises(KeyError):
            await arm.call_in_sim(lambda m, d: {}["x"])


async def test_realtime_mode_paces_to_the_wall_clock() -> None:
    async with open_arm(camera=False, realtime=True) as arm:
        start = anyio.current_time()
        await arm.sleep(0.3)
        wall = anyio.current_time() - start
        stats = arm.statistics()
    assert stats.realtime and stats.ticks >= 300
    assert wall >= 0.29  # never faster than the wall clock


def test_public_surface_is_explicit() -> None:
    """The public API is exactly this list: a change here is a deliberate API change."""
    assert sorted(arm_async.__all__) == sorted([
        "Arm", "ArmClosed", "ArmError", "CameraConfig", "ConfigError", "Feedback", "Frame",
        "GoalHandle", "GoalRejected", "GoalStatus", "InvalidCommand", "InvalidInput", "JointState",
        "MoveAborted", "MoveCanceled", "MoveError", "MovePreempted", "MoveResult", "PARAMS",
        "ParameterError", "Params", "PlanningError", "RenderError", "SceneError", "SimulationError",
        "Statistics", "Subscription", "open_arm", "simple_mover", "look_away", "LaunchConfig",
        "serve", "connect", "RemoteArm", "ConnectionLost", "ArmLike", "LocalArmLike", "KeepOut",
    ])
    for name in arm_async.__all__:
        value = getattr(arm_async, name)
        home = getattr(value, "__module__", None) or type(value).__module__
        if name == "PARAMS":
            assert "max_joint_1_angle" in value
        else:  # each name is arm_async's own (or the trajectories errors it re-exports)
            assert home.split(".")[0] in ("arm_async", "trajectories"), (name, home)
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        arm_async.nope  # noqa: B018
