"""The camera's frames: the ``rgb_camera/image_raw`` topic and the schedule of its render worker.

At each camera period's tick with a subscriber, the stepping task snapshots the state for the
render worker (off the control path: ``arm_async._core.render``); each frame is due at its stamp
plus the camera's latency, and published from the stepping task between batches, synchronously (a
slow subscriber only loses its own oldest items, ``arm_async.topics``). A worker that stops
answering for ``RENDER_TIMEOUT`` is given up as hung: the frames end, the arm runs on.
"""

from __future__ import annotations

import logging
import subprocess
import time
from collections import deque
from collections.abc import Callable

import anyio
import numpy as np

from .._mujoco import mujoco
from ..camera import CameraConfig
from ..errors import RenderError
from ..messages import Frame
from ..scene import Scene
from ..topics import Topic
from .render import STATE, FrameRenderer, make_renderer

__all__ = ("RENDERER", "RENDER_TIMEOUT", "Camera")

log = logging.getLogger("arm_async")

#: What makes the camera's render worker, called as ``RENDERER(scene, config, realtime=...)``:
#: ``make_renderer`` (render processes; see ``arm_async._core.render``). The benchmark's figure 2b
#: swaps in a render thread (``arm_async.bench.render_thread.ThreadRenderer``) to measure both.
RENDERER: Callable[..., FrameRenderer] = make_renderer
#: Longest wall time [s] a frame may stay with the worker (fast mode: the stepping task's wait for
#: a frame or a free slot; realtime: a frame in flight) before the camera is given up as hung: the
#: worker is killed, the frames stream ends with a ``RenderError`` and the arm runs on.
RENDER_TIMEOUT = 10.0


