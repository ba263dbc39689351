"""arm_async: the ROS simple_arm lesson as structured-concurrency robotics.

``async with open_arm() as arm: await arm.safe_move(1.57, 1.57)`` — an anyio action over a MuJoCo
arm that follows time-optimal, jerk-limited ruckig trajectories inside a safe zone.

Importing arm_async selects headless rendering (``MUJOCO_GL=egl``) unless ``MUJOCO_GL`` is already
set; this must happen before mujoco is first imported, so import arm_async first.
"""

from __future__ import annotations

import os as _os

_os.environ.setdefault("MUJOCO_GL", "egl")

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
from .messages import Frame, JointState
from .nodes import look_away, simple_mover
from .params import PARAMS, Params
from .topics import Subscription

__version__ = "0.1.0"

__all__ = (
    "PARAMS",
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
