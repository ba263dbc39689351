"""The render worker as a thread of this process, measured by figure 2b against the default, a
render process (``arm_async._core.render``).

A thread is cheaper to start, but its Python parts compete for the GIL with the stepping task.
``fig_camera_designs`` swaps it in through ``arm_async._core.camera_feed.RENDERER``; nothing else
uses it.
"""

from __future__ import annotations

import copy
import logging
import os
import queue
import subprocess
import threading
from collections import deque

import anyio
import numpy as np

from .._core.render import SLOTS, STATE, _failed, _until
from .._mujoco import mujoco
from ..camera import CameraConfig, Renderer
from ..errors import RenderError
from ..scene import Scene

__all__ = ("THREAD_JOIN", "ThreadRenderer")

log = logging.getLogger("arm_async")

#: How long [s] ``close`` waits for a render thread to finish its frame before leaving it.
THREAD_JOIN = 5.0


class _Signal:
    """A self-pipe: a worker writes a byte per event; the stepping task waits on it with
    ``anyio.wait_readable`` (both backends) and drains it without blocking."""

    __slots__ = ("r", "w")

    def __init__(self) -> None:
        self.r, self.w = os.pipe()
        os.set_blocking(self.r, False)

    def drain(self) -> None:
        try:
            while os.read(self.r, 4096):
                pass
        except BlockingIOError:
            pass

    def close(self) -> None:
        for fd in (self.r, self.w):
            try:
                os.close(fd)
            except OSError:
                pass


class ThreadRenderer:
    """A render thread: creates its GL context and draws on that thread only.

    A drop-in for ``arm_async._core.camera_feed.RENDERER`` (``make_renderer``'s signature).
    """

    def __init__(self, scene: Scene, config: CameraConfig, *, realtime: bool = False) -> None:
        """``realtime`` is taken for ``make_renderer``'s signature and unused: the thread shares
        this process's CPUs whatever the mode."""
        self._scene = scene
        self._config = config
        self._jobs: queue.SimpleQueue[tuple[int, np.ndarray] | None] = queue.SimpleQueue()
        self._done: deque[tuple[int, np.ndarray]] = deque()
        self._signal = _Signal()
        self._busy = 0
        self._thread: threading.Thread | None = None
        self._ending: threading.Thread | None = None  # closed, maybe still drawing its last frame
        self.error: RenderError | None = None

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="arm_async renderer", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        model = copy.copy(self._scene.model)  # the renderer adjusts its model: never the arm's
        data = mujoco.MjData(model)
        renderer = None
        try:
            renderer = Renderer(model, self._config, self._scene.name)
            while (job := self._jobs.get()) is not None:
                seq, state = job
                mujoco.mj_setState(model, data, state, STATE)
                mujoco.mj_fwdKinematics(model, data)  # what a picture needs: no dynamics, no contacts
                self._done.append((seq, renderer.render(data)))
                os.write(self._signal.w, b".")
        except BaseException as exc:  # noqa: BLE001 - reported to the stepping task, never lost
            self.error = exc if isinstance(exc, RenderError) else _failed(f"{type(exc).__name__}: {exc}")
            try:
                os.write(self._signal.w, b"!")
            except OSError:
                pass
        finally:
            if renderer is not None:
                renderer.close()

    @property
    def full(self) -> bool:
        return self._busy >= SLOTS

    @property
    def processes(self) -> list[subprocess.Popen[bytes]]:
        return []

    def submit(self, seq: int, state: np.ndarray) -> bool:
        if self.error is not None or self._busy >= SLOTS:
            return False
        self._busy += 1
        self._jobs.put((seq, state))
        return True

    def collect(self) -> list[tuple[int, np.ndarray]]:
        self._signal.drain()
        out = []
        while self._done:
            out.append(self._done.popleft())
        self._busy -= len(out)
        return out

    async def wait(self, seq: int) -> None:
        await anyio.wait_readable(self._signal.r)

    def close(self, kill: bool = False) -> None:
        thread, self._thread = self._thread, None
        if thread is not None:
            self._jobs.put(None)  # it ends after its frame (a hung thread cannot be killed)
            self._ending = thread
        elif self._ending is None:
            self._signal.close()

    async def aclose(self) -> None:
        self.close()
        thread, self._ending = self._ending, None
        if thread is None:
            return
        if await _until(lambda: not thread.is_alive(), THREAD_JOIN):
            self._signal.close()
        else:
            log.warning("the render thread did not finish its frame in %g s; left to end", THREAD_JOIN)