class Camera:
    """The ``rgb_camera/image_raw`` topic, fed by a render worker off the control path.

    At each camera period's tick, if somebody subscribes, the stepping task snapshots the state and
    hands it to the worker, then steps on. A frame is published at its stamp plus the camera's
    latency: in fast mode exactly then (the stepping task waits for it only if it is not ready,
    so runs stay deterministic); in realtime mode as soon as it is ready (counted ``late`` when
    after its due time). When the worker still has ``SLOTS`` frames in hand, fast mode waits for
    one of them (every period is rendered, whatever the latency); realtime mode skips the period.
    A worker that fails, dies or stops answering (``RENDER_TIMEOUT``) ends the topic with a
    ``RenderError``; the arm runs on.
    """

    __slots__ = ("_closed", "_due", "_k", "_model", "_ready", "_scene", "_scope", "_sent", "_state", "_stopping",
                 "_worker",
                 "config", "error", "late", "latency", "next_tick", "rendered", "skipped", "topic")

    def __init__(self, scene: Scene, config: CameraConfig | None) -> None:
        self._scene = scene
        self._model = scene.model
        self.config = config
        self._worker: FrameRenderer | None = None
        self._closed: list[FrameRenderer] = []  # closed workers, not yet ended (aclose)
        self.topic: Topic[Frame] = Topic("rgb_camera/image_raw")
        self._k = 0
        self.next_tick = 0
        """The tick of the next camera period."""
        self._due: deque[tuple[int, int, int]] = deque()  # (seq, stamp tick, due tick), in order
        self._ready: dict[int, np.ndarray] = {}
        self._sent: dict[int, float] = {}  # seq -> when it went to the worker [monotonic s]
        self._state = np.empty(mujoco.mj_stateSize(scene.model, STATE))
        self.latency = None if config is None or config.latency is None else round(config.latency / scene.timestep)
        """Ticks from a frame's stamp to its delivery; None: at the next camera period's tick (one
        period, as the ticks round it), where the worker is handed the next frame just before."""
        self.rendered = 0
        """Frames rendered and published."""
        self.late = 0
        """Frames published after their due tick (realtime)."""
        self.skipped = 0
        """Camera periods not rendered because the worker was busy (realtime)."""
        self.error: RenderError | None = None
        self._scope: anyio.CancelScope | None = None  # while the stepping task waits for the worker
        self._stopping = False

    def start(self, realtime: bool) -> None:
        """Check the camera can exist (its name, the GL backend; raises ``SceneError`` /
        ``RenderError``), and start the worker, which makes its GL context on its own
        (``make_renderer``: in realtime mode single-threaded on its own CPU)."""
        if self.config is None or self._worker is not None:
            return
        self._scene.camera(self.config.name)
        from .. import _mujoco

        if _mujoco.GL_ERROR is not None:
            raise RenderError(_mujoco.GL_ERROR)
        self._worker = RENDERER(self._scene, self.config, realtime=realtime)
        self._worker.start()

    def processes(self) -> list[subprocess.Popen[bytes]]:
        """The render processes running now (for tests and diagnostics)."""
        return [] if self._worker is None else self._worker.processes

    @property
    def working(self) -> bool:
        """Whether a worker is there to take frames (started; not yet given up as hung)."""
        return self._worker is not None

    @property
    def wanted(self) -> bool:
        """Whether a batch must stop at the next camera period (somebody subscribes)."""
        return self._worker is not None and self.error is None and self.topic.subscribed

    def due_tick(self) -> int | None:
        """The tick the oldest frame in the works is due, or None."""
        return self._due[0][2] if self._due else None

    def owed(self, tick: int) -> bool:
        """Whether a frame due by ``tick`` is not ready yet (fast mode must wait for it)."""
        if (not self._due or self._due[0][2] > tick or self.error is not None or self._stopping
                or self._worker is None):
            return False
        self._collect()
        return bool(self._due) and self._due[0][2] <= tick and self._due[0][0] not in self._ready

    async def wait_owed(self, tick: int) -> None:
        """Wait (fast mode) until every frame due by ``tick`` is ready, or the worker failed."""
        while self.owed(tick):
            await self._wait()

    def blocked(self, tick: int) -> bool:
        """Whether a frame is due to be snapshot at ``tick`` but the worker has no free slot."""
        if (self._worker is None or self.error is not None or self._stopping or tick != self.next_tick
                or not self.topic.subscribed):
            return False
        if self._worker.full:
            self._collect()
        return self.error is None and self._worker is not None and self._worker.full

    async def wait_slot(self, tick: int) -> None:
        """Wait (fast mode) until the worker can take the frame of ``tick``, or it failed."""
        while self.blocked(tick):
            await self._wait()

    async def _wait(self) -> None:
        worker = self._worker
        assert worker is not None
        with anyio.move_on_after(RENDER_TIMEOUT) as scope:
            self._scope = scope
            try:
                await worker.wait(self._due[0][0] if self._due else -1)
            finally:
                self._scope = None
        if scope.cancelled_caught and not self._stopping:
            self._hung()

    def _overdue(self, seq: int) -> bool:
        """Whether frame ``seq`` went to the worker more than ``RENDER_TIMEOUT`` ago and is not back."""
        sent = self._sent.get(seq)
        return seq not in self._ready and sent is not None and time.monotonic() - sent > RENDER_TIMEOUT

    def _hung(self) -> None:
        """The worker has not answered for ``RENDER_TIMEOUT``: end the frames, kill the worker."""
        worker, self._worker = self._worker, None
        self._fail(RenderError(
            f"the camera renderer stopped answering: no frame for {RENDER_TIMEOUT:g} s of wall time, "
            "so it was stopped. The arm runs on without images; open it with camera=False "
            "(CLI: --no-camera) if this machine cannot render"))
        if worker is not None:
            self._closed.append(worker)
            worker.close(kill=True)

    def _collect(self) -> None:
        worker = self._worker
        if worker is None:
            return
        for seq, image in worker.collect():
            self._ready[seq] = image
        if worker.error is not None and self.error is None:
            self._fail(worker.error)

    def _fail(self, error: RenderError) -> None:
        self.error = error
        self._forget()
        self.topic.close(error)

    def _forget(self) -> None:
        self._due.clear()
        self._ready.clear()
        self._sent.clear()

    def snapshot(self, tick: int, dt: float, data: mujoco.MjData) -> None:
        """At a camera period's tick with a subscriber, hand the worker the state of this tick
        (first thing after the batch, so the worker draws it while the stepping task goes on)."""
        if self._worker is None or self.error is not None or tick < self.next_tick:
            return
        assert self.config is not None
        k, period_tick = self._k, self.next_tick
        rate = self.config.rate
        while self.next_tick <= tick:
            self._k += 1
            self.next_tick = round(self._k / (rate * dt))
        if self.topic.subscribed and tick == period_tick:
            mujoco.mj_getState(self._model, data, self._state, STATE)
            if self._worker.submit(k, self._state.copy()):
                self._due.append((k, tick, self.next_tick if self.latency is None else tick + self.latency))
                self._sent[k] = time.monotonic()
            else:
                self.skipped += 1

    def publish(self, tick: int, dt: float, realtime: bool) -> None:
        """Publish the frames due by ``tick`` (fast mode) or ready (realtime mode)."""
        if self._worker is None or self.error is not None:
            return
        self._collect()
        due, ready = self._due, self._ready
        while due and self.error is None:
            seq, stamp, due_tick = due[0]
            if seq not in ready or (not realtime and due_tick > tick):
                break
            due.popleft()
            self._sent.pop(seq, None)
            if tick > due_tick:
                self.late += 1
            self.rendered += 1
            self.topic.publish(Frame(stamp=stamp * dt, seq=seq, image=ready.pop(seq)))
        if realtime and due and self._overdue(due[0][0]):
            self._hung()  # realtime never waits for the worker: notice here that it stopped answering

    def stop(self) -> None:
        """The arm is closing: wait for the worker no more (synchronous; from any task)."""
        self._stopping = True
        if self._scope is not None:
            self._scope.cancel()

    def end(self) -> None:
        """The arm is closing: end the topic and render no more (the worker is reaped by ``close``)."""
        self.stop()
        self._forget()
        if not self.topic.closed:
            self.topic.close()

    def close(self) -> None:
        """Stop the worker and end the topic (idempotent; never waits: ``aclose`` does)."""
        self.end()
        worker, self._worker = self._worker, None
        if worker is not None:
            self._closed.append(worker)
            worker.close()

    async def aclose(self) -> None:
        """``close``, then wait for every closed worker to end, bounded (a render process that does
        not exit in time is killed, and logged); the loop goes on meanwhile (idempotent)."""
        self.close()
        closed, self._closed = self._closed, []
        for worker in closed:
            try:
                await worker.aclose()
            except Exception as exc:  # noqa: BLE001 - reported; every worker is ended all the same
                log.error("closing the camera's renderer failed: %r", exc)

