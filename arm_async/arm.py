"""``open_arm`` and the ``Arm`` users write against.

Everything here runs in the caller's tasks and talks to the stepping task (``_core.Core``) only
through synchronous, non-blocking requests; only the waits are async.
"""

from __future__ import annotations

import os
from collections.abc import AsyncIterator, Callable, Iterable, Mapping, Sequence
from contextlib import AbstractContextManager, asynccontextmanager
from typing import TypeVar

import anyio
import numpy as np
import numpy.typing as npt

from ._core import Core, GoalRequest, Statistics
from ._core.clock import SimCancelScope
from ._core.wake import LiveParams
from ._inputs import seconds as _seconds
from ._inputs import vector
from ._intake import Intake
from ._mujoco import mujoco
from .camera import CameraConfig
from .errors import (
    InvalidCommand,
    MoveAborted,
    MoveCanceled,
    MoveError,
    MovePreempted,
    RenderError,
)
from .events import Observer
from .goals import GoalHandle, GoalStatus, MoveResult
from .keep_out import KeepOut, keep_outs
from .messages import Frame, JointState
from .params import Params, specs_for
from .scene import LESSON, load_scene
from .topics import Subscription

__all__ = ("Arm", "open_arm")

T = TypeVar("T")

_OUTCOME_ERRORS: Mapping[GoalStatus, type[MoveError]] = {
    GoalStatus.ABORTED: MoveAborted,
    GoalStatus.CANCELED: MoveCanceled,
    GoalStatus.PREEMPTED: MovePreempted,
}


@asynccontextmanager
async def open_arm(
    scene: str | os.PathLike[str] | mujoco.MjModel = LESSON,
    *,
    joints: Sequence[str] | None = None,
    realtime: bool = False,
    camera: bool | CameraConfig = True,
    params: Mapping[str, object] | None = None,
    start: Sequence[float] | None = None,
    keep_out: Iterable[KeepOut] = (),
) -> AsyncIterator[Arm]:
    """Open a simulated arm; its stepping task runs exactly as long as the block.

    Args:
        scene: An embedded scene's name (default ``"simple_arm"``), an MJCF path or an MjModel.
        joints: The arm's joints, in order; by default the joints of the scene's position servos,
            in actuator order (see ``arm_async.scene``).
        realtime: Pace sim time to the wall clock (True) or run as fast as possible (False, the
            default: deterministic, and what tests and batch jobs want).
        camera: True for the lesson's camera (640x480 RGB8, 30 Hz, 1.4 rad FOV, ``rgb_camera``), a
            ``CameraConfig`` for other settings or another named camera, False for none (no OpenGL
            needed).
        params: Initial arm_mover parameters (``arm.params.specs`` lists them for the scene).
        start: Initial joint positions [rad or m]; default the scene's ``home`` keyframe, else zeros.
        keep_out: Keep-out boxes (``arm_async.KeepOut``, world frame [m]) no collision geom of the arm
            may come closer to than ``collision_margin`` (Safety rule 8); they need an MJCF ``.xml``
            scene (``ConfigError`` otherwise, or when the start pose is within the margin of one).

    Leaving the block cancels every goal, brakes the arm to a stop, then stops the physics,
    whether the block ends normally, by an exception or by cancellation. If the stepping task
    fails while the block raises an exception of its own, both are raised in an exception group.
    """
    cam = CameraConfig() if camera is True else (camera or None)
    if cam is not None and not isinstance(cam, CameraConfig):
        raise TypeError(f"camera must be a bool or a CameraConfig, got {camera!r}")
    loaded = load_scene(scene, joints)
    live = LiveParams(params, specs_for(loaded))
    first = None if start is None else vector("start", start, loaded.joints, InvalidCommand)
    core = Core(loaded, params=live, realtime=bool(realtime), camera=cam, start=first,
                keep_out=keep_outs(keep_out))  # rule 8
    core.start_camera()
    body_error: BaseException | None = None
    after_crash = False  # the block failed because the stepping task already had
    try:
        async with anyio.create_task_group() as tg:
            await tg.start(core.run)
            arm = Arm(core)
            core.go()
            try:
                yield arm
            except BaseException as exc:  # noqa: BLE001 - re-raised below, unwrapped by the task group
                body_error, after_crash = exc, core.crashed
            finally:
                with anyio.CancelScope(shield=True):
                    await core.shutdown()
    except BaseExceptionGroup as group:
        # The stepping task failed (e.g. a SafetyViolation): raise its error itself. The block's
        # own error rides along as its context when it only followed from that failure, or in a
        # group with it when it came first.
        failure = group.exceptions[0] if len(group.exceptions) == 1 else group
        if body_error is None or after_crash:
            if body_error is not None:
                failure.__context__ = body_error
            raise failure from None
        raise BaseExceptionGroup(
            "the open_arm block and the arm's stepping task both failed", [body_error, failure]
        ) from None
    finally:  # the render worker ends (bounded) with the block; also for a block cancelled before it began
        with anyio.CancelScope(shield=True):
            await core.camera.aclose()
    if body_error is not None:
        raise body_error


