"""The checks on what users hand an arm: joint targets, goal options, durations.

One module so that ``Arm`` (in the simulator's process) and ``RemoteArm`` (anywhere else) refuse the
same inputs with the same words. It imports neither MuJoCo nor the stepping task; every number goes
through the one rule, ``trajectories.validate.number``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from trajectories import MAX_POSITION
from trajectories.validate import number

__all__ = ("goal_options", "is_vector", "joint", "seconds", "targets", "vector")


def joint(name: str, value: object, error: type[ValueError]) -> float:
    """A joint angle [rad or m]: a finite number within ±``MAX_POSITION``."""
    return number(name, value, -MAX_POSITION, MAX_POSITION, unit="rad", error=error)


def is_vector(value: object) -> bool:
    """A sequence of numbers (a tuple, a list, a NumPy array), not a string or a mapping."""
    return hasattr(value, "__len__") and hasattr(value, "__getitem__") and not isinstance(value, (str, bytes, Mapping))


def vector(what: str, values: object, joints: tuple[str, ...], error: type[ValueError]) -> tuple[float, ...]:
    """One angle per joint of ``joints`` [rad or m]."""
    if not is_vector(values):
        raise error(f"{what} must be {len(joints)} joint angles [rad] ({', '.join(joints)}), got {values!r}")
    items = list(values)  # type: ignore[call-overload]
    if len(items) != len(joints):
        raise error(f"{what} must be {len(joints)} joint angles [rad] ({', '.join(joints)}), got {len(items)} values")
    return tuple(joint(f"{what} {name}", x, error) for name, x in zip(joints, items, strict=True))


def targets(
    values: tuple[object, ...], joints: tuple[str, ...], what: str, error: type[ValueError]
) -> tuple[float, ...] | dict[str, float]:
    """Joint targets [rad or m] from N positional values or one sequence of N (a tuple in joint
    order), or from one mapping by joint name (a checked dict: the joints it does not name keep the
    current target, which only the stepping task knows)."""
    if len(values) == 1 and isinstance(values[0], Mapping):
        named: dict[str, float] = {}
        for name, x in values[0].items():
            if name not in joints:
                raise error(f"{what}: unknown joint {name!r}; this arm's joints are {', '.join(joints)}")
            named[name] = joint(name, x, error)
        if not named:
            raise error(f"{what}: the mapping names no joint, so there is nothing to move; name at least one of "
                        f"{', '.join(joints)}")
        return named
    if len(values) == 1 and is_vector(values[0]):
        values = tuple(values[0])  # type: ignore[arg-type]
    if len(values) != len(joints):
        raise error(
            f"{what} takes {len(joints)} joint angles [rad] ({', '.join(joints)}) or a mapping by joint "
            f"name, got {len(values)} values"
        )
    return tuple(joint(name, x, error) for name, x in zip(joints, values, strict=True))


def goal_options(clamp: object, speed: object, error: type[ValueError]) -> tuple[bool, float]:
    """A goal's ``clamp`` (a bool) and ``speed`` (a fraction in (0, 1])."""
    checked = number("speed", speed, 0.0, 1.0, open_low=True, error=error)
    if not isinstance(clamp, bool):
        raise error(f"clamp must be True or False, got {clamp!r}")
    return clamp, checked


def seconds(name: str, value: object) -> float:
    """A duration or a sim time [s]: a finite number >= 0."""
    return number(name, value, 0.0, math.inf, unit="s", error=ValueError)
