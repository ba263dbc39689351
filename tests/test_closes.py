"""Every close is bounded and leaves the event loop running: a stuck ffmpeg, a render process that
ignores its close, a pool whose worker fails to close, a Zenoh peer that never answers. Each test
runs a probe task that sleeps 5 ms at a time and records how late it wakes: the loop must keep
ticking while the close waits, and the close must end (killing what is stuck) after its bound."""

from __future__ import annotations

import logging
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

import anyio
import anyio.lowlevel
import numpy as np
import pytest

from arm_async.camera import CameraConfig
from arm_async.messages import Frame
from arm_async.topics import Topic

pytestmark = pytest.mark.anyio

#: The probe's period [s], and the most it may wake late while a close waits [s].
PERIOD = 0.005
LATE = 0.3


@asynccontextmanager
async def probe() -> AsyncIterator[list[float]]:
    """Yields the list of the probe's lateness samples [s] (complete once the block has ended)."""
    late: list[float] = []
    async with anyio.create_task_group() as tg:

        async def tick() -> None:
            while True:
                t = time.perf_counter()
                await anyio.sleep(PERIOD)
                late.append(time.perf_counter() - t - PERIOD)

        tg.start_soon(tick)
        await anyio.sleep(0.02)
        yield late
        await anyio.sleep(0.02)  # the sample spanning the close's end is in
        tg.cancel_scope.cancel()


# -- the video writer ---------------------------------------------------------------------------

class _Camera:
    width, height, rate = 64, 48, 30.0


class _Arm:
    """What ``video`` needs from an arm: camera settings and a frames subscription."""

    realtime = True  # (in fast mode the video's close runs on the loop's thread: sim time stands still)

    def __init__(self) -> None:
        self.camera = _Camera()
        self.topic: Topic[Frame] = Topic("frames")

    def frames(self, queue_size: int = 1) -> Any:
        return self.topic.subscribe(queue_size)


def _fake_ffmpeg(tmp_path: Any, body: str) -> str:
    """An ``ffmpeg`` that answers imageio-ffmpeg's probes (its encoders, a test encode) and then, asked
    to write the video, runs ``body``."""
    exe = tmp_path / "ffmpeg"
    exe.write_text("#!/bin/sh\n"
                   'case " $* " in\n'
                   '  *" -encoders "*) printf "Encoders:\\n ------\\n V..... libx264 H.264\\n"; exit 0;;\n'
                   '  *nullsrc*) exit 0;;\n'
                   '  *" -version"*) echo "ffmpeg version 6.0"; exit 0;;\n'
                   "esac\n"
                   f"{body}\n")
    exe.chmod(0o755)
    return str(exe)


@pytest.mark.parametrize(("what", "body"), [
    ("takes no frame", "exec sleep 600"),
    ("never finishes the file", "cat > /dev/null; exec sleep 600"),
])
async def test_a_stuck_ffmpeg_is_killed_after_the_bound_and_reported_while_the_loop_runs(
        tmp_path: Any, monkeypatch: pytest.MonkeyPatch, what: str, body: str) -> None:
    pytest.importorskip("imageio_ffmpeg")
    from arm_async.viz import video_writer

    monkeypatch.setenv("IMAGEIO_FFMPEG_EXE", _fake_ffmpeg(tmp_path, body))
    monkeypatch.setattr(video_writer, "CLOSE_WAIT", 1.0, raising=False)  # (code without the bound hangs here)
    arm = _Arm()
    image = np.zeros((48, 64, 3), np.uint8)
    start = 0.0
    async with probe() as late:
        with pytest.raises(OSError, match="killed|exit code"):
            async with video_writer.video(arm, tmp_path / "out.mp4"):  # type: ignore[arg-type]
                for seq in range(60):  # more than the pipe and the writer's queue hold
                    arm.topic.publish(Frame(seq / 30, seq, image))
                    await anyio.lowlevel.checkpoint()
                start = time.perf_counter()
        took = time.perf_counter() - start
    assert 1.0 <= took < 5.0, took  # the bound, then the kill
    assert max(late) < LATE, max(late)  # the loop ran on meanwhile
    assert not _alive("sleep 600", tmp_path)


def _alive(command: str, tmp_path: Any) -> bool:
    """Whether a process of ours runs ``command`` (the fake ffmpeg) still."""
    out = subprocess.run(["pgrep", "-f", "-P", str(os.getpid()), command], check=False, capture_output=True, text=True)
    return bool(out.stdout.strip())


# -- render workers -----------------------------------------------------------------------------

class _Worker:
    """A pool worker whose close may fail."""

    def __init__(self, fails: bool) -> None:
        self.fails = fails
        self.ready = True
        self.closed = False
        self.ended = False

    def start(self) -> None:
        pass

    def close(self, kill: bool = False) -> None:
        self.closed = True
        if self.fails:
            raise OSError("this worker's close failed")

    async def aclose(self) -> None:
        self.close()
        self.ended = True


@pytest.mark.parametrize("failing", [0, 1])
async def test_closing_the_pool_closes_every_worker_when_one_fails(failing: int) -> None:
    from arm_async._core.render import RendererPool

    made: list[_Worker] = []

    def make() -> Any:
        made.append(_Worker(fails=len(made) == failing))
        return made[-1]

    pool = RendererPool(make, 2)
    pool.start()
    pool._add()
    with pytest.raises(OSError, match="close failed"):
        pool.close()
    assert [w.closed for w in made] == [True, True]
    pool = RendererPool(make, 2)
    made.clear()
    pool.start()
    pool._add()
    with pytest.raises(OSError, match="close failed"):
        await pool.aclose()
    assert [w.closed for w in made] == [True, True]
    assert [w.ended for w in made] == [i != failing for i in range(2)]


