"""The error hierarchy of arm_async.

``ArmError`` is the root. Errors about bad input are also ``ValueError``s, errors about the
simulation also ``RuntimeError``s. A move that ends without success raises a ``MoveError``
subclass from ``Arm.safe_move`` that carries the ``MoveResult``. Planning failures are
``trajectories.PlanningError`` (re-exported here), and the trajectory package's malformed-input
error ``trajectories.InvalidInput`` is a ``ValueError`` too.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from trajectories import InvalidInput, PlanningError

if TYPE_CHECKING:
    from .goals import MoveResult

__all__ = (
    "ArmClosed",
    "ArmError",
    "ConfigError",
    "GoalRejected",
    "InvalidCommand",
    "InvalidInput",
    "MoveAborted",
    "MoveCanceled",
    "MoveError",
    "MovePreempted",
    "ParameterError",
    "PlanningError",
    "RenderError",
    "SceneError",
    "SimulationError",
)


class ArmError(Exception):
    """Root of every error arm_async raises."""


class SceneError(ArmError, ValueError):
    """The scene is unknown, its MJCF does not compile, or it lacks what the arm needs."""


class RenderError(ArmError, RuntimeError):
    """The camera renderer could not start (no EGL, no OpenGL); ``camera=False`` avoids it."""


class InvalidCommand(ArmError, ValueError):
    """A joint command is not a finite number in range; nothing was changed."""


class GoalRejected(ArmError, ValueError):
    """A move request was refused before acceptance; the running goal is undisturbed."""


class ParameterError(ArmError, ValueError):
    """A parameter name or value is invalid; no parameter was changed."""


class ConfigError(ArmError, ValueError):
    """A launch/config file cannot be read or holds an invalid value; names the file and key."""


class SimulationError(ArmError, RuntimeError):
    """The physics diverged (non-finite state); the arm stops stepping and aborts its goals."""


class ArmClosed(ArmError, RuntimeError):
    """The arm was used after its ``open_arm`` block ended."""


class MoveError(ArmError):
    """A move ended without success; ``result`` is its ``MoveResult``."""

    def __init__(self, result: MoveResult) -> None:
        super().__init__(f"{result.status.name}: {result.message}")
        self.result = result


class MoveAborted(MoveError):
    """The move was aborted: obstructed, not reached in time, planning or simulation failure."""


class MoveCanceled(MoveError):
    """The move was canceled and the arm braked to a stop."""


class MovePreempted(MoveError):
    """A newer goal or an ``Arm.command`` took over the arm."""
