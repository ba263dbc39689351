"""Conversion of user input to validated float tuples (shared by every public type)."""

from __future__ import annotations

import math
from collections.abc import Iterable
from numbers import Real

from .errors import InvalidInput

__all__ = ("InvalidInput", "limit", "position", "real", "vector")

#: Largest magnitude accepted for a joint position [rad]; beyond it ruckig loses precision.
MAX_POSITION = 1.0e3
#: Largest accepted kinematic limit (velocity [rad/s], acceleration [rad/s²], jerk [rad/s³]).
MAX_LIMIT = 1.0e6
#: Smallest accepted kinematic limit, in the same units.
MIN_LIMIT = 1.0e-3


def real(name: str, value: object, low: float, high: float, *, open_low: bool = False) -> float:
    """Return ``value`` as a float in ``[low, high]`` (``(low, high]`` with ``open_low``)."""
    if type(value) is not float and (isinstance(value, bool) or not isinstance(value, Real)):
        raise InvalidInput(f"{name} must be a real number, got {value!r} ({type(value).__name__})")
    x = float(value)
    bad = not math.isfinite(x) or x > high or (x <= low if open_low else x < low)
    if bad:
        bracket = "(" if open_low else "["
        raise InvalidInput(f"{name} must be finite and in {bracket}{low:g}, {high:g}], got {x!r}")
    return x


def vector(
    name: str, values: object, n: int, low: float, high: float, *, open_low: bool = False
) -> tuple[float, ...]:
    """Return ``values`` as an ``n``-tuple of floats, each in the range given to ``real``."""
    if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
        raise InvalidInput(f"{name} must be a sequence of {n} numbers, got {values!r}")
    items = list(values)
    if len(items) != n:
        raise InvalidInput(f"{name} must have {n} values (one per joint), got {len(items)}")
    return tuple(
        real(f"{name}[{i}]", v, low, high, open_low=open_low) for i, v in enumerate(items)
    )


def position(name: str, values: object, n: int) -> tuple[float, ...]:
    """Return joint positions [rad], each finite and within ±``MAX_POSITION``."""
    return vector(name, values, n, -MAX_POSITION, MAX_POSITION)


def signed(name: str, values: object, n: int) -> tuple[float, ...]:
    """Return a velocity or acceleration per joint, each finite and within ±``MAX_LIMIT``."""
    return vector(name, values, n, -MAX_LIMIT, MAX_LIMIT)


def limit(name: str, values: object, n: int) -> tuple[float, ...]:
    """Return positive kinematic limits, each in ``[MIN_LIMIT, MAX_LIMIT]``."""
    return vector(name, values, n, MIN_LIMIT, MAX_LIMIT)
