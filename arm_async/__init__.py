"""arm_async: the ROS simple_arm lesson as structured-concurrency robotics.

``async with open_arm() as arm: await arm.safe_move(1.57, 1.57)`` — an anyio action over a MuJoCo
arm that follows time-optimal, jerk-limited ruckig trajectories inside a safe zone.

Importing arm_async selects headless rendering (``MUJOCO_GL=egl``) unless ``MUJOCO_GL`` is already
set; this must happen before mujoco is first imported, so import arm_async first.
"""

from __future__ import annotations

import os as _os

_os.environ.setdefault("MUJOCO_GL", "egl")

from ._core import Statistics  # noqa: E402
from .arm import Arm, open_arm  # noqa: E402
from .camera import CameraConfig  # noqa: E402
from .errors import (  # noqa: E402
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
from .goals import Feedback, GoalHandle, GoalStatus, MoveResult  # noqa: E402
from .messages import Frame, JointState  # noqa: E402
from .config import LaunchConfig  # noqa: E402
from .nodes import look_away, simple_mover  # noqa: E402
from .params import PARAMS, Params  # noqa: E402
from .topics import Subscription  # noqa: E402

__version__ = "0.1.0"

__all__ = (
    "Arm",
    "ArmClosed",
    "ArmError",
    "CameraConfig",
    "ConfigError",
    "Feedback",
    "Frame",
    "GoalHandle",
    "GoalRejected",
    "GoalStatus",
    "InvalidCommand",
    "InvalidInput",
    "JointState",
    "LaunchConfig",
    "MoveAborted",
    "MoveCanceled",
    "MoveError",
    "MovePreempted",
    "MoveResult",
    "PARAMS",
    "ParameterError",
    "Params",
    "PlanningError",
    "RenderError",
    "SceneError",
    "SimulationError",
    "Statistics",
    "Subscription",
    "look_away",
    "open_arm",
    "simple_mover",
)
