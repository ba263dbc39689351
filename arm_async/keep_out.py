"""Keep-out boxes: regions of the world the arm's collision geoms must stay out of (Safety rule 8).

A ``KeepOut`` is an axis-aligned box in the world frame, given by its center and its half sizes
[m]. ``open_arm(..., keep_out=[...])``, the ``[[keep_out]]`` tables of a launch config and
``--keep-out CX,CY,CZ,HX,HY,HZ`` on the command line declare them; ``arm.keep_out`` lists them.
The stepping task treats each box as one more obstacle of the scene: no commanded configuration
brings a collision geom of the arm closer to it than ``collision_margin``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from trajectories.validate import number

from .errors import ConfigError

__all__ = ("MAX_EXTENT", "KeepOut", "keep_outs", "parse_keep_out")

#: Largest |coordinate| of a box's center and largest half size [m]: far beyond any arm's reach,
#: near enough that MuJoCo's geometry stays exact.
MAX_EXTENT = 1000.0


@dataclass(frozen=True, slots=True)
class KeepOut:
    """An axis-aligned box in the world frame that the arm must stay out of.

    Args:
        center: The box's center (x, y, z) [m], each within ±``MAX_EXTENT``.
        half_size: Its half sizes along x, y, z [m], each in (0, ``MAX_EXTENT``].

    Raises:
        ConfigError: (a ``ValueError``) not three finite numbers each, or a bound passed.
    """

    center: tuple[float, float, float]
    half_size: tuple[float, float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _triple("center", self.center, -MAX_EXTENT, MAX_EXTENT, False))
        object.__setattr__(self, "half_size", _triple("half_size", self.half_size, 0.0, MAX_EXTENT, True))

    def __str__(self) -> str:
        c, h = self.center, self.half_size
        return (f"keep-out box at ({c[0]:g}, {c[1]:g}, {c[2]:g}) m, "
                f"half size ({h[0]:g}, {h[1]:g}, {h[2]:g}) m")

    def contains(self, point: Iterable[float]) -> bool:
        """Whether ``point`` (x, y, z) [m] lies inside the box or on its boundary."""
        return all(abs(p - c) <= h for p, c, h in zip(point, self.center, self.half_size, strict=True))


def _triple(name: str, value: object, low: float, high: float, open_low: bool) -> tuple[float, float, float]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or not hasattr(value, "__iter__"):
        raise ConfigError(f"KeepOut {name} must be three numbers (x, y, z) [m], got {value!r}")
    items = list(value)
    if len(items) != 3:
        raise ConfigError(f"KeepOut {name} must be three numbers (x, y, z) [m], got {len(items)} values")
    x, y, z = (number(f"KeepOut {name}[{i}]", v, low, high, unit="m", open_low=open_low, error=ConfigError)
               for i, v in enumerate(items))
    return x, y, z


def keep_outs(boxes: object) -> tuple[KeepOut, ...]:
    """``boxes`` (an iterable of ``KeepOut``) as a tuple; ``ConfigError`` naming anything else."""
    if boxes is None:
        return ()
    if isinstance(boxes, (KeepOut, str, bytes)) or not hasattr(boxes, "__iter__"):
        raise ConfigError(f"keep_out must be a list of arm_async.KeepOut boxes, got {boxes!r}")
    out = tuple(boxes)
    for i, box in enumerate(out):
        if not isinstance(box, KeepOut):
            raise ConfigError(f"keep_out[{i}] must be an arm_async.KeepOut(center=..., half_size=...), got {box!r}")
    return out


def parse_keep_out(text: str) -> KeepOut:
    """A box from ``CX,CY,CZ,HX,HY,HZ`` [m] (``--keep-out``); ``ConfigError`` saying what is wrong."""
    parts = text.split(",")
    if len(parts) != 6:
        raise ConfigError(f"--keep-out needs six numbers CX,CY,CZ,HX,HY,HZ [m] (center, then half sizes), "
                          f"got {text!r}")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise ConfigError(f"--keep-out {text!r}: every one of CX,CY,CZ,HX,HY,HZ must be a number [m]") from None
    return KeepOut(center=(values[0], values[1], values[2]), half_size=(values[3], values[4], values[5]))