class Arm:
    """A simulated arm: streams, commands, the safe_move action, parameters, sim time."""

    def __init__(self, core: Core) -> None:
        self._core = core
        self._intake = Intake(core)

    def __repr__(self) -> str:
        mode = "realtime" if self._core.realtime else "fast"
        return f"<Arm scene={self._core.scene.name!r} joints={len(self.joint_names)} {mode} t={self.time:.3f}s>"

    # -- time --------------------------------------------------------------------------------

    @property
    def time(self) -> float:
        """Sim time [s]: the clock of everything on this arm."""
        return self._core.time

    @property
    def dt(self) -> float:
        """Control period = physics timestep [s] (1 ms: a 1 kHz control tick)."""
        return self._core.dt

    @property
    def realtime(self) -> bool:
        """Whether sim time is paced to the wall clock."""
        return self._core.realtime

    async def sleep(self, seconds: float) -> None:
        """Wait ``seconds`` [s] of sim time (rounded up to whole control ticks)."""
        s = _seconds("seconds", seconds)
        clock = self._core.clock
        await self._core.sleep_until(clock.tick + clock.ticks_for(s))

    async def wait_until(self, t: float) -> None:
        """Wait until sim time ``t`` [s] (returns at once when it has passed)."""
        s = _seconds("t", t)
        await self._core.sleep_until(self._core.clock.ticks_for(s))

    def move_on_at(self, t: float) -> SimCancelScope:
        """A cancel scope cancelled at sim time ``t`` [s]; like ``anyio.move_on_after`` but on
        the arm's clock, so a timeout reads the same in fast and realtime mode."""
        self._core.check_open()
        clock = self._core.clock
        return SimCancelScope(clock, clock.ticks_for(_seconds("t", t)), fail=False)

    def move_on_after(self, seconds: float) -> SimCancelScope:
        """A cancel scope cancelled ``seconds`` [s] of sim time from now."""
        return self.move_on_at(self.time + _seconds("seconds", seconds))

    def fail_at(self, t: float) -> SimCancelScope:
        """Like ``move_on_at``, but leaving the scope by its deadline raises ``TimeoutError``."""
        self._core.check_open()
        clock = self._core.clock
        return SimCancelScope(clock, clock.ticks_for(_seconds("t", t)), fail=True)

    def fail_after(self, seconds: float) -> SimCancelScope:
        """Like ``move_on_after``, but leaving the scope by its deadline raises ``TimeoutError``."""
        return self.fail_at(self.time + _seconds("seconds", seconds))

    # -- state and streams ---------------------------------------------------------------------

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The arm's joints, in the order of every tuple the arm takes and gives."""
        return self._core.scene.joints

    @property
    def scene_name(self) -> str:
        """The scene's name (the MJCF's model name or the file it came from): what ``serve`` tells
        its clients (``RemoteArm.info.scene``)."""
        return self._core.scene.name

    @property
    def home(self) -> tuple[float, ...]:
        """The scene's ``home`` keyframe for the arm's joints, or zeros when it has none [rad or m]."""
        return self._core.scene.home()

    @property
    def joint_state(self) -> JointState:
        """The latest published joint state."""
        return self._core.joint_states.latest

    @property
    def fault(self) -> Exception | None:
        """The ``SimulationError`` that stopped the physics, if any."""
        return self._core.fault

    @property
    def camera(self) -> CameraConfig | None:
        """Camera settings, or None when the camera is off."""
        return self._core.camera.config

    @property
    def model(self) -> mujoco.MjModel:
        """The compiled ``MjModel`` the arm steps: read it, never change it.

        For forward kinematics beside the arm, make your own ``mujoco.MjData(arm.model)``, write
        the published joint positions into its ``qpos`` and call ``mujoco.mj_kinematics``: the
        arm's own ``MjData`` belongs to its stepping task (reach it with ``call_in_sim``).
        """
        return self._core.model

    @property
    def keep_out(self) -> tuple[KeepOut, ...]:
        """The keep-out boxes of Safety rule 8 (``open_arm(keep_out=...)``), world frame [m]."""
        return self._core.keep_out

    @property
    def active_goal(self) -> GoalHandle | None:
        """The safe_move goal executing or canceling now, whoever sent it, or None.

        A viewer uses it to follow and cancel goals it did not send (``handle.feedback()``,
        ``handle.cancel()``).
        """
        return self._core.supervisor.active

    def joint_states(self, queue_size: int = 10) -> Subscription[JointState]:
        """Joint states at 50 Hz of sim time; keeps the newest ``queue_size`` unread."""
        return self._core.joint_states.topic.subscribe(queue_size)

    def frames(self, queue_size: int = 1) -> Subscription[Frame]:
        """Camera frames at the camera rate; rendered only while somebody subscribes."""
        camera = self._core.camera
        if camera.config is None:
            raise RenderError("the camera is off: open the arm with camera=True to get frames")
        if camera.error is not None:
            raise camera.error
        return camera.topic.subscribe(queue_size)

    def statistics(self) -> Statistics:
        """Counters and realtime lateness of the stepping task."""
        return self._core.statistics()

    def lateness_mark(self) -> int:
        """The number of batches whose lateness has been recorded so far: a mark for ``lateness``."""
        return self._core.pacing.lateness_mark()

    def lateness(self, since: int | None = None) -> npt.NDArray[np.float64]:
        """How late each batch of control ticks began behind the wall clock [s], oldest first,
        shape (batches,): those after the mark ``since`` (a ``lateness_mark()``), or with None the
        whole record (it keeps the newest 100 000). Empty for a fast arm."""
        return self._core.pacing.lateness(since)

    def paced(self) -> AbstractContextManager[None]:
        """A context manager: within it a fast arm's sim time keeps to the wall clock, as a
        realtime arm's does, instead of racing ahead (the clock rule still holds). An arm kept up
        after its work (``--hold``) waits instead of spinning a core. A realtime arm, or one
        already paced by an outer block, is left as it is."""
        return self._core.pacing.held()

    def add_observer(self, observer: Observer) -> Callable[[], None]:
        """Watch every control tick and every change of plan (``arm_async.events``).

        Observers run inside the stepping task and must be quick; one that raises stops the arm.
        Returns the function that detaches the observer.
        """
        return self._core.add_observer(observer)

    # -- parameters ----------------------------------------------------------------------------

    @property
    def params(self) -> Params:
        """The arm_mover parameters; each goal reads them when ``start_move`` is called."""
        return self._core.params

    # -- commands and goals --------------------------------------------------------------------

    def command(self, *target: float | Mapping[str, float]) -> None:
        """Stream a position target [rad] (the lesson's ``joint_N_position_controller/command``).

        ``arm.command(q1, q2, ...)`` in joint order, or ``arm.command({"joint_2": 0.5})`` (the
        joints not named keep their current target). The arm follows it through ruckig within
        the kinematic limits: jerk-limited, never a step. It is not clamped to the safe zone
        (that is safe_move's job) and preempts a running goal at the next tick.

        Raises:
            InvalidCommand: (a ``ValueError``) a value that is not a finite number within
                ±1000 rad, the wrong number of values, an unknown joint name, a target too far to
                reach within the longest plan at the live ``max_velocity``, or the previous
                command's planning failure. Nothing is changed.
        """
        self._intake.command(target)

    async def start_move(
        self, *target: float | Mapping[str, float], clamp: bool = True, speed: float = 1.0
    ) -> GoalHandle:
        """Send a safe_move goal; returns its handle once the stepping task has accepted it.

        Args:
            target: The target angles [rad]: N values in joint order (``start_move(1.57, 1.57)``),
                or a mapping by joint name whose missing joints keep their current target.
            clamp: Clamp an out-of-zone target into the safe zone (the lesson's behaviour); with
                False such a target is rejected.
            speed: Fraction in (0, 1] of the kinematic limits to use for this goal.

        Raises:
            GoalRejected: a value that is not a finite number within ±1000 rad, the wrong number
                of values or an unknown joint name, a bad ``speed`` or ``clamp``, with
                ``clamp=False`` a target outside the safe zone, or a goal that cannot be planned
                (too long, or the arm moves too fast toward a bound of the zone to stop inside it).
                Nothing running is disturbed.
        """
        return await self._decided(self._submit_move(target, clamp, speed))

    async def _decided(self, request: GoalRequest) -> GoalHandle:
        """``start_move``'s waiting half: the handle once the stepping task accepted the goal."""
        return await self._intake.decided(request)

    def _submit_move(
        self, target: tuple[float | Mapping[str, float], ...], clamp: object, speed: object
    ) -> GoalRequest:
        """``start_move``'s synchronous half: validate, clamp, snapshot the parameters and queue the
        goal (the remote server keeps the request, to withdraw it when a cancel overtakes it)."""
        return self._intake.move(target, clamp, speed)

    async def safe_move(
        self, *target: float | Mapping[str, float], clamp: bool = True, speed: float = 1.0
    ) -> MoveResult:
        """Move to the target (clamped into the safe zone) and return when the arm is there.

        Returns the ``MoveResult`` on success; otherwise raises ``MoveAborted``, ``MoveCanceled``
        or ``MovePreempted`` carrying it. If the awaiting task is cancelled (a cancel scope, a
        cancelled task group), the goal is cancelled, the arm brakes, and the cancellation
        propagates. Arguments as ``start_move``.
        """
        handle = await self.start_move(*target, clamp=clamp, speed=speed)
        try:
            result = await handle.wait()
        except BaseException:
            handle.cancel()
            raise
        if result.status is not GoalStatus.SUCCEEDED:
            raise _OUTCOME_ERRORS[result.status](result)
        return result

    async def call_in_sim(self, fn: Callable[[mujoco.MjModel, mujoco.MjData], T]) -> T:
        """Run ``fn(model, data)`` inside the stepping task at the next tick boundary.

        The one sanctioned way to read or change ``MjData`` (apply an external force, inspect
        contacts, ...). ``fn`` must be quick and must not keep references to ``data``.
        """
        call = self._core.requests.submit_call(fn)
        await call.event.wait()
        if call.error is not None:
            raise call.error
        return call.result  # type: ignore[no-any-return]

    async def aclose(self) -> None:
        """Cancel every goal, brake, stop the physics (idempotent; the block's end does it too)."""
        with anyio.CancelScope(shield=True):
            await self._core.shutdown()
