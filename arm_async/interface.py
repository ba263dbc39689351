"""The arm interface: what every arm offers, in this process (``Arm``) or across the wire (``RemoteArm``).

Write a node, a viewer or a test against ``ArmLike`` and it runs on either arm unchanged:

    async def wave(arm: ArmLike) -> None:
        await arm.safe_move(1.0, 0.5)
        await arm.sleep(0.5)

``LocalArmLike`` adds what only an arm whose stepping task runs in this process can offer: the
``MjModel``, observers of every control tick (``arm_async.events``), calls inside the stepping
task, the goal executing now, the stepping task's statistics and lateness record, and pacing a
fast arm to the wall clock. The live view and the recording take a ``LocalArmLike``. ``Arm``
satisfies both; ``RemoteArm`` satisfies ``ArmLike`` (mypy checks both, and
``tests/test_interface.py`` compares their signatures with these).

The return types are the common ones: ``Arm.start_move`` returns a ``GoalHandle`` and
``RemoteArm.start_move`` a ``RemoteGoalHandle`` (a ``GoalHandle``); their timeout scopes are
both a ``DeadlineScope``; ``RemoteArm.params`` is a ``RemoteParams`` (a ``Params``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from contextlib import AbstractContextManager
from typing import TYPE_CHECKING, Protocol, TypeVar

if TYPE_CHECKING:
    import numpy as np
    import numpy.typing as npt

    from ._core import Statistics
    from ._mujoco import mujoco
    from ._scopes import DeadlineScope
    from .camera import CameraConfig
    from .events import Observer
    from .goals import GoalHandle, MoveResult
    from .keep_out import KeepOut
    from .messages import Frame, JointState
    from .params import Params
    from .topics import Subscription

__all__ = ("ArmLike", "LocalArmLike")

T = TypeVar("T")


class ArmLike(Protocol):
    """What ``Arm`` and ``RemoteArm`` both offer: sim time, streams, commands, goals, parameters.

    Every time is sim time [s] of the arm; every angle is [rad] (or [m] for a slide joint), in
    the order of ``joint_names``. See ``Arm`` for each member's full contract and errors.
    """

    # -- time ----------------------------------------------------------------------------------

    @property
    def time(self) -> float:
        """Sim time [s] (a remote arm: the latest heard from its server)."""
        ...

    @property
    def dt(self) -> float:
        """Control period [s]."""
        ...

    @property
    def realtime(self) -> bool:
        """Whether sim time is paced to the wall clock."""
        ...

    async def sleep(self, seconds: float) -> None:
        """Wait ``seconds`` [s] of sim time."""
        ...

    async def wait_until(self, t: float) -> None:
        """Wait until sim time ``t`` [s]."""
        ...

    def move_on_at(self, t: float) -> DeadlineScope:
        """A cancel scope cancelled at sim time ``t`` [s]."""
        ...

    def move_on_after(self, seconds: float) -> DeadlineScope:
        """A cancel scope cancelled ``seconds`` [s] of sim time from now."""
        ...

    def fail_at(self, t: float) -> DeadlineScope:
        """Like ``move_on_at``, but leaving the scope by its deadline raises ``TimeoutError``."""
        ...

    def fail_after(self, seconds: float) -> DeadlineScope:
        """Like ``move_on_after``, but leaving the scope by its deadline raises ``TimeoutError``."""
        ...

    # -- state and streams ---------------------------------------------------------------------

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The arm's joints, in the order of every tuple it takes and gives."""
        ...

    @property
    def home(self) -> tuple[float, ...]:
        """The scene's ``home`` keyframe for the arm's joints [rad or m]."""
        ...

    @property
    def joint_state(self) -> JointState:
        """The latest joint state."""
        ...

    @property
    def camera(self) -> CameraConfig | None:
        """Camera settings, or None when the camera is off."""
        ...

    @property
    def params(self) -> Params:
        """The arm_mover parameters; each goal reads them when ``start_move`` is called."""
        ...

    def joint_states(self, queue_size: int = 10) -> Subscription[JointState]:
        """Joint states at 50 Hz of sim time; keeps the newest ``queue_size`` unread."""
        ...

    def frames(self, queue_size: int = 1) -> Subscription[Frame]:
        """Camera frames at the camera rate (raises ``RenderError`` when the camera is off)."""
        ...

    # -- commands and goals --------------------------------------------------------------------

    def command(self, *target: float | Mapping[str, float]) -> None:
        """Stream a position target [rad] (``InvalidCommand`` on bad input)."""
        ...

    async def start_move(
        self, *target: float | Mapping[str, float], clamp: bool = True, speed: float = 1.0
    ) -> GoalHandle:
        """Send a safe_move goal; its handle once accepted (``GoalRejected`` on bad input).
        ``speed`` is a fraction in (0, 1] of the kinematic limits."""
        ...

    async def safe_move(
        self, *target: float | Mapping[str, float], clamp: bool = True, speed: float = 1.0
    ) -> MoveResult:
        """Move to the target and return when the arm is there (arguments as ``start_move``)."""
        ...

    async def aclose(self) -> None:
        """Close the arm (a remote arm: this client's connection); idempotent."""
        ...


class LocalArmLike(ArmLike, Protocol):
    """An ``ArmLike`` whose stepping task runs in this process (``Arm``): the live view's and the
    recording's arm."""

    @property
    def fault(self) -> Exception | None:
        """The ``SimulationError`` that stopped the physics, if any."""
        ...

    @property
    def model(self) -> mujoco.MjModel:
        """The compiled ``MjModel`` the arm steps: read it, never change it."""
        ...

    @property
    def active_goal(self) -> GoalHandle | None:
        """The safe_move goal executing or canceling now, whoever sent it, or None."""
        ...

    @property
    def keep_out(self) -> tuple[KeepOut, ...]:
        """The keep-out boxes of Safety rule 8, world frame [m]."""
        ...

    def statistics(self) -> Statistics:
        """Counters and realtime lateness of the stepping task."""
        ...

    def lateness_mark(self) -> int:
        """The number of batches whose lateness has been recorded so far: a mark for ``lateness``."""
        ...

    def lateness(self, since: int | None = None) -> npt.NDArray[np.float64]:
        """How late each batch began behind the wall clock [s], oldest first: those after the mark
        ``since`` (a ``lateness_mark()``), or with None the whole record. Empty for a fast arm."""
        ...

    def paced(self) -> AbstractContextManager[None]:
        """A context manager within which a fast arm's sim time keeps to the wall clock."""
        ...

    def add_observer(self, observer: Observer) -> Callable[[], None]:
        """Watch every control tick and change of plan; returns the function that detaches it."""
        ...

    async def call_in_sim(self, fn: Callable[[mujoco.MjModel, mujoco.MjData], T]) -> T:
        """Run ``fn(model, data)`` inside the stepping task at the next tick boundary."""
        ...


if TYPE_CHECKING:  # mypy (the project's configuration checks arm_async) proves both arms satisfy these

    from .arm import Arm
    from .remote.client import RemoteArm

    def _satisfied(arm: Arm, remote: RemoteArm) -> None:
        _local: LocalArmLike = arm
        _remote: ArmLike = remote
