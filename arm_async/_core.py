"""The stepping task: the only code that touches ``MjData``.

It advances physics in batches of control ticks. Each tick it steps the ruckig reference
(``trajectories.Stepper``), writes the servo setpoints and calls ``mj_step``. Between batches it
publishes joint states, goal feedback and camera frames, supervises the active goal, wakes sim-time
sleepers, and yields to the event loop. Goals, commands and cancels reach it only through
synchronous, non-blocking calls that queue a request; the request applies at the next tick.
"""

from __future__ import annotations

import heapq
import logging
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import anyio
import anyio.lowlevel
import numpy as np

from trajectories import JointLimits, PlanningError, SafeZone, Stepper, plan_move

from ._mujoco import mujoco
from ._stream import CommandStream
from .camera import CameraConfig, Renderer
from .errors import ArmClosed, SimulationError
from .goals import Feedback, GoalHandle, GoalStatus, MoveResult
from .messages import Frame, JointState
from .params import Params, ParamSet
from .scene import JOINTS, Scene
from .topics import Topic, wakeups

log = logging.getLogger("arm_async.arm_mover")

#: Joint states per sim second [Hz].
JOINT_STATE_RATE = 50.0
#: Longest batch of control ticks between two yields to the event loop.
FAST_BATCH = 20
REALTIME_BATCH = 5
#: How far behind the wall clock realtime pacing may fall before it gives up catching up [s].
MAX_CATCH_UP = 0.5

TickHook = Callable[["Core", list, list, list], None]


@dataclass(frozen=True, slots=True)
class Statistics:
    """What the stepping task has done so far (``Arm.statistics()``).

    Attributes:
        ticks: Control ticks stepped.
        sim_time: Sim time [s].
        batches: Batches of ticks between yields to the event loop.
        frames_rendered: Camera images rendered.
        realtime: Whether the arm is paced to the wall clock.
        lateness_p50: Median lateness of a batch's first tick behind the wall clock [s] (realtime).
        lateness_p99: 99th percentile of that lateness [s] (realtime).
        lateness_max: Largest lateness [s] (realtime).
        resyncs: Times realtime pacing fell more than ``MAX_CATCH_UP`` behind and re-anchored.
    """

    ticks: int
    sim_time: float
    batches: int
    frames_rendered: int
    realtime: bool
    lateness_p50: float
    lateness_p99: float
    lateness_max: float
    resyncs: int


class _Sleeper:
    __slots__ = ("error", "event")

    def __init__(self) -> None:
        self.event = anyio.Event()
        self.error: BaseException | None = None


class _Call:
    __slots__ = ("error", "event", "fn", "result")

    def __init__(self, fn: Callable[[mujoco.MjModel, mujoco.MjData], Any]) -> None:
        self.fn = fn
        self.event = anyio.Event()
        self.result: Any = None
        self.error: BaseException | None = None


class _Active:
    """Bookkeeping of the goal being executed."""

    __slots__ = ("end_tick", "handle", "params")

    def __init__(self, handle: GoalHandle, params: ParamSet, end_tick: int) -> None:
        self.handle = handle
        self.params = params
        self.end_tick = end_tick


