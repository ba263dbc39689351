"""arm_async: the ROS simple_arm lesson as structured-concurrency robotics.

``async with open_arm() as arm: await arm.safe_move(1.57, 1.57)`` — an anyio action over a MuJoCo
arm that follows time-optimal, jerk-limited ruckig trajectories inside a safe zone.

The names below are imported on first use, so ``import arm_async`` (and the pytest plugin, and
``arm-async --help``) loads neither MuJoCo nor the stepping task. Right before arm_async first
imports mujoco it selects headless rendering (``MUJOCO_GL=egl``) unless ``MUJOCO_GL`` is set; a
``MUJOCO_GL`` whose backend cannot load disables only the camera (see ``arm_async._mujoco``).
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ._core import Statistics
    from .arm import Arm, open_arm
    from .camera import CameraConfig
    from .config import LaunchConfig
    from .errors import (
        ArmClosed,
        ArmError,
        ConfigError,
        GoalRejected,
        InvalidCommand,
        InvalidInput,
        MoveAborted,
        MoveCanceled,
        MoveError,
        MovePreempted,
        ParameterError,
        PlanningError,
        RenderError,
        SceneError,
        SimulationError,
    )
    from .goals import Feedback, GoalHandle, GoalStatus, MoveResult
    from .interface import ArmLike, LocalArmLike
    from .keep_out import KeepOut
    from .messages import Frame, JointState
    from .nodes import look_away, simple_mover
    from .params import PARAMS, Params
    from .remote import ConnectionLost, RemoteArm, connect, serve
    from .topics import Subscription

    __version__: str

__all__ = (
    "PARAMS",
    "Arm",
    "ArmClosed",
    "ArmError",
    "ArmLike",
    "CameraConfig",
    "ConfigError",
    "ConnectionLost",
    "Feedback",
    "Frame",
    "GoalHandle",
    "GoalRejected",
    "GoalStatus",
    "InvalidCommand",
    "InvalidInput",
    "JointState",
    "KeepOut",
    "LaunchConfig",
    "LocalArmLike",
    "MoveAborted",
    "MoveCanceled",
    "MoveError",
    "MovePreempted",
    "MoveResult",
    "ParameterError",
    "Params",
    "PlanningError",
    "RemoteArm",
    "RenderError",
    "SceneError",
    "SimulationError",
    "Statistics",
    "Subscription",
    "connect",
    "look_away",
    "open_arm",
    "serve",
    "simple_mover",
)

_ERRORS = (
    "ArmClosed", "ArmError", "ConfigError", "GoalRejected", "InvalidCommand", "InvalidInput", "MoveAborted",
    "MoveCanceled", "MoveError", "MovePreempted", "ParameterError", "PlanningError", "RenderError", "SceneError",
    "SimulationError",
)
#: Where each public name lives.
_MODULES: dict[str, str] = {
    "Statistics": "._core",
    "Arm": ".arm", "open_arm": ".arm",
    "CameraConfig": ".camera",
    "LaunchConfig": ".config",
    **{name: ".errors" for name in _ERRORS},
    "Feedback": ".goals", "GoalHandle": ".goals", "GoalStatus": ".goals", "MoveResult": ".goals",
    "ArmLike": ".interface", "LocalArmLike": ".interface",
    "KeepOut": ".keep_out",
    "Frame": ".messages", "JointState": ".messages",
    "look_away": ".nodes", "simple_mover": ".nodes",
    "PARAMS": ".params", "Params": ".params",
    "Subscription": ".topics",
    "ConnectionLost": ".remote", "RemoteArm": ".remote", "connect": ".remote", "serve": ".remote",
}


def _version() -> str:
    """The installed distribution's version (the single source: pyproject.toml)."""
    from importlib import metadata

    try:
        return metadata.version("arm_async")
    except metadata.PackageNotFoundError:  # run from a source tree that was never installed
        return "0+unknown"


def __getattr__(name: str) -> Any:
    if name == "__version__":
        value: Any = _version()
    elif name in _MODULES:
        value = getattr(import_module(_MODULES[name], __name__), name)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value  # later lookups are plain attribute reads
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__, "__version__"})
