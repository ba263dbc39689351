"""Kinematic limits, the safe zone, and the joint state a plan starts from.

All three are immutable and validated at construction: a malformed value raises
``InvalidInput`` (a ``ValueError``) naming the field and its valid range.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

from . import validate as v
from .errors import InvalidInput

__all__ = ("Clamped", "JointLimits", "SafeZone", "State")


@dataclass(frozen=True, slots=True)
class JointLimits:
    """Per-joint kinematic limits, all strictly positive.

    Attributes:
        max_velocity: |velocity| bound per joint [rad/s].
        max_acceleration: |acceleration| bound per joint [rad/s²].
        max_jerk: |jerk| bound per joint [rad/s³].
    """

    max_velocity: tuple[float, ...]
    max_acceleration: tuple[float, ...]
    max_jerk: tuple[float, ...]

    def __post_init__(self) -> None:
        n = _length("max_velocity", self.max_velocity)
        for name in ("max_velocity", "max_acceleration", "max_jerk"):
            object.__setattr__(self, name, v.limit(name, getattr(self, name), n))

    @classmethod
    def uniform(cls, dofs: int, velocity: float, acceleration: float, jerk: float) -> JointLimits:
        """The same limits for each of ``dofs`` joints ([rad/s], [rad/s²], [rad/s³])."""
        return cls((velocity,) * dofs, (acceleration,) * dofs, (jerk,) * dofs)

    @property
    def dofs(self) -> int:
        """Number of joints."""
        return len(self.max_velocity)

    def scaled(self, speed: float) -> JointLimits:
        """These limits with velocity, acceleration and jerk multiplied by ``speed`` in (0, 1]."""
        s = v.number("speed", speed, 0.0, 1.0, open_low=True)
        if s == 1.0:
            return self

        def scale(xs: tuple[float, ...]) -> tuple[float, ...]:
            return tuple(max(x * s, v.MIN_LIMIT) for x in xs)

        return JointLimits(scale(self.max_velocity), scale(self.max_acceleration), scale(self.max_jerk))

    def admits(self, state: State) -> bool:
        """Whether a motion can start from ``state`` within these limits.

        For every joint: ``|v| <= max_velocity``, ``|a| <= max_acceleration``, and the velocity
        reached when the acceleration is cut to zero at the jerk limit, ``r = v + a·|a| / (2·max_jerk)``,
        within the velocity limit: ``|r| <= max_velocity·(1 - 1e-6)`` when the acceleration
        pushes the velocity away from zero (or from rest), ``|r| <= max_velocity`` when it brakes
        it. A state that fails this (the limits were lowered under a moving arm) must first brake
        within limits that cover it (``covering``).
        """
        for v0, a0, vmax, amax, jmax in zip(
            state.velocity, state.acceleration, self.max_velocity, self.max_acceleration, self.max_jerk, strict=True
        ):
            if abs(v0) > vmax or abs(a0) > amax:
                return False
            if a0 != 0.0:
                runout = abs(v0 + a0 * abs(a0) / (2 * jmax))
                if runout > (vmax * (1 - 1e-6) if a0 * v0 >= 0.0 else vmax):
                    return False
        return True

    def covering(self, state: State) -> JointLimits:
        """These limits widened just enough to contain ``state`` and its jerk-limited run-out:
        velocity to ``|v| + a²/(2·max_jerk)``, acceleration to ``|a|``; jerk unchanged."""
        grow = 1 + 1e-12  # rounding room, so ruckig sees the state strictly inside
        vmax = tuple(
            max(m, (abs(v0) + a0 * a0 / (2 * j)) * grow)
            for m, v0, a0, j in zip(self.max_velocity, state.velocity, state.acceleration, self.max_jerk, strict=True)
        )
        amax = tuple(max(m, abs(a0) * grow) for m, a0 in zip(self.max_acceleration, state.acceleration, strict=True))
        if vmax == self.max_velocity and amax == self.max_acceleration:
            return self
        return JointLimits(vmax, amax, self.max_jerk)

    def widest(self, other: JointLimits) -> JointLimits:
        """The componentwise larger of these limits and ``other`` (same joints)."""
        if other.dofs != self.dofs:
            raise InvalidInput(f"limits have {self.dofs} joints, other limits {other.dofs}")

        def pick(a: tuple[float, ...], b: tuple[float, ...]) -> tuple[float, ...]:
            return tuple(map(max, a, b))

        return JointLimits(
            pick(self.max_velocity, other.max_velocity),
            pick(self.max_acceleration, other.max_acceleration),
            pick(self.max_jerk, other.max_jerk),
        )


class Clamped(NamedTuple):
    """A target after clamping: the position [rad] and, per joint, whether it was moved."""

    position: tuple[float, ...]
    clamped: tuple[bool, ...]


@dataclass(frozen=True, slots=True)
class SafeZone:
    """Lower and upper joint angles [rad] that no commanded position may leave.

    Attributes:
        lower: Smallest allowed angle per joint [rad].
        upper: Largest allowed angle per joint [rad]; ``lower[i] <= upper[i]``.
    """

    lower: tuple[float, ...]
    upper: tuple[float, ...]

    def __post_init__(self) -> None:
        n = _length("lower", self.lower)
        lower = v.position("lower", self.lower, n)
        upper = v.position("upper", self.upper, n)
        for i, (lo, hi) in enumerate(zip(lower, upper, strict=True)):
            if lo > hi:
                raise InvalidInput(
                    f"lower[{i}] = {lo!r} is above upper[{i}] = {hi!r}: each lower bound must be "
                    f"<= its upper bound"
                )
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)

    @classmethod
    def widest(cls, dofs: int) -> SafeZone:
        """The widest zone there is: ±``MAX_POSITION`` on every joint."""
        return cls((-v.MAX_POSITION,) * dofs, (v.MAX_POSITION,) * dofs)

    @property
    def dofs(self) -> int:
        """Number of joints."""
        return len(self.lower)

    def contains(self, position: tuple[float, ...] | list[float], tol: float = 0.0) -> bool:
        """Whether every joint of ``position`` [rad] lies in the zone, widened by ``tol`` [rad]."""
        return all(lo - tol <= p <= hi + tol for p, lo, hi in zip(position, self.lower, self.upper, strict=True))

    def clamp(self, target: object) -> Clamped:
        """Clamp ``target`` [rad] into the zone (the lesson's ``clamp_at_boundaries``)."""
        t = v.position("target", target, self.dofs)
        out = tuple(min(max(p, lo), hi) for p, lo, hi in zip(t, self.lower, self.upper, strict=True))
        return Clamped(out, tuple(a != b for a, b in zip(t, out, strict=True)))


class State(NamedTuple):
    """Kinematic state of the joints: position [rad], velocity [rad/s], acceleration [rad/s²]."""

    position: tuple[float, ...]
    velocity: tuple[float, ...]
    acceleration: tuple[float, ...]

    @classmethod
    def at_rest(cls, position: object) -> State:
        """A state at ``position`` [rad] with zero velocity and acceleration."""
        p = v.position("position", position, _length("position", position))
        zero = (0.0,) * len(p)
        return cls(p, zero, zero)

    def validated(self, dofs: int) -> State:
        """This state checked for ``dofs`` joints and finite values, as float tuples. A position
        within ``ZONE_TOLERANCE`` past ±``MAX_POSITION`` (a plan's rounding) is clipped onto it."""
        return State(
            v.reference("position", self.position, dofs),
            v.signed("velocity", self.velocity, dofs),
            v.signed("acceleration", self.acceleration, dofs),
        )


def _length(name: str, values: object) -> int:
    try:
        n = len(values)  # type: ignore[arg-type]
    except TypeError:
        raise InvalidInput(f"{name} must be a sequence of numbers, got {values!r}") from None
    if isinstance(values, (str, bytes)) or n == 0:
        raise InvalidInput(f"{name} must be a non-empty sequence of numbers, got {values!r}")
    return n
