"""The camera off the control path: exact frames at their stamps, a fixed delivery latency in
fast mode, and a renderer whose failure or death leaves the arm running."""

from __future__ import annotations

import os
import signal
import subprocess

import anyio
import numpy as np
import pytest

from arm_async import CameraConfig, RenderError, open_arm
from arm_async._core import camera_feed
from arm_async._mujoco import mujoco
from arm_async.scene import load_scene
from arm_async.testing import sim_arm

pytestmark = pytest.mark.anyio

SMALL = CameraConfig(width=80, height=60)


@pytest.fixture(params=["process", "thread"])
def worker(request, monkeypatch) -> str:
    if request.param == "thread":  # the benchmark's figure 2b's render thread
        from arm_async.bench.render_thread import ThreadRenderer

        monkeypatch.setattr(camera_feed, "RENDERER", ThreadRenderer)
    return request.param


def render_independently(positions: np.ndarray, config: CameraConfig) -> list[np.ndarray]:
    """The camera's view of each joint configuration, drawn here with MuJoCo's own renderer
    (``mujoco.Renderer``, none of arm_async's drawing code) and the camera's documented settings:
    no multisampling, reflections, haze, fog or shadows, and the horizontal field of view ``fov``."""
    scene = load_scene()
    model = scene.model
    model.vis.quality.offsamples = 0
    camera = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, config.name)
    model.cam_fovy[camera] = np.degrees(2 * np.arctan(np.tan(config.fov / 2) * config.height / config.width))
    data = mujoco.MjData(model)
    renderer = mujoco.Renderer(model, config.height, config.width)
    for flag in ("mjRND_SHADOW", "mjRND_REFLECTION", "mjRND_HAZE", "mjRND_FOG"):
        renderer.scene.flags[getattr(mujoco.mjtRndFlag, flag)] = False
    try:
        images = []
        for q in positions:
            data.qpos[scene.qpos] = q
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=camera)
            images.append(renderer.render().copy())
        return images
    finally:
        renderer.close()


async def watched_move(arm, target: tuple[float, float]) -> list[tuple[float, object]]:
    """safe_move to ``target`` while a task reads every frame: (arrival sim time, frame) pairs."""
    frames: list[tuple[float, object]] = []

    async def watch() -> None:
        async with arm.frames(queue_size=1000) as sub:
            async for frame in sub:
                frames.append((arm.time, frame))

    async with anyio.create_task_group() as tg:
        tg.start_soon(watch)
        await arm.safe_move(*target)
        tg.cancel_scope.cancel()
    return frames


async def test_each_frame_shows_the_state_at_its_stamp_and_arrives_one_period_later(worker) -> None:
    async with sim_arm(camera=SMALL) as arm:
        frames = await watched_move(arm, (1.57, 1.57))  # the view sweeps from the sky to the boards
        measured = {round(row[0] / arm.dt): row[1:3] for row in arm.monitor.arrays()[1]}
        assert len(frames) >= 60
        period = 1 / SMALL.rate
        for delivered, frame in frames:
            assert delivered == pytest.approx(frame.stamp + period, abs=arm.dt)  # the default latency
            # ... exactly at the next camera period's tick (period k's tick is k / (rate dt), rounded),
            # so the renderer is handed the next frame as this one is due: it never waits for work.
            assert round(frame.stamp / arm.dt) == round(frame.seq / (SMALL.rate * arm.dt))
            assert round(delivered / arm.dt) == round((frame.seq + 1) / (SMALL.rate * arm.dt))
        # The state at each stamp's tick, recorded independently, drawn again here: identical.
        picks = frames[::10]
        positions = np.array([measured[round(f.stamp / arm.dt)] for _, f in picks])
        for (_, frame), image in zip(picks, render_independently(positions, SMALL), strict=True):
            assert np.array_equal(frame.image, image), f"frame at t={frame.stamp:.3f} s"
        moving = [f for _, f in picks if not f.is_uniform()]
        assert moving and len({f.image.tobytes() for _, f in picks}) >= 3  # it did show a changing view


async def test_a_custom_latency_is_the_delivery_time_after_the_stamp() -> None:
    async with (
        open_arm(camera=CameraConfig(width=32, height=24, rate=10.0, latency=0.25)) as arm,
        arm.frames(queue_size=10) as sub,
    ):
        got = [(await sub.receive(), arm.time) for _ in range(3)]
    for frame, delivered in got:
        assert delivered == pytest.approx(frame.stamp + 0.25)
    assert [f.seq for f, _ in got] == [got[0][0].seq + k for k in range(3)]


