"""Time-optimal, jerk-limited joint trajectories over ruckig that never leave the safe zone.

Synchronous and free of MuJoCo and anyio: plan offline with ``plan_move``/``plan_brake``, or run
a ``Stepper`` in a control loop. See ``trajectories.plan`` for the safe-zone rule.
"""

from __future__ import annotations

from .errors import InvalidInput, PlanningError, TrajectoryError
from .limits import Clamped, JointLimits, SafeZone, State
from .plan import MAX_DURATION, ZONE_TOLERANCE, Plan, PlanKind, Sample, plan_brake, plan_hold, plan_move, plan_pass
from .stepper import Stepper
from .validate import MAX_LIMIT, MAX_POSITION, MIN_LIMIT

__all__ = (
    "MAX_DURATION",
    "MAX_LIMIT",
    "MAX_POSITION",
    "MIN_LIMIT",
    "ZONE_TOLERANCE",
    "Clamped",
    "InvalidInput",
    "JointLimits",
    "Plan",
    "PlanKind",
    "PlanningError",
    "SafeZone",
    "Sample",
    "State",
    "Stepper",
    "TrajectoryError",
    "plan_brake",
    "plan_hold",
    "plan_move",
    "plan_pass",
)
