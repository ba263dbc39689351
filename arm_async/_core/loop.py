"""The stepping task: the only code that touches ``MjData``.

It advances physics in batches of control ticks. Each tick it steps the reference (the motion
envelope's ruckig stepper), writes the servo setpoints and calls ``mj_step``. At each tick boundary
between batches it applies what other tasks asked for (``call_in_sim`` calls, goals, commands,
cancels), then, after the batch, publishes joint states, feedback and frames, supervises the goal
and wakes sim-time sleepers. Other tasks reach it only through synchronous, non-blocking calls
that queue a request; the request applies at the next tick boundary.

Pacing. In realtime mode each batch waits for the wall clock; a request that arrives meanwhile
wakes the stepping task (``wake``), so it applies at once, at the tick boundary reached, before the
next control tick is stepped; then the wait goes on to the same deadline. In fast mode the physics
advances only while every other task is blocked (``settle``), which makes fast mode deterministic.
"""

from __future__ import annotations

import enum
import logging
import math
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import anyio
import anyio.abc
import anyio.lowlevel
import numpy as np

from .._mujoco import mujoco
from ..camera import CameraConfig
from ..errors import ArmClosed, SimulationError
from ..events import Cause, GoalChanged, GoalRequested, Observer, PlanStarted
from ..keep_out import KeepOut
from ..params import Params
from ..scene import Scene
from .clearance import Clearance
from .clock import SimClock
from .envelope import Envelope
from .follower import Follower
from .guard import Guard, margin_of
from .publishers import Camera, JointStates
from .settle import YIELD_EVERY, conductor, runnable_probe
from .supervisor import GoalRequest, Supervisor
from .wake import LiveParams, Waker

__all__ = ("FAST_BATCH", "MAX_CATCH_UP", "REALTIME_BATCH", "Core", "Statistics")

log = logging.getLogger("arm_async.arm_mover")

#: Longest batch of control ticks between two tick boundaries, fast and realtime.
FAST_BATCH = 20
REALTIME_BATCH = 5
#: How far behind the wall clock realtime pacing may fall before it gives up catching up [s].
MAX_CATCH_UP = 0.5
#: Rounds of request → reply at one tick boundary before the physics goes on regardless.
MAX_ROUNDS = 8


@dataclass(frozen=True, slots=True)
class Statistics:
    """What the stepping task has done so far (``Arm.statistics()``).

    Attributes:
        ticks: Control ticks stepped.
        sim_time: Sim time [s].
        batches: Batches of ticks between tick boundaries.
        frames_rendered: Camera images rendered and published.
        frames_late: Frames published after their due time (realtime: the renderer fell behind).
        frames_skipped: Camera periods not rendered because the renderer was still busy (realtime).
        realtime: Whether the arm is paced to the wall clock.
        lateness_p50: Median lateness of a batch's first tick behind the wall clock [s] (realtime).
        lateness_p99: 99th percentile of that lateness [s] (realtime).
        lateness_max: Largest lateness [s] (realtime).
        resyncs: Times realtime pacing fell more than ``MAX_CATCH_UP`` behind and re-anchored.
        busy_waits: Fast-mode boundaries where a task that never blocked held the clock back for
            ``settle.MAX_WAIT`` of wall time (0 in a well-behaved program).
        command_errors: Commands that could not be planned (the arm braked instead).
        collision_brakes: Commands and stream ends refused by Safety rule 8 (the arm braked short of
            the collision instead), counted once per stop.
    """

    ticks: int
    sim_time: float
    batches: int
    frames_rendered: int
    frames_late: int
    frames_skipped: int
    realtime: bool
    lateness_p50: float
    lateness_p99: float
    lateness_max: float
    resyncs: int
    busy_waits: int
    command_errors: int
    collision_brakes: int = 0


class RequestKind(enum.Enum):
    """What another task asked the stepping task for."""

    GOAL = "goal"
    COMMAND = "command"


class Call:
    """``fn(model, data)`` to run in the stepping task (``Arm.call_in_sim``)."""

    __slots__ = ("error", "event", "fn", "result")

    def __init__(self, fn: Callable[[mujoco.MjModel, mujoco.MjData], Any]) -> None:
        self.fn = fn
        self.event = anyio.Event()
        self.result: Any = None
        self.error: BaseException | None = None


