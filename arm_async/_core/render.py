"""Rendering off the control path: the camera's images are drawn by a worker, never by the
stepping task.

The stepping task hands the worker a snapshot of the state at a frame's tick (``mj_getState`` of
the positions and mocap poses: a few hundred bytes) and goes on stepping; the worker, which owns
its own ``MjModel``/``MjData`` copy and GL context, sets that state, draws it and hands the image
back. The worker is ``ProcessRenderer``: a child process (``python -m arm_async._render_worker``)
fed over a socket pair, images in shared memory. It shares nothing with the control loop, not even
the GIL. (The benchmark's figure 2b measures it against a render thread of this process,
``arm_async.bench.render_thread.ThreadRenderer``, which is cheaper to start but whose Python parts
compete for the GIL with the stepping task.)

A worker (``FrameRenderer``) exposes a synchronous, non-blocking face to the stepping task
(``submit``, ``collect``) plus one awaitable (``wait``) for when fast mode must wait for a frame;
and ``error`` once the worker has failed or died.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import socket
import struct
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from multiprocessing import shared_memory
from typing import Protocol

import anyio
import numpy as np

from .._mujoco import mujoco
from ..camera import CameraConfig
from ..errors import RenderError
from ..scene import Scene

__all__ = ("FAST_WORKERS", "POOL_AFTER", "STATE", "FrameRenderer", "ProcessRenderer", "RendererPool", "make_renderer")

log = logging.getLogger("arm_async")

#: What a frame's snapshot holds: everything that moves what the camera sees.
STATE = int(mujoco.mjtState.mjSTATE_QPOS | mujoco.mjtState.mjSTATE_MOCAP_POS | mujoco.mjtState.mjSTATE_MOCAP_QUAT)
#: Frames a worker may have in hand at once (rendering or done but not yet collected).
SLOTS = 4
#: How long [s] a render process whose socket closed is given to exit, for its exit code.
DEATH_WAIT = 0.2
#: Longest wait [wall s] for a render process to exit once its socket is closed, before it is killed.
EXIT_WAIT = 1.0
#: Render processes of a fast-mode camera that streams (1: one process, as in realtime).
FAST_WORKERS = 2
#: Frames the first fast-mode worker draws before the others start: an arm that looks briefly
#: (most tests) never pays for their start (about 0.3 s of CPU each).
POOL_AFTER = 30


class FrameRenderer(Protocol):
    """What the stepping task needs from a worker."""

    error: RenderError | None

    def start(self) -> None: ...
    @property
    def full(self) -> bool:
        """Whether ``SLOTS`` frames are in hand (``submit`` would refuse one)."""
        ...
    @property
    def processes(self) -> list[subprocess.Popen[bytes]]:
        """The render processes running (none for a thread)."""
        ...
    def submit(self, seq: int, state: np.ndarray) -> bool: ...
    def collect(self) -> list[tuple[int, np.ndarray]]: ...
    async def wait(self, seq: int) -> None: ...
    def close(self, kill: bool = False) -> None:
        """Stop the worker, never waiting for it; ``kill``: at once, without letting it finish (it
        stopped answering)."""
        ...
    async def aclose(self) -> None:
        """``close``, then wait (bounded, the loop going on) for the worker to end: a process that
        does not exit in time is killed, and both are logged."""
        ...


async def _until(done: Callable[[], bool], bound: float) -> bool:
    """Poll ``done()`` from the event loop for ``bound`` [wall s] at most; returns its last answer."""
    end = time.monotonic() + bound
    pause = 0.001
    while not done():
        if time.monotonic() >= end:
            return False
        await anyio.sleep(pause)
        pause = min(pause * 2, 0.02)
    return True


async def _reap(proc: subprocess.Popen[bytes]) -> None:
    """Wait for ``proc`` to exit (``EXIT_WAIT``), kill it if it does not, and reap it."""
    if await _until(lambda: proc.poll() is not None, EXIT_WAIT):
        return
    log.warning("the render process %d did not exit within %g s of its close: killed", proc.pid, EXIT_WAIT)
    proc.kill()
    if not await _until(lambda: proc.poll() is not None, EXIT_WAIT):  # stuck in the kernel (a GPU driver)
        log.warning("the render process %d did not exit after SIGKILL; left behind", proc.pid)


def make_renderer(scene: Scene, config: CameraConfig, *, realtime: bool) -> FrameRenderer:
    """The render worker for ``scene``'s camera: render processes.

    In realtime mode a process worker draws single-threaded (llvmpipe's ``LP_NUM_THREADS=0``, unless
    the user set it) and stays on the last CPU, so the control loop has the others to itself. In
    fast mode the arm waits for its frames anyway: the workers may use every core, and a camera
    that streams draws with ``FAST_WORKERS`` processes side by side (``RendererPool``).
    """
    cpus = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else [0]
    if realtime or len(cpus) < 2 or FAST_WORKERS < 2:
        return ProcessRenderer(scene, config, cpus[-1] if realtime and len(cpus) > 1 else None, single=realtime)
    return RendererPool(lambda: ProcessRenderer(scene, config), FAST_WORKERS)


def _failed(why: str) -> RenderError:
    return RenderError(
        f"the camera renderer stopped: {why}. The arm runs on without images; open it with "
        "camera=False (CLI: --no-camera) if this machine cannot render"
    )


# -- the process -----------------------------------------------------------------------------------

_JOB = struct.Struct("<iI")  # seq, slot
_DONE = struct.Struct("<ciI")  # b"d" done / b"r" ready / b"e" error, seq, slot


class ProcessRenderer:
    """A render process: a socket pair for jobs and replies, shared memory for the images."""

    def __init__(self, scene: Scene, config: CameraConfig, cpu: int | None = None, single: bool = False) -> None:
        self._scene = scene
        self._config = config
        self._cpu = cpu
        self._single = single
        self._frame_bytes = config.width * config.height * 3
        self._shm: shared_memory.SharedMemory | None = None
        self._sock: socket.socket | None = None
        self._proc: subprocess.Popen[bytes] | None = None
        self._ending: list[subprocess.Popen[bytes]] = []  # closed, not yet reaped
        self._free = list(range(SLOTS))
        self._slot_of: dict[int, int] = {}
        self._buffer = b""
        self._state_size = 0
        self._model_path: str | None = None
        self.ready = False
        """Whether the worker has made its GL context and waits for frames."""
        self.drawn = 0
        """Frames it has handed back."""
        self.error: RenderError | None = None

    @property
    def full(self) -> bool:
        return not self._free

    @property
    def processes(self) -> list[subprocess.Popen[bytes]]:
        return [] if self._proc is None else [self._proc]

    @property
    def in_hand(self) -> int:
        """Frames sent and not yet collected."""
        return SLOTS - len(self._free)

    def start(self) -> None:
        try:
            self._spawn()
        except BaseException:
            self.close()  # nothing half-made outlives a failed start (shared memory, a socket)
            raise

    def _spawn(self) -> None:
        model = self._scene.model
        # Realtime: one thread on one CPU. llvmpipe draws in the calling thread (no rasteriser
        # threads) and the process stays on its CPU. Measured here (2 vCPUs): a 30 Hz render load
        # left on both CPUs raises a bare event loop's timer lateness p99 from 1.3 to 4 ms; pinned
        # and single-threaded it leaves it at 1.3 ms.
        env = dict(os.environ)
        if self._single:
            env.setdefault("LP_NUM_THREADS", "0")  # the user's choice wins
        pin = self._cpu
        self._state_size = mujoco.mj_stateSize(model, STATE)
        self._shm = shared_memory.SharedMemory(create=True, size=SLOTS * self._frame_bytes)
        ours, theirs = socket.socketpair()
        ours.setblocking(False)
        self._sock = ours
        with tempfile.NamedTemporaryFile(suffix=".mjb", delete=False) as f:
            path = self._model_path = f.name  # the worker deletes it once loaded; close() if not
        mujoco.mj_saveModel(model, path, None)  # the compiled model, meshes and all
        settings = json.dumps({
            "model": path, "shm": self._shm.name, "slots": SLOTS, "fd": theirs.fileno(),
            "state": STATE, "state_size": self._state_size, "camera": _config_dict(self._config),
            "scene": self._scene.name,
            "pin": pin,
        })
        try:
            self._proc = subprocess.Popen(
                [sys.executable, "-m", "arm_async._render_worker", settings],
                pass_fds=(theirs.fileno(),), env=env, stdin=subprocess.DEVNULL,
            )
        finally:
            theirs.close()

    def submit(self, seq: int, state: np.ndarray) -> bool:
        if self.error is not None or not self._free or self._sock is None:
            return False
        slot = self._free.pop()
        self._slot_of[seq] = slot
        job = _JOB.pack(seq, slot) + state.tobytes()
        try:
            sent = self._sock.send(job)
        except (BlockingIOError, OSError) as exc:
            self._die(f"the render process stopped taking frames ({exc})")
            return False
        if sent != len(job):  # at most SLOTS small jobs are in flight: the socket buffer holds them
            self._die(f"the render process stopped taking frames (sent {sent} of {len(job)} bytes)")
            return False
        return True

    def _die(self, why: str) -> None:
        if self.error is None:
            code = None
            if self._proc is not None:  # its socket has just closed: give it a moment to be reaped
                with contextlib.suppress(subprocess.TimeoutExpired):
                    code = self._proc.wait(timeout=DEATH_WAIT)
            self.error = _failed(why if code is None else f"{why} (exit code {code})")

    def collect(self) -> list[tuple[int, np.ndarray]]:
        if self._sock is None:
            return []
        ended = False  # the worker closed its end: everything it sent is in the buffer
        try:
            while chunk := self._sock.recv(65536):
                self._buffer += chunk
            ended = True
            self._die("the render process died")
        except BlockingIOError:
            pass
        except OSError as exc:
            ended = True
            self._die(f"the render process died ({exc.strerror})")
        out = []
        size = _DONE.size
        while len(self._buffer) >= size:
            kind, seq, slot = _DONE.unpack_from(self._buffer)
            if kind == b"e" and not ended:
                break  # its message is whole once the worker has exited (it closes its end then)
            self._buffer = self._buffer[size:]
            if kind == b"e":
                message = self._buffer.decode(errors="replace")
                self._buffer = b""
                self.error = message and RenderError(message) or _failed("the render process failed")
                break
            if kind == b"r":
                self.ready = True
            elif kind == b"d":
                assert self._shm is not None and self._shm.buf is not None  # None only once closed
                start = slot * self._frame_bytes
                raw = np.frombuffer(self._shm.buf, np.uint8, self._frame_bytes, start)
                # The copy flips the rows (the worker leaves them as OpenGL reads them): one pass
                # here, while the worker draws the next frame, instead of one more in the worker.
                image = np.flipud(raw.reshape(self._config.height, self._config.width, 3)).copy()
                image.setflags(write=False)
                self._free.append(self._slot_of.pop(seq))
                self.drawn += 1
                out.append((seq, image))
        return out

    async def wait(self, seq: int) -> None:
        assert self._sock is not None
        await anyio.wait_readable(self._sock)

    async def aclose(self) -> None:
        self.close()
        ending, self._ending = self._ending, []
        for proc in ending:
            await _reap(proc)

    def close(self, kill: bool = False) -> None:
        sock, self._sock = self._sock, None
        if sock is not None:
            sock.close()  # the worker reads EOF and exits (at once: it skips the GL teardown)
        proc, self._proc = self._proc, None
        if proc is not None:
            if kill:
                proc.kill()
            self._ending.append(proc)  # reaped by aclose (else by subprocess, later)
        path, self._model_path = self._model_path, None
        if path is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(path)  # the worker died before loading it
        shm, self._shm = self._shm, None
        if shm is not None:
            shm.close()
            try:
                shm.unlink()
            except FileNotFoundError:
                pass


class RendererPool:
    """Render processes of one fast-mode camera, each drawing whole frames, side by side.

    With the default latency two frames are in flight (the next one goes to the renderer as the
    last one is due), so two processes keep both CPUs of a small machine drawing where one leaves
    gaps (llvmpipe's single-threaded part of a frame). The first process starts with the camera;
    the others once it has drawn ``POOL_AFTER`` frames, and get frames once they are ready. A frame
    goes to the ready worker with the fewest in hand. Every worker draws the same compiled model
    with the same settings, so which one draws a frame changes no pixel: fast mode stays
    deterministic. The first failure of any worker is the pool's (``error``).
    """

    def __init__(self, make: Callable[[], ProcessRenderer], size: int) -> None:
        self._make = make
        self._size = size
        self._workers: list[ProcessRenderer] = []
        self._holder: dict[int, ProcessRenderer] = {}  # seq -> the worker drawing it
        self._closed: list[ProcessRenderer] = []  # closed, not yet reaped
        self._drawn = 0
        self.error: RenderError | None = None

    def start(self) -> None:
        self._add()

    def _add(self) -> None:
        worker = self._make()
        self._workers.append(worker)
        worker.start()

    @property
    def processes(self) -> list[subprocess.Popen[bytes]]:
        return [proc for worker in self._workers for proc in worker.processes]

    def _usable(self) -> list[ProcessRenderer]:
        ready = [w for w in self._workers if w.ready]
        return ready or self._workers[:1]  # (before any is ready, frames queue at the first)

    @property
    def full(self) -> bool:
        return all(w.full for w in self._usable())

    def submit(self, seq: int, state: np.ndarray) -> bool:
        if self.error is not None:
            return False
        if len(self._workers) < self._size and self._drawn >= POOL_AFTER:
            try:
                self._add()
            except Exception as exc:  # noqa: BLE001 - a worker that cannot start ends the frames
                self.error = _failed(f"another render process could not start ({type(exc).__name__}: {exc})")
                return False
        free = [w for w in self._usable() if not w.full]
        if not free:
            return False
        worker = min(free, key=lambda w: w.in_hand)
        if not worker.submit(seq, state):
            self.error = worker.error or _failed("a render process refused a frame")
            return False
        self._holder[seq] = worker
        return True

    def collect(self) -> list[tuple[int, np.ndarray]]:
        out = []
        for worker in self._workers:
            out.extend(worker.collect())
            if worker.error is not None and self.error is None:
                self.error = worker.error
        for seq, _ in out:
            self._holder.pop(seq, None)
        self._drawn += len(out)
        return out

    async def wait(self, seq: int) -> None:
        worker = self._holder.get(seq) or next(iter(self._holder.values()), None) or self._workers[0]
        await worker.wait(seq)

    def close(self, kill: bool = False) -> None:
        """Close every worker, even when one fails to (the first failure is raised after all)."""
        workers, self._workers = self._workers, []
        self._closed.extend(workers)
        errors = []
        for worker in workers:  # one that is still starting has nothing to finish: kill it
            try:
                worker.close(kill or not worker.ready)
            except Exception as exc:  # noqa: BLE001 - the others are closed all the same
                errors.append(exc)
        _raise_first(errors, "closing a render process")

    async def aclose(self) -> None:
        """``close``, then end every worker (bounded each); the first failure is raised after all."""
        errors = []
        try:
            self.close()
        except Exception as exc:  # noqa: BLE001 - reaped all the same
            errors.append(exc)
        closed, self._closed = self._closed, []
        for worker in closed:
            try:
                await worker.aclose()
            except Exception as exc:  # noqa: BLE001 - the others are reaped all the same
                errors.append(exc)
        _raise_first(errors, "closing a render process")


def _raise_first(errors: list[Exception], what: str) -> None:
    """Log every error but the first, then raise the first (if any)."""
    for exc in errors[1:]:
        log.error("%s also failed: %r", what, exc)
    if errors:
        raise errors[0]


def _config_dict(config: CameraConfig) -> dict[str, object]:
    return {name: getattr(config, name) for name in config.__dataclass_fields__}
