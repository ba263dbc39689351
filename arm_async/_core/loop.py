"""The stepping task: the only code that touches ``MjData``; this module holds its loop.

It advances physics in batches of control ticks. Each tick it steps the reference (the motion
envelope's ruckig stepper), writes the servo setpoints and calls ``mj_step`` (``servo``). At each
tick boundary between batches it applies what other tasks asked for (``requests``: ``call_in_sim``
calls, goals, commands, cancels), then, after the batch, publishes joint states, feedback and
frames, supervises the goal and wakes sim-time sleepers. Other tasks reach it only through
synchronous, non-blocking calls that queue a request; the request applies at the next tick boundary.

Pacing (``pacing``). In realtime mode each batch waits for the wall clock; a request that arrives
meanwhile wakes the stepping task (``wake``), so it applies at once, at the tick boundary reached,
before the next control tick is stepped; then the wait goes on to the same deadline. In fast mode
the physics advances only while every other task is blocked (``settle``), which makes fast mode
deterministic.

``Core`` holds one owner per job and runs them in this order; it owns the physics' health itself
(the finiteness check after each batch and each call, and the ``SimulationError`` it raises).
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import anyio
import anyio.abc
import anyio.lowlevel

from ..camera import CameraConfig
from ..errors import ArmClosed, SimulationError
from ..events import Observer
from ..keep_out import KeepOut
from ..params import Params
from ..scene import Scene
from .camera_feed import Camera
from .clearance import Clearance
from .clock import SimClock
from .envelope import Envelope
from .follower import Follower
from .guard import Guard, margin_of
from .joint_states import JointStates
from .observers import Observers
from .pacing import Pacing, Statistics
from .physics import Physics
from .requests import Requests
from .servo import Servos
from .supervisor import Supervisor
from .wake import LiveParams, Waker

__all__ = ("MAX_ROUNDS", "Core")

log = logging.getLogger("arm_async.arm_mover")

#: Rounds of request → reply at one tick boundary before the physics goes on regardless.
MAX_ROUNDS = 8


class Core:
    """Owner of ``MjData``; see the module docstring. Created and run by ``open_arm``; holds one
    owner per job (``requests``, ``pacing``, ``servos``, ``observers``, ``supervisor``, ...)."""

    def __init__(
        self,
        scene: Scene,
        *,
        params: Params,
        realtime: bool,
        camera: CameraConfig | None,
        start: tuple[float, ...] | None,
        keep_out: tuple[KeepOut, ...] = (),
    ) -> None:
        self.scene = scene
        self.model = scene.model
        self.physics = Physics(scene, start)
        self.data = self.physics.data
        self.params = params
        self.realtime = realtime
        self._waker = Waker()
        if isinstance(params, LiveParams):
            params.on_change = self._waker.wake  # a command follows the new limits from the next tick
        self.clock = SimClock(scene.timestep)
        data, q0 = self.data, self.physics.start
        self.servos = Servos(scene, data, q0)
        self.keep_out = keep_out  # rule 8: the checker on its own model and MjData, and the guard of every plan
        self.guard = Guard(Clearance(scene, keep_out, q0, margin_of(params.snapshot())), self.clock.dt,
                           margin_of(params.snapshot()))
        self.envelope = Envelope(params.snapshot().limits, self.clock.dt, q0, self.guard)
        self.joint_states = JointStates(scene, data)
        self.camera = Camera(scene, camera)
        self.observers = Observers()
        self.supervisor = Supervisor(self.clock, self.envelope, self.physics.measured, self.observers.emit,
                                     self._waker.wake, self.observers.notify_rejection)
        self.follower = Follower(self.clock.dt)
        self.requests = Requests(self.clock, params, self.envelope, self.supervisor, self.follower,
                                 check_open=self.check_open, wake=self._waker.wake, emit=self.observers.emit)
        self.pacing = Pacing(self.clock, realtime)
        self.fault: SimulationError | None = None
        self._closing = False
        self._running = False
        self._stopped = anyio.Event()
        self._go = anyio.Event()
        self._crash: BaseException | None = None

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return self.clock.dt

    @property
    def time(self) -> float:
        """Sim time [s]."""
        return self.clock.time

    @property
    def crashed(self) -> bool:
        """Whether the stepping task failed (an observer raised, or a bug)."""
        return self._crash is not None

    @property
    def closed(self) -> bool:
        """Whether the arm stopped (or is stopping) stepping."""
        return self._closing or self._stopped.is_set()

    def check_open(self) -> None:
        """Raise the fault, or ``ArmClosed``, when the arm can take no more requests."""
        if self.fault is not None:
            raise self.fault
        if self._crash is not None:
            raise ArmClosed(f"the stepping task failed: {self._crash!r}")
        if self.closed:
            raise ArmClosed("the arm is closed: its open_arm block has ended")

    async def sleep_until(self, tick: int) -> None:
        """Wait until the control tick ``tick`` has been stepped."""
        self.check_open()
        await self.clock.sleep_until(tick)

    def add_observer(self, observer: Observer) -> Callable[[], None]:
        """Attach ``observer`` from now on; returns the function that detaches it."""
        self.check_open()
        return self.observers.add(observer, self.clock.tick, self.envelope.state, self.params.snapshot())

    def statistics(self) -> Statistics:
        """What the stepping task has done so far."""
        return self.pacing.statistics(self.camera, self.follower.errors, self.follower.collision_brakes)  # rule 8

    # -- the task --------------------------------------------------------------------------------

    def start_camera(self) -> None:
        """Create the renderer (on the event loop's thread, where it will be used); may raise
        ``RenderError``. Synchronous, so a failure reaches ``open_arm``'s caller unwrapped."""
        self.camera.start(self.realtime)

    def go(self) -> None:
        """Let the stepping loop begin (the block's body starts at sim time 0)."""
        self._go.set()

    async def shutdown(self) -> None:
        """Cancel every goal, brake to a stop, stop stepping (idempotent)."""
        self._closing = True
        self.camera.stop()  # the frames end with the block: never wait for a renderer to close
        self._go.set()
        self._waker.wake()
        if self._running:
            await self._stopped.wait()

    async def run(self, *, task_status: anyio.abc.TaskStatus[None] = anyio.TASK_STATUS_IGNORED) -> None:
        """Step until ``shutdown`` (or a fault); ``start_camera`` must have run first."""
        try:
            self._running = True
            task_status.started()
            await self._go.wait()  # open_arm lets the physics start when its block begins
            # Shielded: only shutdown() ends the loop, so leaving open_arm through a cancellation
            # still brakes the arm before the physics stops.
            with anyio.CancelScope(shield=True), self.pacing.conducted():
                await self._loop()
        except BaseException as exc:
            self._crash = exc
            raise
        finally:
            self._close()

    async def _loop(self) -> None:
        pacing, realtime, waker, camera = self.pacing, self.realtime, self._waker, self.camera
        dt = self.clock.dt
        pacing.anchor()
        while True:
            if realtime:
                wait = pacing.wait()
                if wait <= 0:
                    await anyio.lowlevel.checkpoint()
                while wait > 0 and await waker.sleep(wait):  # woken: apply now, then sleep on
                    await self._rounds()
                    if self.fault is not None or (self._closing and not self.supervisor.busy
                                                  and self.envelope.stepper.done):
                        break
                    wait = pacing.wait()
            else:
                if pacing.paced is not None:
                    await pacing.sleep_paced()
                if not pacing.still_settled():
                    await pacing.settle()
            await self._rounds()
            if self.fault is not None:
                return
            if self._closing:
                self.camera.end()  # the frames stream ends when the block does (reaped in _close)
                if not self.supervisor.busy and self.envelope.stepper.done:
                    return
            if realtime:
                pacing.record()
            tick = self.clock.tick
            ends = (self.joint_states.next_tick(tick), self.clock.next_tick, self.supervisor.next_tick,
                    self.follower.next_tick)
            self.servos.advance(pacing.batch_size(ends, camera), self.envelope.stepper, self.observers.members,
                                self.clock)
            pacing.batches += 1
            if camera.working:
                if not realtime and camera.blocked(self.clock.tick):
                    await camera.wait_slot(self.clock.tick)  # the worker has its hands full
                    pacing.unsettle()  # others may have run meanwhile
                camera.snapshot(self.clock.tick, dt, self.data)
                if not realtime and camera.owed(self.clock.tick):
                    await camera.wait_owed(self.clock.tick)  # a frame due now is still rendering
                    pacing.unsettle()
            self._after_batch()

    async def _rounds(self) -> None:
        """Apply the requests at this tick boundary, in rounds: a task woken by one round (a goal
        accepted, a call done) may ask for more at this same tick, up to ``MAX_ROUNDS``."""
        realtime, pacing = self.realtime, self.pacing
        for _ in range(MAX_ROUNDS):
            self._waker.clear()
            if not self._apply():
                break
            if realtime:
                await anyio.lowlevel.checkpoint()
            elif not pacing.still_settled():
                await pacing.settle()

    # -- at tick boundaries ------------------------------------------------------------------

    def _apply(self) -> bool:
        """Apply what other tasks asked for since the last boundary: the calls in the simulation
        here, then the goals and commands (``Requests.apply``); returns whether a waiting task was
        woken (so it may ask for more at this same tick)."""
        woke = False
        if self.fault is not None:
            return False
        for call in self.requests.take_calls():
            if self.fault is not None:  # an earlier call made the physics diverge
                call.error = self.fault
            else:
                try:
                    call.result = call.fn(self.model, self.data)
                except Exception as exc:  # noqa: BLE001 - handed back to the awaiting caller
                    call.error = exc
                if not self.physics.finite():
                    self._diverged()
            call.event.set()
            woke = True
        if self.fault is not None:
            return woke
        return self.requests.apply(self._closing) or woke

    def _after_batch(self) -> None:
        physics = self.physics
        if not physics.finite():
            self._diverged()
            return
        q, qd = physics.joints()
        tick, stamp = self.clock.tick, self.clock.time
        publish = self.joint_states.due(tick)
        if publish:
            self.joint_states.publish(stamp, q, qd, physics.effort())
        self.supervisor.supervise(q, qd, self.servos.desired, publish)
        if self.camera.working:
            self.camera.publish(tick, self.clock.dt, self.realtime)
        self.clock.wake_due()

    def _diverged(self) -> None:
        self.fault = SimulationError(
            f"the physics diverged at t={self.clock.time:.3f} s (non-finite or bad acceleration); "
            "the arm stopped stepping"
        )
        log.error("%s", self.fault, extra={"sim_time": self.clock.time})
        self.supervisor.fail(f"simulation error: {self.fault}")

    def _close(self) -> None:
        self._closing = True
        if self.fault is not None:
            error: BaseException = self.fault
        elif self._crash is not None:
            error = ArmClosed(f"the stepping task failed: {self._crash!r}")
        else:
            error = ArmClosed("the arm closed before this moment came")
        self.requests.close(error)
        self.clock.close(error)
        self.joint_states.topic.close()
        try:
            self.camera.close()
        finally:  # whatever happens to the renderer, the arm is closed and nobody waits for it
            self._running = False
            self._stopped.set()