class Core:
    """Owner of ``MjData``; see the module docstring. Created and run by ``open_arm``."""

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
        self.data = mujoco.MjData(self.model)
        self.params = params
        self.realtime = realtime
        self._waker = Waker()
        if isinstance(params, LiveParams):
            params.on_change = self._waker.wake  # a command follows the new limits from the next tick
        self.clock = SimClock(scene.timestep)
        data = self.data
        if scene.home_key >= 0:  # the whole keyframe: the arm, and anything else the scene holds
            mujoco.mj_resetDataKeyframe(self.model, data, scene.home_key)
        q0 = tuple(scene.home() if start is None else start)
        data.qpos[scene.qpos] = q0
        data.qvel[scene.dof] = 0.0
        mujoco.mj_forward(self.model, data)
        # Views of MjData's arrays, for its whole life (taking one costs as much as reading it).
        self._qpos, self._qvel, self._effort = data.qpos, data.qvel, data.qfrc_actuator
        self._servo_block = scene.servo_block
        self._write(q0, (0.0,) * scene.dofs)
        self.keep_out = keep_out  # rule 8: the checker on its own model and MjData, and the guard of every plan
        self.guard = Guard(Clearance(scene, keep_out, q0, margin_of(params.snapshot())), self.clock.dt,
                           margin_of(params.snapshot()))
        self.envelope = Envelope(params.snapshot().limits, self.clock.dt, q0, self.guard)
        self._desired: list[float] = list(q0)  # the reference position of the last tick stepped
        self.joint_states = JointStates(scene, data)
        self.camera = Camera(scene, camera)
        self.observers: list[Observer] = []
        self.supervisor = Supervisor(self.clock, self.envelope, self._measured, self._emit, self._waker.wake)
        self.follower = Follower(self.clock.dt)
        self.fault: SimulationError | None = None
        self._requests: deque[tuple[RequestKind, Any]] = deque()
        self._calls: list[Call] = []
        self._goal_ids = 0
        self._closing = False
        self._running = False
        self._stopped = anyio.Event()
        self._go = anyio.Event()
        self._crash: BaseException | None = None
        self._batches = 0
        self._busy_waits = 0
        self._settled = False  # whether every other task was blocked at the last settle, with no yield since
        self._yielded = 0.0
        self._runnable: Callable[[], bool] = lambda: True  # settle.runnable_probe() once running
        self._lateness: deque[float] = deque(maxlen=100_000)
        self._lateness_max = 0.0
        self._resyncs = 0
        self._paced: tuple[float, int] | None = None  # fast mode held to the wall clock: (wall, tick) at its start

    # -- requests from other tasks (synchronous, non-blocking) ---------------------------------

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return self.clock.dt

    @property
    def tick(self) -> int:
        """Control ticks stepped."""
        return self.clock.tick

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

    def next_goal_id(self) -> int:
        self._goal_ids += 1
        return self._goal_ids

    def submit_goal(self, request: GoalRequest) -> None:
        """Queue a goal; it is decided (and started, preempting any goal) at the next tick."""
        self.check_open()
        self._requests.append((RequestKind.GOAL, request))
        self._waker.wake()

    def submit_command(self, target: tuple[float, ...]) -> None:
        """Queue a streamed position target; it preempts any goal at the next tick. Raises the
        previous command's planning failure, if one has not been raised yet."""
        self.check_open()
        error = self.follower.take_error()
        if error is not None:
            raise error
        self._requests.append((RequestKind.COMMAND, target))
        self._waker.wake()

    def submit_call(self, fn: Callable[[mujoco.MjModel, mujoco.MjData], Any]) -> Call:
        """Queue ``fn(model, data)`` to run in the stepping task at the next tick boundary."""
        self.check_open()
        call = Call(fn)
        self._calls.append(call)
        self._waker.wake()
        return call

    async def sleep_until(self, tick: int) -> None:
        """Wait until the control tick ``tick`` has been stepped."""
        self.check_open()
        await self.clock.sleep_until(tick)

    def add_observer(self, observer: Observer) -> Callable[[], None]:
        """Attach ``observer`` from now on; returns the function that detaches it."""
        self.check_open()
        self.observers.append(observer)
        observer.on_attach(self.clock.tick, self.envelope.state, self.params.snapshot())

        def remove() -> None:
            if observer in self.observers:
                self.observers.remove(observer)

        return remove

    def notify_request(self, request: GoalRequested) -> None:
        """Tell observers with ``on_request`` about a ``start_move`` call, from the caller's task."""
        for observer in list(self.observers):
            on_request = getattr(observer, "on_request", None)
            if on_request is not None:
                on_request(request)

    def _emit(self, event: PlanStarted | GoalChanged) -> None:
        for observer in self.observers:
            observer.on_event(event)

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

    def statistics(self) -> Statistics:
        lat = np.fromiter(self._lateness, float) if self._lateness else np.zeros(1)
        return Statistics(
            ticks=self.clock.tick,
            sim_time=self.clock.time,
            batches=self._batches,
            frames_rendered=self.camera.rendered,
            frames_late=self.camera.late,
            frames_skipped=self.camera.skipped,
            realtime=self.realtime,
            lateness_p50=float(np.percentile(lat, 50)),
            lateness_p99=float(np.percentile(lat, 99)),
            lateness_max=self._lateness_max,
            resyncs=self._resyncs,
            busy_waits=self._busy_waits,
            command_errors=self.follower.errors,
            collision_brakes=self.follower.collision_brakes,  # rule 8
        )

    # -- the task --------------------------------------------------------------------------------

    def pace(self, on: bool) -> None:
        """Fast mode only: from now on (``on``) pace sim time to the wall clock, as realtime mode
        does, or (``not on``) race ahead again. A fast arm held after its work (``--hold``) steps
        at the wall clock's pace instead of spinning a core; the clock rule still holds."""
        self._paced = (anyio.current_time(), self.clock.tick) if on else None

    def start_camera(self) -> None:
        """Create the renderer (on the event loop's thread, where it will be used); may raise
        ``RenderError``. Synchronous, so a failure reaches ``open_arm``'s caller unwrapped."""
        self.camera.start(self.realtime)

    async def run(self, *, task_status: anyio.abc.TaskStatus[None] = anyio.TASK_STATUS_IGNORED) -> None:
        """Step until ``shutdown`` (or a fault); ``start_camera`` must have run first."""
        try:
            self._running = True
            task_status.started()
            await self._go.wait()  # open_arm lets the physics start when its block begins
            # Shielded: only shutdown() ends the loop, so leaving open_arm through a cancellation
            # still brakes the arm before the physics stops.
            with anyio.CancelScope(shield=True):
                if self.realtime:
                    await self._loop()
                else:
                    self._conductor = conductor()
                    self._runnable = runnable_probe()
                    self._conductor.join()
                    try:
                        await self._loop()
                    finally:
                        self._conductor.leave()
        except BaseException as exc:
            self._crash = exc
            raise
        finally:
            self._close()

    def _still_settled(self) -> bool:
        """Whether the clock rule holds without yielding: nobody became runnable since the last
        settle and this task has not yielded since, so every other task (other arms' stepping
        tasks too, parked in the conductor) is still blocked."""
        return self._settled and time.perf_counter() - self._yielded < YIELD_EVERY and not self._runnable()

    async def _settle(self) -> None:
        """Fast mode's clock rule (``settle``): return once every other task is blocked."""
        if not await self._conductor.settle():
            self._busy_waits += 1
        self._settled, self._yielded = True, time.perf_counter()

    async def _loop(self) -> None:
        clock = anyio.current_time
        wall0, tick0 = clock(), self.clock.tick
        dt = self.clock.dt
        realtime = self.realtime
        waker = self._waker
        while True:
            if realtime:
                wait = wall0 + (self.clock.tick - tick0) * dt - clock()
                if wait <= 0:
                    await anyio.lowlevel.checkpoint()
                while wait > 0 and await waker.sleep(wait):  # woken: apply now, then sleep on
                    await self._rounds()
                    if self.fault is not None or (self._closing and not self.supervisor.busy
                                                  and self.envelope.stepper.done):
                        break
                    wait = wall0 + (self.clock.tick - tick0) * dt - clock()
            else:
                if self._paced is not None:
                    wall, tick = self._paced
                    await anyio.sleep(max(wall + (self.clock.tick - tick) * dt - clock(), 0.0))
                    self._settled = False  # others may have run meanwhile
                if not self._still_settled():
                    await self._settle()
            await self._rounds()
            if self.fault is not None:
                return
            if self._closing:
                self.camera.end()  # the frames stream ends when the block does (reaped in _close)
                if not self.supervisor.busy and self.envelope.stepper.done:
                    return
            if realtime:
                lateness = clock() - (wall0 + (self.clock.tick - tick0) * dt)
                if lateness > MAX_CATCH_UP:
                    wall0, tick0 = clock(), self.clock.tick
                    self._resyncs += 1
                self._lateness.append(max(lateness, 0.0))
                self._lateness_max = max(self._lateness_max, lateness)
            self._advance(self._batch_size())
            self._batches += 1
            camera = self.camera
            if camera.working:
                if not realtime and camera.blocked(self.clock.tick):
                    await camera.wait_slot(self.clock.tick)  # the worker has its hands full
                    self._settled = False  # others may have run meanwhile
                camera.snapshot(self.clock.tick, dt, self.data)
                if not realtime and camera.owed(self.clock.tick):
                    await camera.wait_owed(self.clock.tick)  # a frame due now is still rendering
                    self._settled = False
            self._after_batch()

    async def _rounds(self) -> None:
        """Apply the requests at this tick boundary, in rounds: a task woken by one round (a goal
        accepted, a call done) may ask for more at this same tick, up to ``MAX_ROUNDS``."""
        realtime = self.realtime
        for _ in range(MAX_ROUNDS):
            self._waker.clear()
            if not self._apply():
                break
            if realtime:
                await anyio.lowlevel.checkpoint()
            elif not self._still_settled():
                await self._settle()

    def _batch_size(self) -> int:
        tick = self.clock.tick
        end = min(tick + (REALTIME_BATCH if self.realtime else FAST_BATCH), self.joint_states.next_tick(tick))
        for due in (self.clock.next_tick, self.supervisor.next_tick, self.follower.next_tick):
            if due is not None:
                end = min(end, due)
        camera = self.camera
        if camera.working:
            if camera.wanted:
                end = min(end, camera.next_tick)
            due = camera.due_tick()
            if due is not None and due > tick:  # (realtime: an overdue frame goes out when it is ready)
                end = min(end, due)
        return max(end - tick, 1)

    def _write(self, p: list[float] | tuple[float, ...], v: list[float] | tuple[float, ...]) -> None:
        """Write the servo setpoints for reference position ``p`` and velocity ``v`` (the slow,
        general form of what ``_advance`` does each tick)."""
        s, d = self.scene, self.data
        if s.feedforward:
            bias = d.qfrc_bias[s.dof] - d.qfrc_gravcomp[s.dof]
            d.ctrl[s.position_actuators] = np.asarray(p) + (s.kv * np.asarray(v) + bias) / s.kp
        else:
            d.ctrl[s.position_actuators] = p
            d.ctrl[s.velocity_actuators] = v

    def _advance(self, n: int) -> None:
        """Step ``n`` control ticks: reference, servo setpoints, ``mj_step``."""
        m, d = self.model, self.data
        stepper = self.envelope.stepper
        observers = self.observers
        if stepper.done and not observers:
            mujoco.mj_step(m, d, n)  # holding still: setpoints are already written
            self.clock.tick += n
            return
        ctrl = d.ctrl
        scene = self.scene
        pos_act, vel_act = scene.position_actuators, scene.velocity_actuators
        step, mj_step = stepper.step, mujoco.mj_step
        p: list[float] = []
        if observers:
            clock = self.clock
            for _ in range(n):
                p, v, a = step()
                self._write(p, v)
                mj_step(m, d)
                clock.tick += 1
                q, qd = d.qpos[scene.qpos].tolist(), d.qvel[scene.dof].tolist()
                effort = d.qfrc_actuator[scene.dof].tolist()
                for observer in observers:
                    observer.on_tick(clock.tick, (p, v, a), q, qd, effort)
            self._desired = p
            return
        block = self._servo_block
        samples = stepper.advance(n)
        if block is not None:  # the hot loop: as little Python per tick as there can be
            for p, v, _ in samples:
                ctrl[block] = p + v
                mj_step(m, d)
        elif vel_act is not None:
            for p, v, _ in samples:
                ctrl[pos_act] = p
                ctrl[vel_act] = v
                mj_step(m, d)
        else:  # the velocity feed-forward and the bias go through the setpoint
            dof, kp = scene.dof, scene.kp
            # The batch's references in two arrays, kv * v for all its ticks at once: per tick only
            # the bias (which mj_step changes) is left, on views of MjData when the joints lie in a
            # block. The same operations in the same order as ``_write``: the same setpoints.
            ps = np.array([sample[0] for sample in samples])
            kvs = scene.kv * np.array([sample[1] for sample in samples])
            if isinstance(dof, slice) and isinstance(pos_act, slice):
                bias, gravcomp, setpoint = d.qfrc_bias[dof], d.qfrc_gravcomp[dof], ctrl[pos_act]
                for p_row, kv_row in zip(ps, kvs, strict=True):
                    setpoint[:] = p_row + (kv_row + bias - gravcomp) / kp
                    mj_step(m, d)
            else:
                bias, gravcomp = d.qfrc_bias, d.qfrc_gravcomp
                for p_row, kv_row in zip(ps, kvs, strict=True):
                    ctrl[pos_act] = p_row + (kv_row + bias[dof] - gravcomp[dof]) / kp
                    mj_step(m, d)
            p = samples[-1][0]
        self._desired = p
        self.clock.tick += n

    # -- at tick boundaries ------------------------------------------------------------------

    def _apply(self) -> bool:
        """Apply what other tasks asked for since the last boundary; returns whether a waiting
        task was woken (so it may ask for more at this same tick)."""
        woke = False
        if self.fault is not None:
            return False
        calls: list[Call] = []
        if self._calls:
            calls, self._calls = self._calls, []
        for call in calls:
            if self.fault is not None:  # an earlier call made the physics diverge
                call.error = self.fault
            else:
                try:
                    call.result = call.fn(self.model, self.data)
                except Exception as exc:  # noqa: BLE001 - handed back to the awaiting caller
                    call.error = exc
                if not self._finite():
                    self._diverged()
            call.event.set()
            woke = True
        if self.fault is not None:
            return woke
        tick = self.clock.tick
        supervisor, follower, envelope = self.supervisor, self.follower, self.envelope
        if self._closing:  # what arrived before the block ended, but after it began to end
            closing = ArmClosed("the arm is closing: its open_arm block has ended")
            for kind, payload in self._requests:
                if kind is RequestKind.GOAL:
                    supervisor.submit(payload)
            self._requests.clear()
            woke = supervisor.reject_pending(closing) or woke
        while self._requests:
            kind, payload = self._requests.popleft()
            if kind is RequestKind.GOAL:
                supervisor.submit(payload)
                woke = supervisor.apply() or woke
                if supervisor.active is not None:
                    follower.stop()
            else:
                supervisor.preempt("preempted by a joint command")
                self._note(follower.follow(tick, payload, self.params.snapshot(), envelope))
        woke = supervisor.apply() or woke
        if follower.active:
            self._note(follower.check_stopped(tick, self.params.snapshot(), envelope))
        if self._closing:
            supervisor.cancel_all()
            woke = supervisor.apply() or woke
            if follower.active:
                follower.stop()
                self._note(self._brake("shutdown"))
        return woke

    def _note(self, event: PlanStarted | None) -> None:
        if event is not None:
            self._emit(event)

    def _brake(self, why: str) -> PlanStarted:
        plan = self.envelope.brake()
        env = self.envelope
        return PlanStarted(self.clock.tick, Cause.BRAKE, plan.kind, None, None, 1.0, plan.target, env.limits,
                           env.allowed, why)

    def _finite(self) -> bool:
        # A NaN or an inf anywhere makes the sums non-finite (MuJoCo resets beyond 1e10, so finite
        # values never add up to an overflow). Python's sum of a list: cheaper than numpy's here.
        return math.isfinite(sum(self._qpos.tolist()) + sum(self._qvel.tolist()))

    def _after_batch(self) -> None:
        s = self.scene
        if not self._finite():
            self._diverged()
            return
        q, qd = self._qpos[s.qpos].tolist(), self._qvel[s.dof].tolist()
        tick, stamp = self.clock.tick, self.clock.time
        publish = self.joint_states.due(tick)
        if publish:
            self.joint_states.publish(stamp, q, qd, self._effort[s.dof].tolist())
        self.supervisor.supervise(q, qd, self._desired, publish)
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
        for kind, payload in self._requests:
            if kind is RequestKind.GOAL:
                self.supervisor.submit(payload)
        self._requests.clear()
        self.supervisor.reject_pending(error if isinstance(error, Exception) else ArmClosed(str(error)))
        self.supervisor.fail(f"the arm stopped: {error}")
        for call in self._calls:
            call.error = error
            call.event.set()
        self._calls.clear()
        self.clock.close(error)
        self.joint_states.topic.close()
        try:
            self.camera.close()
        finally:  # whatever happens to the renderer, the arm is closed and nobody waits for it
            self._running = False
            self._stopped.set()

    # -- reading MjData ----------------------------------------------------------------------

    def _measured(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        s = self.scene
        return tuple(self._qpos[s.qpos].tolist()), tuple(self._qvel[s.dof].tolist())