async def test_a_renderer_that_cannot_start_breaks_only_the_frames_stream(monkeypatch) -> None:
    monkeypatch.setenv("MUJOCO_GL", "bogus")  # the render process inherits it; this one has GL already
    async with sim_arm(camera=SMALL) as arm:
        with pytest.raises(RenderError, match="MUJOCO_GL=bogus"):
            async with arm.frames() as sub:
                await sub.receive()
        with pytest.raises(RenderError, match="MUJOCO_GL=bogus"):
            arm.frames()  # the camera stays broken, and says why
        assert (await arm.safe_move(1.0, 1.0)).succeeded  # the arm runs on
        async with arm.joint_states() as states:
            assert (await states.receive()).stamp >= arm.time - 0.02


async def test_a_render_process_that_dies_breaks_only_the_frames_stream() -> None:
    async with sim_arm(camera=SMALL) as arm:
        async with arm.frames(queue_size=100) as sub:
            await sub.receive()
            handle = await arm.start_move(1.57, 1.57)
            os.kill(arm._core.camera.processes()[0].pid, signal.SIGKILL)  # the renderer dies mid-move
            with pytest.raises(RenderError, match=r"the render process (died|stopped taking frames .*exit code -9)"):
                async for _ in sub:
                    pass
        assert (await handle.wait()).succeeded  # the goal it did not watch went on
        assert arm.statistics().frames_rendered >= 1


async def test_closing_the_arm_ends_the_frames_stream_and_the_render_process() -> None:
    async with open_arm(camera=SMALL) as arm:
        sub = arm.frames()
        await sub.receive()
        procs = arm._core.camera.processes()
    assert procs and all(p.poll() is not None for p in procs)  # no render process outlives open_arm
    with anyio.fail_after(5):
        assert [f async for f in sub] == []  # ended, not broken


async def _pool_ready(arm) -> None:
    """Stream frames until the second render process has started, then wait (wall time; the arm
    holds still meanwhile, nobody watching) until it is ready for frames."""
    async with arm.frames(queue_size=1000) as sub:
        for _ in range(100):  # POOL_AFTER frames, and then some
            if len(arm._core.camera.processes()) == 2:
                break
            await sub.receive()
    assert len(arm._core.camera.processes()) == 2, "no second render process joined a streaming camera"
    with anyio.fail_after(30):
        while not arm._core.camera._worker._workers[1].ready:  # noqa: ASYNC110 (a flag, no event: set once collected)
            await anyio.sleep(0.02)


async def test_a_streaming_camera_draws_with_two_processes_and_every_frame_stays_exact(monkeypatch) -> None:
    """Fast mode: once the camera has streamed ``POOL_AFTER`` frames a second render process joins
    and the two draw frames side by side. Every frame still shows its stamp's state (drawn again
    here by MuJoCo's own renderer) and arrives at its fixed tick, whichever process drew it."""
    from arm_async._core import render

    monkeypatch.setattr(render, "POOL_AFTER", 3)
    async with sim_arm(camera=SMALL) as arm:
        assert len(arm._core.camera.processes()) == 1  # the second waits for a camera that streams
        await _pool_ready(arm)
        workers = arm._core.camera._worker._workers
        before = [w.drawn for w in workers]
        frames = await watched_move(arm, (1.57, 1.57))
        drawn = [w.drawn - b for w, b in zip(workers, before, strict=True)]
        measured = {round(row[0] / arm.dt): row[1:3] for row in arm.monitor.arrays()[1]}
        procs = arm._core.camera.processes()
    assert len(procs) == 2 and all(p.poll() is not None for p in procs)  # both end with the arm
    assert min(drawn) >= 10, drawn  # both drew a share of the move's frames
    assert len(frames) >= 60
    for delivered, frame in frames:
        assert round(delivered / arm.dt) == round((frame.seq + 1) / (SMALL.rate * arm.dt))
    picks = frames[::3]
    positions = np.array([measured[round(f.stamp / arm.dt)] for _, f in picks])
    for (_, frame), image in zip(picks, render_independently(positions, SMALL), strict=True):
        assert np.array_equal(frame.image, image), f"frame at t={frame.stamp:.3f} s"