class Core:
    """Owner of ``MjData``; see the module docstring. Created and run by ``open_arm``."""

    def __init__(
        self,
        scene: Scene,
        *,
        params: Params,
        realtime: bool,
        camera: CameraConfig | None,
        start: tuple[float, float] | None,
    ) -> None:
        self.scene = scene
        self.model = scene.model
        self.data = mujoco.MjData(self.model)
        self.params = params
        self.realtime = realtime
        self.camera = camera
        self.dt = scene.timestep
        q0 = scene.home() if start is None else start
        data = self.data
        for i, q in zip(scene.qpos, q0):
            data.qpos[i] = q
        data.ctrl[scene.position_actuators] = q0
        mujoco.mj_forward(self.model, data)
        self.stepper = Stepper(params.snapshot().limits, self.dt, q0)
        self.tick = 0
        self.limits_in_force: JointLimits = self.stepper.limits
        self.allowed_in_force: tuple[tuple[float, ...], tuple[float, ...]] | None = None
        self.joint_states: Topic[JointState] = Topic("joint_states")
        self.frames: Topic[Frame] = Topic("rgb_camera/image_raw")
        self.latest: JointState = self._joint_state()
        self.fault: SimulationError | None = None
        self.hooks: list[TickHook] = []
        self._js_every = max(1, round(1.0 / (JOINT_STATE_RATE * self.dt)))
        self._frame_k = 0
        self._frame_tick = 0
        self._renderer: Renderer | None = None
        self._frames_rendered = 0
        self._requests: list[tuple[str, Any]] = []
        self._calls: list[_Call] = []
        self._active: _Active | None = None
        self._following = False
        self._stream = CommandStream(self.dt)
        self._sleepers: list[tuple[int, int, _Sleeper]] = []
        self._seq = 0
        self._woken = 0
        self._goal_ids = 0
        self._closing = False
        self._running = False
        self._stopped = anyio.Event()
        self._go = anyio.Event()
        self._crash: BaseException | None = None
        self._batches = 0
        self._lateness: deque[float] = deque(maxlen=100_000)
        self._lateness_max = 0.0
        self._resyncs = 0

    # -- requests from other tasks (synchronous, non-blocking) ---------------------------------

    @property
    def time(self) -> float:
        """Sim time [s]."""
        return self.tick * self.dt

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

    def submit_goal(self, handle: GoalHandle, params: ParamSet) -> None:
        """Queue ``handle``; it starts (preempting any active goal) at the next tick."""
        self.check_open()
        self._requests.append(("goal", (handle, params)))

    def submit_command(self, target: tuple[float, float]) -> None:
        """Queue a streamed position target; it preempts any goal at the next tick."""
        self.check_open()
        self._requests.append(("command", target))

    def submit_call(self, fn: Callable[[mujoco.MjModel, mujoco.MjData], Any]) -> _Call:
        """Queue ``fn(model, data)`` to run in the stepping task at the next tick boundary."""
        self.check_open()
        call = _Call(fn)
        self._calls.append(call)
        return call

    async def sleep_until(self, tick: int) -> None:
        """Wait until the control tick ``tick`` has been stepped."""
        self.check_open()
        if tick <= self.tick:
            await anyio.lowlevel.checkpoint()
            return
        sleeper = _Sleeper()
        self._seq += 1
        heapq.heappush(self._sleepers, (tick, self._seq, sleeper))
        await sleeper.event.wait()
        if sleeper.error is not None:
            raise sleeper.error

    def go(self) -> None:
        """Let the stepping loop begin (the block's body starts at sim time 0)."""
        self._go.set()

    async def shutdown(self) -> None:
        """Cancel every goal, brake to a stop, stop stepping (idempotent)."""
        self._closing = True
        self._go.set()
        if self._running:
            await self._stopped.wait()

    def statistics(self) -> Statistics:
        lat = np.fromiter(self._lateness, float) if self._lateness else np.zeros(1)
        return Statistics(
            ticks=self.tick,
            sim_time=self.time,
            batches=self._batches,
            frames_rendered=self._frames_rendered,
            realtime=self.realtime,
            lateness_p50=float(np.percentile(lat, 50)),
            lateness_p99=float(np.percentile(lat, 99)),
            lateness_max=self._lateness_max,
            resyncs=self._resyncs,
        )

    # -- the task --------------------------------------------------------------------------------

    def start_camera(self) -> None:
        """Create the renderer (on the event loop's thread, where it will be used); may raise
        ``RenderError``. Synchronous, so a failure reaches ``open_arm``'s caller unwrapped."""
        if self.camera is not None and self._renderer is None:
            self._renderer = Renderer(self.scene, self.camera)

    async def run(self, *, task_status: anyio.abc.TaskStatus[None] = anyio.TASK_STATUS_IGNORED) -> None:
        """Step until ``shutdown`` (or a fault); ``start_camera`` must have run first."""
        try:
            self._running = True
            task_status.started()
            await self._go.wait()  # open_arm lets the physics start when its block begins
            # Shielded: only shutdown() ends the loop, so leaving open_arm through a cancellation
            # still brakes the arm before the physics stops.
            with anyio.CancelScope(shield=True):
                await self._loop()
        except BaseException as exc:
            self._crash = exc
            raise
        finally:
            self._close()

    async def _loop(self) -> None:
        clock = anyio.current_time
        wall0, tick0 = clock(), self.tick
        dt = self.dt
        while True:
            self._apply_requests()
            if self.fault is not None:
                return
            if self._closing and self._active is None and self.stepper.done:
                return
            if self.realtime:
                lateness = clock() - (wall0 + (self.tick - tick0) * dt)
                if lateness > MAX_CATCH_UP:
                    wall0, tick0 = clock(), self.tick
                    self._resyncs += 1
                self._lateness.append(max(lateness, 0.0))
                self._lateness_max = max(self._lateness_max, lateness)
            self._advance(self._batch_size())
            self._batches += 1
            woken = wakeups() + self._woken
            self._after_batch()
            if self.realtime:
                wait = wall0 + (self.tick - tick0) * dt - clock()
                if wait > 0:
                    await anyio.sleep(wait)
                    continue
            await anyio.lowlevel.checkpoint()
            if wakeups() + self._woken != woken:
                # Somebody was woken at this boundary: let every woken task run up to its next
                # await before the physics moves on (trio may run it after us in the first pass).
                await anyio.lowlevel.checkpoint()

    def _batch_size(self) -> int:
        tick = self.tick
        end = tick + (REALTIME_BATCH if self.realtime else FAST_BATCH)
        end = min(end, (tick // self._js_every + 1) * self._js_every)
        if self._renderer is not None and self.frames.subscribed:
            end = min(end, self._frame_tick)
        if self._sleepers:
            end = min(end, self._sleepers[0][0])
        if self._following and self.stepper.plan.kind == "pass":
            end = min(end, max(self._stream.deadline, tick + 1))
        if self._active is not None:
            remaining = self.stepper.ticks_remaining
            end = min(end, tick + remaining if remaining else tick + 1)
        return max(end - tick, 1)

    def _advance(self, n: int) -> None:
        """Step ``n`` control ticks: ruckig reference, servo setpoints, ``mj_step``."""
        m, d = self.model, self.data
        stepper = self.stepper
        if stepper.done and not self.hooks:
            mujoco.mj_step(m, d, n)  # holding still: setpoints are already written
            self.tick += n
            return
        ctrl = d.ctrl
        pos_act = self.scene.position_actuators
        vel_act = self.scene.velocity_actuators
        step, mj_step, hooks = stepper.step, mujoco.mj_step, self.hooks
        for _ in range(n):
            p, v, a = step()
            ctrl[pos_act] = p
            if vel_act is not None:
                ctrl[vel_act] = v
            mj_step(m, d)
            if hooks:  # the safety monitor reads the tick: keep it current
                self.tick += 1
                for hook in hooks:
                    hook(self, p, v, a)
        if not hooks:
            self.tick += n

    # -- between batches ---------------------------------------------------------------------

    def _apply_requests(self) -> None:
        calls, self._calls = self._calls, []
        for call in calls:
            try:
                call.result = call.fn(self.model, self.data)
            except Exception as exc:  # noqa: BLE001 - handed back to the awaiting caller
                call.error = exc
            call.event.set()
        requests, self._requests = self._requests, []
        for kind, payload in requests:
            if kind == "goal":
                self._start_goal(*payload)
            else:
                self._follow(payload)
        if self._following and self.stepper.plan.kind == "pass" and self.tick >= self._stream.deadline:
            # The stream stopped: come to rest on its last sample.
            limits = self.params.snapshot().limits
            brake = self.limits_in_force
            self._note_limits(limits, None)
            try:
                self.stepper.move_to(self._stream.last, limits=limits, brake_limits=brake)
            except PlanningError as exc:
                logging.getLogger("arm_async.command").error(
                    "cannot come to rest on the last command (%s); braking", exc, extra={"sim_time": self.time}
                )
                self.stepper.brake(limits=self.limits_in_force)
        active = self._active
        if self._closing:
            if active is not None:
                active.handle.cancel()
            elif self._following:
                self._following = False
                self.stepper.brake(limits=self.limits_in_force)
        if active is not None and active.handle.cancel_requested and active.handle.status is GoalStatus.EXECUTING:
            self.stepper.brake(limits=active.params.limits)
            active.end_tick = self.tick + self.stepper.ticks_remaining
            active.handle._set_status(GoalStatus.CANCELING)

    def _start_goal(self, handle: GoalHandle, params: ParamSet) -> None:
        if handle.cancel_requested:
            self._finish(handle, GoalStatus.CANCELED, "canceled before it started", 0.0)
            return
        try:
            plan = plan_move(
                self.stepper.state, handle.target, params.limits, params.zone, handle.speed,
                brake_limits=self.limits_in_force,
            )
        except PlanningError as exc:
            self._finish(handle, GoalStatus.ABORTED, f"planning failed: {exc}", 0.0)
            return
        if plan.leaves_zone:
            # Only a new, tighter zone can catch the arm moving too fast toward a bound: even the
            # hardest brake would overshoot it. Refuse the goal; the current motion stays as safe
            # as it was.
            self._finish(
                handle,
                GoalStatus.ABORTED,
                "the arm is moving too fast toward a bound of this goal's safe zone to stop inside "
                "it; retry once it has slowed down",
                0.0,
            )
            return
        if self._active is not None:
            self._end_active(GoalStatus.PREEMPTED, f"preempted by goal #{handle.id}")
        self._following = False
        self._note_limits(params.limits, params.zone)
        self.stepper.run(plan)
        handle.planned_duration = plan.duration
        self._active = _Active(handle, params, self.tick + self.stepper.ticks_remaining)
        handle._set_status(GoalStatus.EXECUTING)
        self._woken += 1

    def _follow(self, target: tuple[float, float]) -> None:
        """Follow a streamed command: pass through it at the stream's own velocity."""
        if self._active is not None:
            self._end_active(GoalStatus.PREEMPTED, "preempted by a joint command")
        limits = self.params.snapshot().limits
        brake = self.limits_in_force
        if not self._following:
            self._stream.restart()
        aim, velocity = self._stream.sample(self.tick, target, limits.max_velocity)
        self._note_limits(limits, None)
        self._following = True
        try:
            self.stepper.follow(aim, velocity, limits=limits, brake_limits=brake)
        except PlanningError as exc:
            logging.getLogger("arm_async.command").warning(
                "command %s ignored: %s", target, exc, extra={"sim_time": self.time}
            )

    def _note_limits(self, limits: JointLimits, zone: SafeZone | None) -> None:
        """Track the limits and region the reference obeys, for the safety monitor."""
        if self.stepper.done:
            self.limits_in_force = limits
        else:  # the old motion's state may still be above the new limits while ruckig brings it in
            old = self.limits_in_force
            self.limits_in_force = JointLimits(
                *(tuple(map(max, a, b)) for a, b in zip(
                    (old.max_velocity, old.max_acceleration, old.max_jerk),
                    (limits.max_velocity, limits.max_acceleration, limits.max_jerk),
                ))
            )
        if zone is None:
            self.allowed_in_force = None
        else:  # the zone, widened only to where this motion starts (trajectories' safe-zone rule)
            p = self.stepper.state.position
            self.allowed_in_force = (
                tuple(map(min, zone.lower, p)),
                tuple(map(max, zone.upper, p)),
            )

    def _after_batch(self) -> None:
        d = self.data
        if not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()) or d.warning[
            mujoco.mjtWarning.mjWARN_BADQACC
        ].number:
            self._diverged()
            return
        tick = self.tick
        publish = tick % self._js_every == 0
        if publish:
            self.latest = self._joint_state()
            self.joint_states.publish(self.latest)
        if self._active is not None:
            self._supervise(self._active, publish)
        if self._renderer is not None and tick >= self._frame_tick:
            if self.frames.subscribed and tick == self._frame_tick:
                image = self._renderer.render(d)
                self._frames_rendered += 1
                self.frames.publish(Frame(stamp=self.time, seq=self._frame_k, image=image))
            rate = self.camera.rate  # type: ignore[union-attr]
            while self._frame_tick <= tick:
                self._frame_k += 1
                self._frame_tick = round(self._frame_k / (rate * self.dt))
        while self._sleepers and self._sleepers[0][0] <= tick:
            heapq.heappop(self._sleepers)[2].event.set()
            self._woken += 1

    def _supervise(self, active: _Active, publish: bool) -> None:
        handle, ps = active.handle, active.params
        q = self._measured()
        qd = [float(self.data.qvel[i]) for i in self.scene.dof]
        desired = self.stepper.state.position
        error = max(abs(a - b) for a, b in zip(q, desired))
        status = handle.status
        if publish:
            duration = handle.planned_duration if status is GoalStatus.EXECUTING else 0.0
            remaining = self.stepper.remaining
            progress = 1.0 if duration <= 0 else min(max(1.0 - remaining / duration, 0.0), 1.0)
            handle._feedback.publish(
                Feedback(self.time, status, q, tuple(qd), desired, error, progress, remaining)
            )
        still = all(abs(v) <= ps.stopped_velocity for v in qd)
        late = self.tick - active.end_tick
        if status is GoalStatus.EXECUTING:
            if late < 0:
                if error > ps.path_tolerance:
                    joint = JOINTS[max(range(len(q)), key=lambda i: abs(q[i] - desired[i]))]
                    self.stepper.brake(limits=ps.limits)
                    self._end_active(
                        GoalStatus.ABORTED,
                        f"tracking error {error:.4f} rad on {joint} exceeds path_tolerance "
                        f"{ps.path_tolerance:g} rad: the arm is obstructed",
                    )
                return
            at_goal = all(abs(a - b) <= ps.goal_tolerance for a, b in zip(q, handle.target))
            if at_goal and still:
                self._end_active(GoalStatus.SUCCEEDED, "reached the target")
            elif late * self.dt > ps.goal_time_tolerance:
                self.stepper.brake(limits=ps.limits)
                self._end_active(
                    GoalStatus.ABORTED,
                    f"not within goal_tolerance {ps.goal_tolerance:g} rad of {handle.target} "
                    f"{ps.goal_time_tolerance:g} s after the planned end (at {q})",
                )
        elif status is GoalStatus.CANCELING and late >= 0 and (still or late * self.dt > ps.goal_time_tolerance):
            self._end_active(GoalStatus.CANCELED, f"canceled; braked to a stop at {q}")

    def _end_active(self, status: GoalStatus, message: str) -> None:
        active, self._active = self._active, None
        assert active is not None
        self._finish(active.handle, status, message, active.handle.planned_duration)

    def _finish(self, handle: GoalHandle, status: GoalStatus, message: str, planned: float) -> None:
        result = MoveResult(
            goal_id=handle.id,
            status=status,
            requested=handle.requested,
            target=handle.target,
            clamped=handle.clamped,
            position=self._measured(),
            time_elapsed=self.time - handle.accepted_at,
            planned_duration=planned,
            message=message,
        )
        log.debug("goal #%d %s: %s", handle.id, status.name, message, extra={"sim_time": self.time})
        handle._finish(result)
        self._woken += 1

    def _diverged(self) -> None:
        self.fault = SimulationError(
            f"the physics diverged at t={self.time:.3f} s (non-finite or bad acceleration); "
            "the arm stopped stepping"
        )
        log.error("%s", self.fault, extra={"sim_time": self.time})
        if self._active is not None:
            self._end_active(GoalStatus.ABORTED, f"simulation error: {self.fault}")

    def _close(self) -> None:
        self._closing = True
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self.fault is not None:
            error: BaseException = self.fault
        elif self._crash is not None:
            error = ArmClosed(f"the stepping task failed: {self._crash!r}")
        else:
            error = ArmClosed("the arm closed before this moment came")
        for kind, payload in self._requests:
            if kind == "goal":
                self._finish(payload[0], GoalStatus.ABORTED, f"never started: {error}", 0.0)
        self._requests.clear()
        if self._active is not None:
            self._end_active(GoalStatus.ABORTED, f"the arm stopped: {error}")
        for call in self._calls:
            call.error = error
            call.event.set()
        self._calls.clear()
        for _, _, sleeper in self._sleepers:
            sleeper.error = error
            sleeper.event.set()
        self._sleepers.clear()
        self.joint_states.close()
        self.frames.close()
        self._running = False
        self._stopped.set()

    # -- reading MjData ----------------------------------------------------------------------

    def _measured(self) -> tuple[float, float]:
        qpos = self.data.qpos
        return tuple(float(qpos[i]) for i in self.scene.qpos)  # type: ignore[return-value]

    def _joint_state(self) -> JointState:
        d, s = self.data, self.scene
        return JointState(
            stamp=self.time,
            name=JOINTS,
            position=tuple(float(d.qpos[i]) for i in s.qpos),
            velocity=tuple(float(d.qvel[i]) for i in s.dof),
            effort=tuple(float(d.qfrc_actuator[i]) for i in s.dof),
        )

