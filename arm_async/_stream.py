"""Streamed position commands (``Arm.command``) turned into pass-through targets.

Each sample's velocity is estimated from the one before it; the reference then aims where the
stream will be one sample period later, passing through at that velocity, so it runs alongside the
stream instead of stopping at every sample. A stream that sends no next sample within 1.5 periods
has stopped: the reference then comes to rest on its last value.
"""

from __future__ import annotations

import math

__all__ = ("STREAM_GAP", "CommandStream")

#: Longest gap between two commands that still counts as one stream [s].
STREAM_GAP = 0.5
#: Fraction of the velocity limit a pass-through may ask for.
VELOCITY_MARGIN = 0.95


class CommandStream:
    """The state of one command stream, in control ticks of ``dt`` [s]."""

    __slots__ = ("_dt", "_last", "deadline")

    def __init__(self, dt: float) -> None:
        self._dt = dt
        self._last: tuple[int, tuple[float, ...]] | None = None
        self.deadline = 0
        """Tick by which the next sample must arrive, or the stream has stopped."""

    @property
    def last(self) -> tuple[float, ...] | None:
        """The latest sample [rad]."""
        return None if self._last is None else self._last[1]

    def restart(self) -> None:
        """Forget the samples: the next one starts a new stream."""
        self._last = None

    def sample(
        self, tick: int, target: tuple[float, ...], max_velocity: tuple[float, ...]
    ) -> tuple[tuple[float, ...], tuple[float, ...] | None]:
        """Take the sample ``target`` [rad] at ``tick``; returns (aim [rad], velocity [rad/s] or
        None when the reference should stop at ``target``)."""
        last, self._last = self._last, (tick, target)
        if last is None or not 0 < tick - last[0] <= STREAM_GAP / self._dt:
            return target, None
        gap = tick - last[0]
        span = gap * self._dt
        velocity = tuple(
            min(max((x - y) / span, -VELOCITY_MARGIN * vmax), VELOCITY_MARGIN * vmax)
            for x, y, vmax in zip(target, last[1], max_velocity)
        )
        self.deadline = tick + math.ceil(1.5 * gap)
        return tuple(x + v * span for x, v in zip(target, velocity)), velocity