async def test_a_second_render_process_that_dies_breaks_only_the_frames_stream(monkeypatch) -> None:
    from arm_async._core import render

    monkeypatch.setattr(render, "POOL_AFTER", 3)
    async with sim_arm(camera=SMALL) as arm:
        await _pool_ready(arm)
        async with arm.frames(queue_size=100) as sub:
            while arm._core.camera._worker._workers[1].drawn < 2:
                await sub.receive()
            handle = await arm.start_move(1.57, 1.57)
            os.kill(arm._core.camera.processes()[1].pid, signal.SIGKILL)
            died = r"the render process (died|stopped taking frames .*exit code -9)"  # whichever it sees first
            with anyio.fail_after(5), pytest.raises(RenderError, match=died):
                async for _ in sub:
                    pass
        assert (await handle.wait()).succeeded  # the arm, and its goal, went on


async def test_fast_mode_renders_every_period_whatever_the_latency() -> None:
    """A latency of 15 camera periods holds more frames in flight than the worker has slots: fast
    mode then waits for a slot instead of skipping, so the stream is the same run after run."""
    config = CameraConfig(width=80, height=60, latency=0.5)
    runs = []
    for _ in range(2):
        async with sim_arm(camera=config) as arm, arm.frames(queue_size=1000) as sub:
            await arm.start_move(1.0, 1.0)
            await arm.sleep(2.0)
            got = []
            while (frame := sub.receive_nowait()) is not None:
                got.append((frame.seq, frame.stamp, frame.image.tobytes()))
            assert arm.statistics().frames_skipped == 0
        runs.append(got)
    # Every period k (stamp = round(k / (rate dt)) dt) from the first on, delivered 0.5 s later:
    # those stamped up to 2.0 - 0.5 s have arrived by t = 2.0 s.
    seqs = [seq for seq, _, _ in runs[0]]
    assert seqs == list(range(1, len(seqs) + 1))
    assert len(seqs) == sum(1 for k in range(1, 100) if round(k / (30.0 * 0.001)) * 0.001 <= 1.5 + 1e-9)
    assert runs[0] == runs[1]  # bit-identical images too


@pytest.mark.parametrize("realtime", [False, True], ids=["fast", "realtime"])
async def test_a_render_process_that_stops_answering_breaks_only_the_frames_stream(monkeypatch, realtime) -> None:
    async with sim_arm(camera=SMALL, realtime=realtime) as arm:
        async with arm.frames() as sub:
            await sub.receive()  # the worker has started (its start-up is not a hang)
            monkeypatch.setattr(camera_feed, "RENDER_TIMEOUT", 1.0)
            proc = arm._core.camera.processes()[0]
            os.kill(proc.pid, signal.SIGSTOP)  # a GL driver that hangs, as far as the arm can tell
            try:
                with anyio.fail_after(10):  # wall clock: sim time must not stop for good
                    with pytest.raises(RenderError, match="stopped answering"):
                        async for _ in sub:
                            pass
                    assert (await arm.safe_move(1.0, 1.0)).succeeded  # the arm runs on
            finally:
                if proc.poll() is None:
                    os.kill(proc.pid, signal.SIGCONT)
        assert proc.wait(5) is not None  # killed, not left stopped


async def test_a_render_process_that_stops_answering_does_not_keep_open_arm_from_closing(monkeypatch) -> None:
    import time

    monkeypatch.setattr(camera_feed, "RENDER_TIMEOUT", 60.0)  # the block must end long before
    t0 = time.monotonic()
    async with sim_arm(camera=SMALL) as arm, arm.frames() as sub:
        await sub.receive()
        proc = arm._core.camera.processes()[0]
        os.kill(proc.pid, signal.SIGSTOP)
        with anyio.move_on_after(1.0):  # a body timed out by the wall clock while sim time waits
            await arm.sleep(1.0)
    try:
        assert time.monotonic() - t0 < 30  # left without waiting for the renderer (60 s)
        assert proc.wait(5) is not None
    finally:
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGKILL)


async def test_open_arm_cancelled_at_its_entry_leaves_no_render_process_behind(monkeypatch) -> None:
    from arm_async._core import render

    # The workers are held here, so no garbage collection ends them for us.
    started: list[tuple[render.ProcessRenderer, subprocess.Popen[bytes], str]] = []
    real = render.ProcessRenderer.start

    def spy(self) -> None:
        real(self)
        started.append((self, self._proc, self._shm.name))

    monkeypatch.setattr(render.ProcessRenderer, "start", spy)
    for _ in range(3):
        with anyio.move_on_after(0):
            async with open_arm(camera=SMALL):
                pytest.fail("the body must not run in a cancelled scope")
    assert len(started) == 3
    for _, proc, shm in started:
        assert proc.poll() is not None  # ended (and reaped) on the way out
        assert not os.path.exists(f"/dev/shm/{shm}")  # noqa: ASYNC240 (a test's check after the arm closed)
