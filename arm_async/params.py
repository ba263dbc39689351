"""The arm_mover parameters: the lesson's rosparams, plus kinematic limits and tolerances.

``Arm.params`` is a live, validated mapping. Every change is checked as a whole before it
applies, so an invalid value raises ``ParameterError`` (a ``ValueError``) and changes nothing;
``update`` sets several at once atomically. Goals read the parameters once, when ``start_move``
is called: a change applies to the next goal, never to a running one.

The parameters follow the arm (``specs_for``): ``min_joint_N_angle`` / ``max_joint_N_angle`` for
each joint N = 1, 2, ... (defaults: the joint's MJCF ``range`` when it is limited, else the
lesson's 0 and 2π on simple_arm and [-2π, 2π] elsewhere), and ``max_velocity``,
``max_acceleration`` and ``max_jerk``, each one number for every joint or a list of one per joint
(``max_velocity`` defaults to, and is bounded by, the joints' velocity-servo ``ctrlrange`` where
MJCF has one, else it defaults to the lesson's 1 rad/s and the caller owns it up to 1000;
acceleration 2, jerk 10, the caller's). ``PARAMS`` is simple_arm's table. ``Params.spec(name)``
gives each parameter's default, unit, valid range and where they come from.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from os import PathLike
from typing import TYPE_CHECKING, Any, NamedTuple, NoReturn, TypeAlias

from trajectories import MAX_POSITION, JointLimits, SafeZone
from trajectories.validate import number

from ._toml import read_toml
from .errors import ParameterError

if TYPE_CHECKING:
    from .scene import Scene

__all__ = ("PARAMS", "ParamSet", "ParamSpec", "Params", "Value", "specs_for")

#: A parameter's value: one number, or (per-joint limits) one number per joint.
Value: TypeAlias = float | tuple[float, ...]


class ParamSpec(NamedTuple):
    """One parameter: its default, unit, valid range ``[low, high]`` and meaning; ``per_joint``
    parameters take one number for every joint or a list of one per joint.

    ``highs``, when not None, is each joint's own upper bound (``high`` is then the largest): one
    number for every joint must be within the smallest. ``source`` says where the default and the
    range come from: the model (an MJCF ``range``, a velocity servo's ``ctrlrange``), the lesson,
    or nowhere but arm_async's own bounds, in which case the caller owns the value.
    """

    default: Value
    unit: str
    low: float
    high: float
    doc: str
    per_joint: bool = False
    source: str = ""
    highs: tuple[float, ...] | None = None

    def range_text(self) -> str:
        """The valid range as text, e.g. ``[0.01, 1]`` or ``[0.001, 3.14 / 3.14 / 6.28]`` per joint."""
        if self.highs is not None and len(set(self.highs)) > 1:
            return f"[{self.low:g}, {' / '.join(f'{h:g}' for h in self.highs)}]"
        return f"[{self.low:g}, {self.high:g}]"


_ANGLE = (-MAX_POSITION, MAX_POSITION)
#: The lesson's defaults where a scene says nothing.
DEFAULT_VELOCITY = 1.0
DEFAULT_ACCELERATION = 2.0
DEFAULT_JERK = 10.0


#: Safety rule 8's default ``collision_margin`` and its largest value [m].
COLLISION_MARGIN = 0.005
MAX_COLLISION_MARGIN = 0.1

#: The source of a value the model does not give: the caller owns it.
CALLER_OWNS = "arm_async's default and bounds; the model states none: the caller owns it"


def _tolerances(unit: str) -> dict[str, ParamSpec]:
    own = "arm_async's default and bounds"
    return {
        "goal_tolerance": ParamSpec(0.01, unit, 1e-4, 1.0, "success: every joint this close to the target",
                                    source=own),
        "stopped_velocity": ParamSpec(0.01, f"{unit}/s", 1e-4, 1.0, "success/cancel: every joint slower than this",
                                      source=own),
        "path_tolerance": ParamSpec(0.1, unit, 1e-3, 10.0, "abort when tracking error exceeds this", source=own),
        "goal_time_tolerance": ParamSpec(1.0, "s", 0.0, 60.0, "abort when not at the goal this long after the plan",
                                         source=own),
        "collision_margin": ParamSpec(COLLISION_MARGIN, "m", 0.0, MAX_COLLISION_MARGIN,
                                      "Safety rule 8: closest two collision geoms may come", source=own),
    }


def _zone(n: int, unit: str, lows: list[float], highs: list[float], sources: list[str]) -> dict[str, ParamSpec]:
    specs = {}
    bound = f"; bounds: arm_async's ±{MAX_POSITION:g}"
    for j in range(n):
        specs[f"min_joint_{j + 1}_angle"] = ParamSpec(lows[j], unit, *_ANGLE,
                                                      f"lower bound of joint {j + 1}'s safe zone",
                                                      source=sources[j] + bound)
        specs[f"max_joint_{j + 1}_angle"] = ParamSpec(highs[j], unit, *_ANGLE,
                                                      f"upper bound of joint {j + 1}'s safe zone",
                                                      source=sources[j] + bound)
    return specs


#: simple_arm's parameters, in display order (the lesson's rosparams and their defaults).
PARAMS: Mapping[str, ParamSpec] = {
    **_zone(2, "rad", [0.0, 0.0], [2 * math.pi, 2 * math.pi], ["default: the lesson's [0, 2π]"] * 2),
    "max_velocity": ParamSpec(1.0, "rad/s", 0.01, 1.0, "joint speed limit (the URDF's 1.0 rad/s at most)", True,
                              "the lesson's URDF joint limit, 1.0 rad/s (the MJCF's velocity servos have no "
                              "ctrlrange)"),
    "max_acceleration": ParamSpec(2.0, "rad/s^2", 0.01, 100.0, "joint acceleration limit", True, CALLER_OWNS),
    "max_jerk": ParamSpec(10.0, "rad/s^3", 0.01, 10000.0, "joint jerk limit", True, CALLER_OWNS),
    **_tolerances("rad"),
}


def specs_for(scene: Scene) -> Mapping[str, ParamSpec]:
    """The parameters of ``scene``'s arm, with their defaults from the model."""
    if scene.is_lesson and scene.dofs == 2:
        return PARAMS
    n = scene.dofs
    unit = "m" if all(scene.slide) else "rad" if not any(scene.slide) else "rad or m"
    lows = [r[0] if r else -2 * math.pi for r in scene.ranges]
    highs = [r[1] if r else 2 * math.pi for r in scene.ranges]
    sources = ["default: the joint's MJCF range" if r else "default: arm_async's [-2π, 2π] (the joint is unlimited)"
               for r in scene.ranges]
    return {
        **_zone(n, unit, lows, highs, sources),
        "max_velocity": _velocity(scene.velocity_limits, f"{unit}/s"),
        "max_acceleration": ParamSpec(DEFAULT_ACCELERATION, f"{unit}/s^2", 0.001, 1e5, "joint acceleration limit",
                                      True, CALLER_OWNS),
        "max_jerk": ParamSpec(DEFAULT_JERK, f"{unit}/s^3", 0.001, 1e6, "joint jerk limit", True, CALLER_OWNS),
        **_tolerances(unit),
    }


#: Upper bound of ``max_velocity`` where the model states no velocity limit [rad/s or m/s].
MAX_VELOCITY = 1000.0


def _velocity(limits: tuple[float | None, ...], unit: str) -> ParamSpec:
    """``max_velocity``: default and upper bound from the velocity servos' ``ctrlrange`` where the
    model has one on every joint (a joint's ``actuatorfrcrange`` limits force, not speed: it does
    not count), else the lesson's 1 and arm_async's bound, and the caller owns it."""
    if any(limits):
        highs = tuple(MAX_VELOCITY if v is None else float(v) for v in limits)
        defaults = tuple(DEFAULT_VELOCITY if v is None else float(v) for v in limits)
        default: Value = defaults[0] if len(set(defaults)) == 1 else defaults
        owned = [str(j + 1) for j, v in enumerate(limits) if v is None]
        source = "the model: each joint's velocity servo ctrlrange"
        if owned:
            source += (f"; joint {', '.join(owned)} states none: the lesson's default 1, and the caller owns it "
                       f"up to arm_async's {MAX_VELOCITY:g}")
        return ParamSpec(default, unit, 0.001, max(highs), "joint speed limit (the velocity servos' ctrlrange at most)",
                         True, source, highs)
    return ParamSpec(DEFAULT_VELOCITY, unit, 0.001, MAX_VELOCITY, "joint speed limit", True,
                     f"the lesson's default 1; the model states no velocity limit (no velocity servo ctrlrange): "
                     f"the caller owns it, up to arm_async's {MAX_VELOCITY:g}")


def _joints(specs: Mapping[str, ParamSpec]) -> int:
    return sum(1 for name in specs if name.startswith("min_joint_"))


class _Frozen(dict[str, "Value"]):
    """A dict that refuses changes (it still pickles, copies and compares as a dict)."""

    __slots__ = ()

    def _refuse(self, *args: object, **kwargs: object) -> NoReturn:
        raise TypeError("a parameter snapshot is read-only: set arm.params[name] (validated) instead")

    __setitem__ = __delitem__ = clear = pop = popitem = setdefault = update = __ior__ = _refuse

    def __reduce__(self) -> tuple[type[dict[str, Value]], tuple[dict[str, Value]]]:
        return dict, (dict(self),)

    def __copy__(self) -> _Frozen:
        return self

    def __deepcopy__(self, memo: dict[int, object]) -> _Frozen:
        return self


@dataclass(frozen=True, slots=True)
class ParamSet:
    """A consistent snapshot of every parameter, as a goal sees it from its ``start_move`` to its end."""

    values: Mapping[str, Value]
    """Every parameter's value, read-only (per-joint values are tuples)."""
    _derived: dict[str, Any] = field(default_factory=dict, init=False, repr=False, compare=False)
    """``zone`` and ``limits``, made once (the values never change): each goal reads them twice."""

    def __post_init__(self) -> None:
        # A snapshot is shared by every goal that saw it, the monitor and the bridges: nobody may
        # write through it (that would skip the validation ``Params.update`` does).
        object.__setattr__(self, "values", _Frozen({k: tuple(v) if isinstance(v, list) else v
                                                    for k, v in self.values.items()}))

    def __reduce__(self) -> tuple[type[ParamSet], tuple[dict[str, Value]]]:
        return ParamSet, (dict(self.values),)

    @property
    def dofs(self) -> int:
        """Number of joints."""
        return _joints(self.values)  # type: ignore[arg-type]

    @property
    def zone(self) -> SafeZone:
        """The safe zone [rad or m]."""
        zone: SafeZone | None = self._derived.get("zone")
        if zone is None:
            v, n = self.values, self.dofs
            zone = SafeZone(
                tuple(float(v[f"min_joint_{j + 1}_angle"]) for j in range(n)),  # type: ignore[arg-type]
                tuple(float(v[f"max_joint_{j + 1}_angle"]) for j in range(n)),  # type: ignore[arg-type]
            )
            self._derived["zone"] = zone
        return zone

    @property
    def limits(self) -> JointLimits:
        """The kinematic limits, per joint."""
        limits: JointLimits | None = self._derived.get("limits")
        if limits is None:
            n = self.dofs

            def per(key: str) -> tuple[float, ...]:
                return _expand(self.values[key], n)

            limits = JointLimits(per("max_velocity"), per("max_acceleration"), per("max_jerk"))
            self._derived["limits"] = limits
        return limits

    def __getattr__(self, name: str) -> Any:
        try:
            return self.values[name]
        except KeyError:
            raise AttributeError(name) from None


def _expand(value: Value, n: int) -> tuple[float, ...]:
    return value if isinstance(value, tuple) else (float(value),) * n


def _check(specs: Mapping[str, ParamSpec], name: str, value: object) -> Value:
    spec = specs.get(name)
    if spec is None:
        raise ParameterError(f"unknown parameter {name!r}; valid names: {', '.join(specs)}")
    highs = spec.highs
    if spec.per_joint and not isinstance(value, (str, bytes)) and hasattr(value, "__len__"):
        items = list(value)  # type: ignore[call-overload]
        n = _joints(specs)
        if len(items) != n:
            raise ParameterError(f"{name} must be one number or a list of {n} (one per joint), got {len(items)} values")
        return tuple(
            number(f"{name}[{i}]", x, spec.low, spec.high if highs is None else highs[i], unit=spec.unit,
                   error=ParameterError)
            for i, x in enumerate(items)
        )
    high = spec.high if highs is None else min(highs)  # one number for every joint: within each one's bound
    return number(name, value, spec.low, high, unit=spec.unit, error=ParameterError)


def _check_all(values: Mapping[str, Value], n: int, changed: Iterable[str] = ()) -> None:
    changed = set(changed)
    for j in range(1, n + 1):
        low, high = f"min_joint_{j}_angle", f"max_joint_{j}_angle"
        lo, hi = values[low], values[high]
        if lo > hi:  # type: ignore[operator]
            kept = high if low in changed and high not in changed else low if high in changed and low not in changed \
                else None
            hint = f" ({kept} keeps its value: change both together)" if kept else ""
            raise ParameterError(f"{low} ({lo:g}) must be <= {high} ({hi:g}){hint}")


class Params(Mapping[str, Value]):
    """The live parameters of one arm (``arm.params``): read like a dict, set with validation.

    Args:
        values: Initial values (checked like ``update``).
        specs: The parameters that exist (``specs_for(scene)``; simple_arm's ``PARAMS`` by default).
    """

    def __init__(self, values: Mapping[str, object] | None = None, specs: Mapping[str, ParamSpec] = PARAMS) -> None:
        self.specs = specs
        """Every parameter's default, unit, range and meaning."""
        self._n = _joints(specs)
        self._values: dict[str, Value] = {k: s.default for k, s in specs.items()}
        self._snapshot: ParamSet | None = None
        if values:
            self.update(values)

    def __getitem__(self, name: str) -> Value:
        if name not in self._values:
            raise ParameterError(f"unknown parameter {name!r}; valid names: {', '.join(self.specs)}")
        return self._values[name]

    def __contains__(self, name: object) -> bool:
        return name in self._values

    def spec(self, name: str) -> ParamSpec:
        """The default, unit, valid range, meaning and source of the parameter ``name``."""
        spec = self.specs.get(name)
        if spec is None:
            raise ParameterError(f"unknown parameter {name!r}; valid names: {', '.join(self.specs)}")
        return spec

    def get(self, name: str, default: Any = None) -> Any:
        """The value of ``name``, or ``default`` when there is no such parameter."""
        return self._values.get(name, default)

    def __setitem__(self, name: str, value: object) -> None:
        self.update({name: value})

    def __delitem__(self, name: str) -> None:
        raise ParameterError(f"parameters cannot be deleted; reset {name!r} with params.reset({name!r})")

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __repr__(self) -> str:
        def show(v: Value) -> str:
            return f"{v:g}" if isinstance(v, float) else "[" + ", ".join(f"{x:g}" for x in v) + "]"

        inner = ", ".join(f"{k}={show(v)}" for k, v in self._values.items())
        return f"Params({inner})"

    def update(self, values: Mapping[str, object] | None = None, /, **kwargs: object) -> None:
        """Set several parameters at once: all of them, or (on any error) none."""
        changes = dict(values or {}, **kwargs)
        new = dict(self._values)
        for name, value in changes.items():
            new[name] = _check(self.specs, name, value)
        _check_all(new, self._n, changes)
        self._values = new
        self._snapshot = None

    def reset(self, *names: str) -> None:
        """Restore the named parameters (all when none is named) to their defaults."""
        specs = self.specs
        self.update({n: specs[n].default if n in specs else None for n in names or specs})

    def snapshot(self) -> ParamSet:
        """An immutable copy of the current values (the same object until the next change)."""
        if self._snapshot is None:
            self._snapshot = ParamSet(self._values)
        return self._snapshot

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
