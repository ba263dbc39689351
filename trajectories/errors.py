"""The errors of the ``trajectories`` package.

``TrajectoryError`` is the root; ``InvalidInput`` (a ``ValueError``) is raised before any planning
when an argument is malformed, ``PlanningError`` (a ``RuntimeError``) when a well-formed request
cannot be planned. ``arm_async`` re-exports both as part of its own error hierarchy.
"""

from __future__ import annotations

__all__ = ("InvalidInput", "PlanningError", "TrajectoryError")


class TrajectoryError(Exception):
    """Root of every error raised by ``trajectories``."""


class InvalidInput(TrajectoryError, ValueError):
    """A limit, zone, state or target is malformed; the message names the field and valid range."""


class PlanningError(TrajectoryError, RuntimeError):
    """A valid request could not be planned (too long, or rejected by ruckig); says what was asked."""
