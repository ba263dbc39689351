"""The one rule for user input: "a finite number in a range", and vectors of them.

Shared by ``trajectories`` and ``arm_async``: every public type and call converts its numeric
input here, so the wording of an error and the bounds it names are the same everywhere. Each
function takes the error class to raise (a ``ValueError`` subclass), so each package raises its
own typed error.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from numbers import Integral, Real

from .errors import InvalidInput

__all__ = (
    "MAX_LIMIT",
    "MAX_POSITION",
    "MIN_LIMIT",
    "ZONE_TOLERANCE",
    "integer",
    "limit",
    "number",
    "position",
    "reference",
    "signed",
    "vector",
)

#: Largest magnitude accepted for a joint position [rad or m]; beyond it ruckig loses precision.
#: The one definition of the ±1000 rad bound: arm_async's commands, goals and parameters use it.
MAX_POSITION = 1.0e3
#: The one rounding allowance of position bounds [rad]: a plan whose exact position extrema pass a
#: zone's bound by at most this much stays inside it (plans that end exactly on a bound land within
#: it), the monitor checks the reference against the zone by this much, and a planned state within
#: this much past ±``MAX_POSITION`` (ruckig's rounding) is clipped onto it, never refused. The
#: reference itself never passes ±``MAX_POSITION``: the plans clip their samples where they may.
ZONE_TOLERANCE = 1e-10
#: Largest accepted kinematic limit (velocity [rad/s], acceleration [rad/s²], jerk [rad/s³]).
MAX_LIMIT = 1.0e6
#: Smallest accepted kinematic limit, in the same units.
MIN_LIMIT = 1.0e-3


def _interval(low: float, high: float, open_low: bool, open_high: bool) -> str:
    return f"{'(' if open_low else '['}{low:g}, {high:g}{')' if open_high else ']'}"


def number(
    name: str,
    value: object,
    low: float = -math.inf,
    high: float = math.inf,
    *,
    unit: str = "",
    open_low: bool = False,
    open_high: bool = False,
    error: type[ValueError] = InvalidInput,
) -> float:
    """Return ``value`` as a finite float in the interval ``low``..``high``.

    Bools, strings, None and other non-reals are refused as well as NaN, ±inf and values out of
    range; the message names ``name``, the interval and ``unit``, e.g.
    ``speed must be finite and in (0, 1], got 2.0``. With no bound on either side it names none:
    ``stamp must be a number, got 'x'``, ``stamp must be finite, got inf`` (the wire's messages).
    """
    unbounded = low == -math.inf and high == math.inf and not unit
    if type(value) is not float and (isinstance(value, bool) or not isinstance(value, Real)):
        if unbounded:
            raise error(f"{name} must be a number, got {value!r}")
        span = _interval(low, high, open_low, open_high) + (f" {unit}" if unit else "")
        raise error(f"{name} must be a number in {span}, got {value!r} ({type(value).__name__})")
    try:
        x = float(value)
    except OverflowError:  # an int too large for a float (a JSON number of 400 digits)
        span = "" if unbounded else f" and in {_interval(low, high, open_low, open_high)}{f' {unit}' if unit else ''}"
        raise error(f"{name} must be finite{span}, got an integer of {len(str(value))} digits") from None
    if unbounded and not math.isfinite(x):
        raise error(f"{name} must be finite, got {x!r}")
    below = x <= low if open_low else x < low
    above = x >= high if open_high else x > high
    if below or above or not math.isfinite(x):
        span = _interval(low, high, open_low, open_high) + (f" {unit}" if unit else "")
        raise error(f"{name} must be finite and in {span}, got {x!r}")
    return x


def integer(
    name: str, value: object, low: int, high: int, *, unit: str = "", error: type[ValueError] = InvalidInput
) -> int:
    """Return ``value`` as an int in ``[low, high]`` (bools and floats are refused)."""
    if isinstance(value, bool) or not isinstance(value, Integral) or not low <= int(value) <= high:
        span = f"[{low}, {high}]" + (f" {unit}" if unit else "")
        raise error(f"{name} must be an integer in {span}, got {value!r}")
    return int(value)


def vector(
    name: str,
    values: object,
    n: int,
    low: float,
    high: float,
    *,
    unit: str = "",
    open_low: bool = False,
    error: type[ValueError] = InvalidInput,
) -> tuple[float, ...]:
    """Return ``values`` as an ``n``-tuple of floats, each checked by ``number``."""
    if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
        raise error(f"{name} must be a sequence of {n} numbers, got {values!r}")
    items = list(values)
    if len(items) != n:
        raise error(f"{name} must have {n} values (one per joint), got {len(items)}")
    out = []
    for i, v in enumerate(items):
        # the common case, checked without a call: NaN and ±inf fail the strict comparisons
        if type(v) is float and low < v < high:
            out.append(v)
        else:
            out.append(number(f"{name}[{i}]", v, low, high, unit=unit, open_low=open_low, error=error))
    return tuple(out)


def position(name: str, values: object, n: int) -> tuple[float, ...]:
    """Return joint positions [rad], each finite and within ±``MAX_POSITION``."""
    return vector(name, values, n, -MAX_POSITION, MAX_POSITION)


def reference(name: str, values: object, n: int) -> tuple[float, ...]:
    """Return a planned (not user-given) position [rad]: within ±``MAX_POSITION`` widened by
    ``ZONE_TOLERANCE``, clipped onto ±``MAX_POSITION``. ruckig's samples of a plan that ends on the
    bound can round an ulp past it; the state a new plan starts from must never be refused for that."""
    widened = vector(name, values, n, -MAX_POSITION - ZONE_TOLERANCE, MAX_POSITION + ZONE_TOLERANCE)
    return tuple(min(max(x, -MAX_POSITION), MAX_POSITION) for x in widened)


def signed(name: str, values: object, n: int) -> tuple[float, ...]:
    """Return a velocity or acceleration per joint, each finite and within ±``MAX_LIMIT``."""
    return vector(name, values, n, -MAX_LIMIT, MAX_LIMIT)


def limit(name: str, values: object, n: int) -> tuple[float, ...]:
    """Return positive kinematic limits, each in ``[MIN_LIMIT, MAX_LIMIT]``."""
    return vector(name, values, n, MIN_LIMIT, MAX_LIMIT)
