"""A stop that begins later: the plan being followed up to a tick, then a brake from there.

Safety rule 8 may forbid braking at once (the brake from here would pass through something the
plan avoids); the stop then follows the plan already checked up to the first tick from which a
checked brake exists, and brakes there. ``Spliced`` is that motion as one ``trajectories.Plan``:
the stepper follows it like any other, and it is continuous where the brake takes over (the brake
was planned from the plan's exact state at that tick).
"""

from __future__ import annotations

from trajectories import Plan, PlanKind

__all__ = ("Spliced",)


class Spliced(Plan):
    """``head`` from its tick ``start`` to its tick ``switch``, then ``tail`` from its start.

    Args:
        head: The plan being followed.
        start: The tick of ``head`` the stepper is at now (this plan's tick 0).
        switch: The tick of ``head`` where ``tail`` takes over (``tail`` starts from its state there).
        tail: The brake (or the hold) that ends the motion.
        dt: Control period [s].
    """

    __slots__ = ("_dt", "_head", "_start", "_switch", "_tail")

    def __init__(self, head: Plan, start: int, switch: int, tail: Plan, dt: float) -> None:
        super().__init__([], tail.target, kind=PlanKind.BRAKE)
        self._head, self._start, self._switch, self._tail, self._dt = head, start, switch, tail, dt
        self.duration = (switch - start) * dt + tail.duration

    def __repr__(self) -> str:
        return (f"Spliced({self._head!r} from tick {self._start} to {self._switch}, then {self._tail!r}, "
                f"duration={self.duration:.6f})")

    def sample(self, t: float) -> tuple[list[float], list[float], list[float]]:
        """As ``Plan.sample``; at tick times the head and the tail are sampled at their own ticks,
        exactly as they were checked."""
        dt = self._dt
        k = round(t / dt)
        if abs(t - k * dt) > 1e-9 * dt:  # between ticks: plain time arithmetic
            span = (self._switch - self._start) * dt
            return self._head.sample(self._start * dt + t) if t < span else self._tail.sample(t - span)
        if k <= self._switch - self._start:
            return self._head.sample((self._start + k) * dt)
        return self._tail.sample((k - (self._switch - self._start)) * dt)

    def samples(self, times: list[float]) -> list[tuple[list[float], list[float], list[float]]]:
        return [self.sample(t) for t in times]

    def position_extrema(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Bounds of the commanded positions [rad]: the head's over its whole plan (a superset of
        its part here) and the tail's."""
        (a, b), (c, d) = self._head.position_extrema(), self._tail.position_extrema()
        return tuple(map(min, a, c)), tuple(map(max, b, d))

    def max_speed(self) -> tuple[float, ...]:
        """Bound of |velocity| per joint [rad/s]: the head's over its whole plan and the tail's."""
        return tuple(map(max, self._head.max_speed(), self._tail.max_speed()))

    def _jerk(self, t: float) -> tuple[float, ...]:
        span = (self._switch - self._start) * self._dt
        if t < span:
            return self._head._jerk(self._start * self._dt + t)
        return self._tail._jerk(t - span)
