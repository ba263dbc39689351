"""The arm_mover parameters: the lesson's rosparams, plus kinematic limits and tolerances.

``Arm.params`` is a live, validated mapping. Every change is checked as a whole before it
applies, so an invalid value raises ``ParameterError`` (a ``ValueError``) and changes nothing;
``update`` sets several at once atomically. Goals read the parameters once, at acceptance: a
change applies to the next goal, never to a running one.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from os import PathLike
from typing import Any, NamedTuple

from trajectories import MAX_POSITION, JointLimits, SafeZone
from trajectories.validate import number

from ._toml import read_toml
from .errors import ParameterError

__all__ = ("PARAMS", "ParamSet", "ParamSpec", "Params")


class ParamSpec(NamedTuple):
    """One parameter: its default, unit, valid range and meaning."""

    default: float
    unit: str
    low: float
    high: float
    doc: str


_ANGLE = (-MAX_POSITION, MAX_POSITION)

#: Every parameter, in display order.
PARAMS: Mapping[str, ParamSpec] = {
    "min_joint_1_angle": ParamSpec(0.0, "rad", *_ANGLE, "lower bound of joint_1's safe zone"),
    "max_joint_1_angle": ParamSpec(2 * math.pi, "rad", *_ANGLE, "upper bound of joint_1's safe zone"),
    "min_joint_2_angle": ParamSpec(0.0, "rad", *_ANGLE, "lower bound of joint_2's safe zone"),
    "max_joint_2_angle": ParamSpec(2 * math.pi, "rad", *_ANGLE, "upper bound of joint_2's safe zone"),
    "max_velocity": ParamSpec(1.0, "rad/s", 0.01, 1.0, "joint speed limit (the URDF's 1.0 rad/s at most)"),
    "max_acceleration": ParamSpec(2.0, "rad/s^2", 0.01, 100.0, "joint acceleration limit"),
    "max_jerk": ParamSpec(10.0, "rad/s^3", 0.01, 10000.0, "joint jerk limit"),
    "goal_tolerance": ParamSpec(0.01, "rad", 1e-4, 1.0, "success: every joint this close to the target"),
    "stopped_velocity": ParamSpec(0.01, "rad/s", 1e-4, 1.0, "success/cancel: every joint slower than this"),
    "path_tolerance": ParamSpec(0.1, "rad", 1e-3, 10.0, "abort when tracking error exceeds this"),
    "goal_time_tolerance": ParamSpec(1.0, "s", 0.0, 60.0, "abort when not at the goal this long after the plan"),
}


@dataclass(frozen=True, slots=True)
class ParamSet:
    """A consistent snapshot of every parameter, as a goal sees it from acceptance to its end."""

    values: Mapping[str, float]

    @property
    def zone(self) -> SafeZone:
        """The safe zone [rad]."""
        v = self.values
        return SafeZone(
            (v["min_joint_1_angle"], v["min_joint_2_angle"]),
            (v["max_joint_1_angle"], v["max_joint_2_angle"]),
        )

    @property
    def limits(self) -> JointLimits:
        """The kinematic limits, the same for both joints."""
        v = self.values
        return JointLimits.uniform(2, v["max_velocity"], v["max_acceleration"], v["max_jerk"])

    def __getattr__(self, name: str) -> float:
        try:
            return self.values[name]
        except KeyError:
            raise AttributeError(name) from None


def _check(name: str, value: object) -> float:
    spec = PARAMS.get(name)
    if spec is None:
        raise ParameterError(f"unknown parameter {name!r}; valid names: {', '.join(PARAMS)}")
    return number(name, value, spec.low, spec.high, unit=spec.unit, error=ParameterError)


def _check_all(values: Mapping[str, float]) -> None:
    for j in (1, 2):
        lo, hi = values[f"min_joint_{j}_angle"], values[f"max_joint_{j}_angle"]
        if lo > hi:
            raise ParameterError(
                f"min_joint_{j}_angle ({lo:g}) must be <= max_joint_{j}_angle ({hi:g}); "
                "set both at once with params.update(...)"
            )


class Params(Mapping[str, float]):
    """The live parameters of one arm (``arm.params``): read like a dict, set with validation."""

    def __init__(self, values: Mapping[str, object] | None = None) -> None:
        self._values: dict[str, float] = {k: s.default for k, s in PARAMS.items()}
        if values:
            self.update(values)

    def __getitem__(self, name: str) -> float:
        if name not in self._values:
            raise ParameterError(f"unknown parameter {name!r}; valid names: {', '.join(PARAMS)}")
        return self._values[name]

    def __setitem__(self, name: str, value: object) -> None:
        self.update({name: value})

    def __delitem__(self, name: str) -> None:
        raise ParameterError(f"parameters cannot be deleted; reset {name!r} with params.reset({name!r})")

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __repr__(self) -> str:
        inner = ", ".join(f"{k}={v:g}" for k, v in self._values.items())
        return f"Params({inner})"

    def update(self, values: Mapping[str, object] | None = None, /, **kwargs: object) -> None:
        """Set several parameters at once: all of them, or (on any error) none."""
        changes = dict(values or {}, **kwargs)
        new = dict(self._values)
        for name, value in changes.items():
            new[name] = _check(name, value)
        _check_all(new)
        self._values = new

    def reset(self, *names: str) -> None:
        """Restore the named parameters (all when none is named) to their defaults."""
        self.update({n: PARAMS[n].default if n in PARAMS else None for n in names or PARAMS})

    def snapshot(self) -> ParamSet:
        """An immutable copy of the current values."""
        return ParamSet(dict(self._values))

    def load(self, path: str | PathLike[str]) -> None:
        """Set parameters from a TOML file: a flat table, or the ``[arm_mover]`` table of a config."""
        data = read_toml(path, ParameterError)
        table: Any = data.get("arm_mover", data)
        if not isinstance(table, Mapping):
            raise ParameterError(f"{path}: [arm_mover] must be a table of parameters")
        try:
            self.update(table)
        except ParameterError as exc:
            raise ParameterError(f"{path}: {exc}") from None