async def test_a_render_process_that_ignores_its_close_is_killed_while_the_loop_runs(
        caplog: pytest.LogCaptureFixture) -> None:
    from arm_async._core import render
    from arm_async.scene import load_scene

    worker = render.ProcessRenderer(load_scene("simple_arm"), CameraConfig())
    ours, theirs = socket.socketpair()
    worker._sock = ours
    worker._proc = proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)"], stdin=theirs)  # type: ignore[assignment]  # noqa: ASYNC220
    theirs.close()
    caplog.set_level(logging.WARNING, "arm_async")
    async with probe() as late:
        start = time.perf_counter()
        if hasattr(worker, "aclose"):
            await worker.aclose()
        else:  # the close of old, which waits on the loop's thread
            worker.close()
        took = time.perf_counter() - start
    assert max(late) < LATE, max(late)  # the loop ran on meanwhile
    assert proc.poll() == -signal.SIGKILL  # killed, and reaped
    bound = getattr(render, "EXIT_WAIT", 1.0)
    assert bound <= took < bound + 1.0, took
    assert any("did not exit" in r.getMessage() and "killed" in r.getMessage() for r in caplog.records)


# -- Zenoh sessions -----------------------------------------------------------------------------

async def test_connecting_to_a_peer_that_never_answers_leaves_the_loop_running() -> None:
    pytest.importorskip("zenoh")
    from arm_async import ConnectionLost
    from arm_async.remote import connect

    mute = socket.socket()  # accepts the TCP connection (the kernel does), never says a word
    mute.bind(("127.0.0.1", 0))
    mute.listen(8)
    try:
        async with probe() as late:
            start = time.perf_counter()
            with pytest.raises(ConnectionLost):
                async with connect(f"tcp/127.0.0.1:{mute.getsockname()[1]}"):
                    pass
            took = time.perf_counter() - start
    finally:
        mute.close()
    assert took >= 1.5, took  # Zenoh's open_timeout (2 s) did run: on another thread
    assert max(late) < LATE, max(late)


PEER = """
import sys, time, zenoh
from arm_async.remote import _zenoh
s = zenoh.open(_zenoh.session_config("peer", listen=[sys.argv[1]]))
print("up", flush=True)
time.sleep(600)
"""


async def test_closing_a_session_whose_peer_froze_is_bounded_and_leaves_the_loop_running(
        caplog: pytest.LogCaptureFixture) -> None:
    zenoh = pytest.importorskip("zenoh")
    from arm_async.remote import _zenoh

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        ep = f"tcp/127.0.0.1:{s.getsockname()[1]}"
    peer = subprocess.Popen([sys.executable, "-c", PEER, ep], stdout=subprocess.PIPE, text=True)  # noqa: ASYNC220 - before the probe
    try:
        assert peer.stdout is not None and peer.stdout.readline().strip() == "up"
        session = zenoh.open(_zenoh.session_config("client", connect=[ep]))
        publisher = session.declare_publisher("frozen/data")
        os.kill(peer.pid, signal.SIGSTOP)  # frozen, with data in flight: Session.close waits ~10 s
        for _ in range(50):
            publisher.put(b"x" * 100_000)
        caplog.set_level(logging.WARNING, "arm_async.remote")
        async with probe() as late:
            start = time.perf_counter()
            if hasattr(_zenoh, "aclose_session"):
                done = await _zenoh.aclose_session(session)
            else:  # the close of old, which waits on the loop's thread
                _zenoh.close_session(session)
                done = True
            took = time.perf_counter() - start
    finally:
        peer.kill()
        peer.wait()
        if peer.stdout is not None:
            peer.stdout.close()
    assert max(late) < LATE, max(late)  # the loop ran on meanwhile
    assert took < getattr(_zenoh, "CLOSE_WAIT", 3.0) + 0.5, took
    if not done:
        assert any("did not close" in r.getMessage() for r in caplog.records)





async def test_the_router_opens_and_closes_its_session_off_the_loops_thread(monkeypatch) -> None:
    """``arm-async router``: a close that blocks (a frozen peer) runs on another thread, and the
    loop goes on meanwhile."""
    import argparse
    import threading

    pytest.importorskip("zenoh")
    from arm_async.remote import _zenoh
    from arm_async.remote.commands import _serving

    closed_on: list[str] = []
    opened_on: list[str] = []
    real_close, real_open = _zenoh.close_session, _zenoh.open_session

    def slow_open(conf: Any, failure: Any) -> Any:
        opened_on.append(threading.current_thread().name)
        time.sleep(0.5)  # (blocking, as zenoh.open with a peer that never answers)
        return real_open(conf, failure)

    def slow_close(session: Any) -> None:
        closed_on.append(threading.current_thread().name)
        time.sleep(1.0)  # (blocking, as Session.close with a frozen peer)
        real_close(session)

    async def no_signal(*args: Any) -> None:
        await anyio.sleep(0.05)

    monkeypatch.setattr(_zenoh, "close_session", slow_close)
    monkeypatch.setattr(_zenoh, "open_session", slow_open)
    monkeypatch.setattr(_serving, "_until_signal", no_signal)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        ep = f"tcp/127.0.0.1:{s.getsockname()[1]}"
    args = argparse.Namespace(listen=[ep], zenoh_config=None)
    async with probe() as late:
        assert await _serving.run_router(args) == 0
    assert closed_on and closed_on[0] != threading.main_thread().name, closed_on
    assert opened_on and opened_on[0] != threading.main_thread().name, opened_on
    assert max(late) < LATE, max(late)
