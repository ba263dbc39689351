"""``open_arm`` and the ``Arm`` users write against.

Everything here runs in the caller's tasks and talks to the stepping task (``_core.Core``) only
through synchronous, non-blocking requests; only the waits are async.
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import AsyncIterator, Callable, Mapping
from contextlib import asynccontextmanager
from typing import TypeVar

import anyio

import scenes

from ._core import Core, Statistics
from ._mujoco import mujoco
from .camera import CameraConfig
from .errors import (
    GoalRejected,
    InvalidCommand,
    MoveAborted,
    MoveCanceled,
    MoveError,
    MovePreempted,
    RenderError,
)
from .goals import GoalHandle, GoalStatus, MoveResult
from .messages import Frame, JointState
from .params import Params
from .scene import JOINTS, load_scene
from .topics import Subscription

__all__ = ("Arm", "open_arm")

log = logging.getLogger("arm_async.arm_mover")

T = TypeVar("T")

#: Largest joint angle accepted in a request [rad].
MAX_ANGLE = 1000.0

_OUTCOME_ERRORS: Mapping[GoalStatus, type[MoveError]] = {
    GoalStatus.ABORTED: MoveAborted,
    GoalStatus.CANCELED: MoveCanceled,
    GoalStatus.PREEMPTED: MovePreempted,
}


@asynccontextmanager
async def open_arm(
    scene: str | os.PathLike[str] | mujoco.MjModel = scenes.DEFAULT,
    *,
    realtime: bool = False,
    camera: bool | CameraConfig = True,
    params: Mapping[str, float] | None = None,
    start: tuple[float, float] | None = None,
) -> AsyncIterator[Arm]:
    """Open a simulated arm; its stepping task runs exactly as long as the block.

    Args:
        scene: An embedded scene's name (default ``"simple_arm"``), an MJCF path or an MjModel.
        realtime: Pace sim time to the wall clock (True) or run as fast as possible (False, the
            default: deterministic, and what tests and batch jobs want).
        camera: True for the lesson's camera (640x480 RGB8, 30 Hz, 1.4 rad FOV), a
            ``CameraConfig`` for other settings, False for none (no OpenGL needed).
        params: Initial arm_mover parameters (see ``arm_async.params.PARAMS``).
        start: Initial joint angles [rad]; default the scene's ``home`` keyframe.

    Leaving the block cancels every goal, brakes the arm to a stop, then stops the physics,
    whether the block ends normally, by an exception or by cancellation.
    """
    cam = CameraConfig() if camera is True else (camera or None)
    if cam is not None and not isinstance(cam, CameraConfig):
        raise TypeError(f"camera must be a bool or a CameraConfig, got {camera!r}")
    live = Params(params)
    first = None if start is None else _angles("start", start)
    core = Core(load_scene(scene), params=live, realtime=bool(realtime), camera=cam, start=first)
    core.start_camera()
    body_error: BaseException | None = None
    try:
        async with anyio.create_task_group() as tg:
            await tg.start(core.run)
            arm = Arm(core)
            core.go()
            try:
                yield arm
            except BaseException as exc:  # noqa: BLE001 - re-raised below, unwrapped by the task group
                body_error = exc
            finally:
                with anyio.CancelScope(shield=True):
                    await core.shutdown()
    except BaseExceptionGroup as group:
        # The stepping task failed (e.g. a SafetyViolation): raise its error itself.
        if len(group.exceptions) == 1:
            raise group.exceptions[0] from None
        raise
    if body_error is not None:
        raise body_error


def _angles(what: str, values: object, error: type[ValueError] = InvalidCommand) -> tuple[float, float]:
    try:
        items = list(values)  # type: ignore[call-overload]
    except TypeError:
        raise error(f"{what} must be two joint angles [rad], got {values!r}") from None
    if len(items) != 2:
        raise error(f"{what} must be two joint angles [rad] (joint_1, joint_2), got {len(items)} values")
    return _angle(f"{what} joint_1", items[0], error), _angle(f"{what} joint_2", items[1], error)


def _angle(what: str, value: object, error: type[ValueError] = InvalidCommand) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise error(f"{what} must be a number of radians, got {value!r} ({type(value).__name__})")
    x = float(value)
    if not math.isfinite(x) or abs(x) > MAX_ANGLE:
        raise error(f"{what} must be finite and within ±{MAX_ANGLE:g} rad, got {x!r}")
    return x


class Arm:
    """A simulated simple_arm: streams, commands, the safe_move action, parameters, sim time."""

    def __init__(self, core: Core) -> None:
        self._core = core

    def __repr__(self) -> str:
        mode = "realtime" if self._core.realtime else "fast"
        return f"<Arm scene={self._core.scene.name!r} {mode} t={self.time:.3f}s>"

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
        s = _nonnegative("seconds", seconds)
        await self._core.sleep_until(self._core.tick + math.ceil(s / self.dt - 1e-9))

    async def wait_until(self, t: float) -> None:
        """Wait until sim time ``t`` [s] (returns at once when it has passed)."""
        s = _nonnegative("t", t)
        await self._core.sleep_until(math.ceil(s / self.dt - 1e-9))

    # -- state and streams ---------------------------------------------------------------------

    @property
    def joint_names(self) -> tuple[str, ...]:
        """``("joint_1", "joint_2")``."""
        return JOINTS

    @property
    def joint_state(self) -> JointState:
        """The latest published joint state."""
        return self._core.latest

    @property
    def fault(self) -> Exception | None:
        """The ``SimulationError`` that stopped the physics, if any."""
        return self._core.fault

    @property
    def camera(self) -> CameraConfig | None:
        """Camera settings, or None when the camera is off."""
        return self._core.camera

    def joint_states(self, queue_size: int = 10) -> Subscription[JointState]:
        """Joint states at 50 Hz of sim time; keeps the newest ``queue_size`` unread."""
        return self._core.joint_states.subscribe(queue_size)

    def frames(self, queue_size: int = 1) -> Subscription[Frame]:
        """Camera frames at the camera rate; rendered only while somebody subscribes."""
        if self._core.camera is None:
            raise RenderError("the camera is off: open the arm with camera=True to get frames")
        return self._core.frames.subscribe(queue_size)

    def statistics(self) -> Statistics:
        """Counters and realtime lateness of the stepping task."""
        return self._core.statistics()

    # -- parameters ----------------------------------------------------------------------------

    @property
    def params(self) -> Params:
        """The arm_mover parameters; read at each goal's acceptance."""
        return self._core.params

    # -- commands and goals --------------------------------------------------------------------

    def command(self, joint_1: float, joint_2: float) -> None:
        """Stream a position target [rad] (the lesson's ``joint_N_position_controller/command``).

        The arm follows it through ruckig within the kinematic limits: jerk-limited, never a step.
        It is not clamped to the safe zone (that is safe_move's job) and preempts a running goal
        at the next tick. Raises ``InvalidCommand`` (a ``ValueError``) for a non-finite or
        non-numeric value, changing nothing.
        """
        target = (_angle("joint_1", joint_1), _angle("joint_2", joint_2))
        self._core.submit_command(target)

    async def start_move(
        self, joint_1: float, joint_2: float, *, clamp: bool = True, speed: float = 1.0
    ) -> GoalHandle:
        """Send a safe_move goal; returns its handle once the stepping task has started it.

        Args:
            joint_1: Target angle of joint_1 [rad].
            joint_2: Target angle of joint_2 [rad].
            clamp: Clamp an out-of-zone target into the safe zone (the lesson's behaviour); with
                False such a target is rejected.
            speed: Fraction in (0, 1] of the kinematic limits to use for this goal.

        Raises:
            GoalRejected: a non-finite or non-numeric target or speed, or with ``clamp=False`` a
                target outside the safe zone. Nothing running is disturbed.
        """
        core = self._core
        core.check_open()
        requested = (_angle("joint_1", joint_1, GoalRejected), _angle("joint_2", joint_2, GoalRejected))
        if isinstance(speed, bool) or not isinstance(speed, (int, float)) or not 0 < speed <= 1:
            raise GoalRejected(f"speed must be a number in (0, 1], got {speed!r}")
        if not isinstance(clamp, bool):
            raise GoalRejected(f"clamp must be True or False, got {clamp!r}")
        params = core.params.snapshot()
        stamp = {"sim_time": core.time}
        log.info("GoToPositionRequest Received - j1:%s, j2:%s", requested[0], requested[1], extra=stamp)
        zone = params.zone
        target, clamped = zone.clamp(requested)
        for j, was in enumerate(clamped):
            if not was:
                continue
            lo, hi = zone.lower[j], zone.upper[j]
            if not clamp:
                raise GoalRejected(
                    f"joint_{j + 1} target {requested[j]:g} rad is outside the safe zone "
                    f"[{lo:g}, {hi:g}] rad (clamp=False)"
                )
            log.warning(
                "j%d is out of bounds, valid range (%g,%g), clamping to: %g",
                j + 1, lo, hi, target[j], extra=stamp,
            )
        handle = GoalHandle(
            core.next_goal_id(), requested, target, clamped, float(speed), core.time  # type: ignore[arg-type]
        )
        core.submit_goal(handle, params)
        try:
            await handle._started.wait()
        except BaseException:
            handle.cancel()
            raise
        return handle

    async def safe_move(
        self, joint_1: float, joint_2: float, *, clamp: bool = True, speed: float = 1.0
    ) -> MoveResult:
        """Move to the target (clamped into the safe zone) and return when the arm is there.

        Returns the ``MoveResult`` on success; otherwise raises ``MoveAborted``, ``MoveCanceled``
        or ``MovePreempted`` carrying it. If the awaiting task is cancelled (a cancel scope, a
        cancelled task group), the goal is cancelled, the arm brakes, and the cancellation
        propagates. Arguments as ``start_move``.
        """
        handle = await self.start_move(joint_1, joint_2, clamp=clamp, speed=speed)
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
        call = self._core.submit_call(fn)
        await call.event.wait()
        if call.error is not None:
            raise call.error
        return call.result

    async def aclose(self) -> None:
        """Cancel every goal, brake, stop the physics (idempotent; the block's end does it too)."""
        with anyio.CancelScope(shield=True):
            await self._core.shutdown()


def _nonnegative(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name} must be a number of sim seconds, got {value!r}")
    x = float(value)
    if not (math.isfinite(x) and x >= 0):
        raise ValueError(f"{name} must be finite and >= 0 s, got {x!r}")
    return x

