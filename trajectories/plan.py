"""Time-optimal, jerk-limited plans over ruckig that never leave the safe zone.

The safe-zone rule
------------------
ruckig's Community edition ignores ``min_position``/``max_position``, so a plan that starts at speed
near a bound can overshoot it. ``plan_move`` guarantees instead:

* Call a state *stoppable* in a zone when braking from it as fast as the limits allow stays in the
  zone. Every state on a plan this module emitted inside a zone is stoppable in that zone.
* From a stoppable state, no commanded position of a plan, retarget or brake leaves the zone: the
  direct, time-optimal plan is used when its position extrema stay inside; otherwise the plan brakes
  to rest first and then moves from rest (rest-to-rest plans never overshoot).
* When the zone changed so that the position is outside it, the allowed region per joint is widened
  to the current position only: motion goes toward the zone and never further out.
* A state that is inside the zone but not stoppable (it can only come from outside: a new, tighter
  zone while moving fast) is braked at once, which is the least overshoot the limits allow, and
  the plan is flagged ``leaves_zone``; it then returns into the zone.

ruckig raises ``RuckigError`` on bad input and fails on extreme requests, so every input is
validated first (``InvalidInput``) and every ruckig failure becomes a ``PlanningError`` that says
what was asked. Intermediate waypoints are never used (the Community edition sends them to a
cloud service).
"""

from __future__ import annotations

import enum
from collections.abc import Callable
from typing import NamedTuple, Protocol

import ruckig

from . import validate as v
from .errors import InvalidInput, PlanningError
from .limits import JointLimits, SafeZone, State
from .validate import MAX_POSITION, ZONE_TOLERANCE

__all__ = ("MAX_DURATION", "ZONE_TOLERANCE", "Plan", "PlanKind", "Sample", "plan_brake", "plan_hold", "plan_move",
           "plan_pass")

#: Longest plan accepted [s]; ruckig's numerics break down somewhere past ~7e3 s.
MAX_DURATION = 3600.0
#: A plan that arrives within this many relative units of its target [1] holds at the target
#: itself (a jump of a few ulps); one that arrives further off holds where it arrives.
ARRIVAL_ROUNDING = 4 * 2.2e-16


class PlanKind(enum.Enum):
    """What a plan does."""

    MOVE = "move"
    """To a target at rest (``plan_move``)."""
    BRAKE = "brake"
    """To rest as fast as the limits allow, wherever that is (``plan_brake``)."""
    HOLD = "hold"
    """At rest where it is (``plan_hold``)."""
    PASS = "pass"
    """Through a target at a velocity, then on at that velocity (``plan_pass``)."""


class Sample(NamedTuple):
    """A plan sampled at one time: position [rad], velocity [rad/s], acceleration [rad/s²],
    jerk [rad/s³], one value per joint."""

    position: tuple[float, ...]
    velocity: tuple[float, ...]
    acceleration: tuple[float, ...]
    jerk: tuple[float, ...]


class _Segment(Protocol):
    """What a plan uses of a ``ruckig.Trajectory`` (ruckig ships no types)."""

    @property
    def duration(self) -> float: ...

    @property
    def profiles(self) -> list[list[ruckig.Profile]]: ...

    def at_time(self, time: float) -> tuple[list[float], list[float], list[float]]: ...


class Plan:
    """A jerk-limited motion to ``target``, made of one or two ruckig trajectories back to back.

    Sample it with ``at(t)`` (``t`` in seconds from the plan's start); past ``duration`` it stays
    at rest at ``target`` (where ruckig's profile arrives: within ruckig's precision of it, about
    1e-8 rad at worst, never a jump). Plans are immutable.
    """

    __slots__ = ("_clip", "_end", "_extrema", "_segments", "_starts", "duration", "end_velocity", "kind",
                 "leaves_zone", "target")

    def __init__(
        self,
        segments: list[ruckig.Trajectory],
        target: tuple[float, ...],
        *,
        kind: PlanKind,
        leaves_zone: bool = False,
        end_velocity: tuple[float, ...] | None = None,
        clip: bool = False,
    ) -> None:
        starts, t = [], 0.0
        for seg in segments:
            starts.append(t)
            t += seg.duration
        self._segments: tuple[_Segment, ...] = tuple(segments)
        self._starts = tuple(starts)
        self.duration: float = t
        """Total duration [s]."""
        self.target: tuple[float, ...] = target
        """Where the plan ends, at rest [rad]."""
        self.leaves_zone: bool = leaves_zone
        """True only for the unstoppable case of the module's safe-zone rule."""
        self.kind: PlanKind = kind
        """What the plan does (``PlanKind``)."""
        self._extrema: tuple[tuple[float, ...], tuple[float, ...]] | None = None
        zero = (0.0,) * len(target)
        self.end_velocity: tuple[float, ...] = end_velocity or zero
        """Velocity at the end [rad/s]: zero except for ``PASS`` plans, which go on at it."""
        # Past its end the plan holds at ``target`` where ruckig's last profile arrives there to
        # rounding; where it arrives only within ruckig's own precision (up to ~1e-8 rad: seen on
        # tiny moves), it holds where it arrives: snapping the rest in one tick would be a jerk of
        # up to 1e-8 / dt³ (10 rad/s³ at 1 kHz) on top of the profile's own. The zone check
        # (``position_extrema``) covers that end point too.
        arrival = list(target)
        if segments:
            reached = segments[-1].at_time(segments[-1].duration)[0]
            arrival = [g if abs(p - g) <= ARRIVAL_ROUNDING * max(1.0, abs(g)) else p
                       for p, g in zip(reached, target, strict=True)]
        # ``clip``: the plan may come within rounding of ±MAX_POSITION (the planners say so from
        # its start, duration and velocity bound). Its samples are then clipped onto the bound,
        # where ruckig's rounding would put them an ulp or so past it; other plans skip the cost.
        self._clip = clip
        self._end = (_clipped(arrival) if self._clip else arrival, list(self.end_velocity), list(zero))

    def __repr__(self) -> str:
        return f"Plan(kind={self.kind.name}, target={self.target}, duration={self.duration:.6f})"

    @property
    def dofs(self) -> int:
        """Number of joints."""
        return len(self.target)

    def sample(self, t: float) -> tuple[list[float], list[float], list[float]]:
        """Position, velocity and acceleration lists at ``t`` [s] (the fast path: no jerk)."""
        if t >= self.duration:
            if self.kind is PlanKind.PASS:  # (going on at its velocity: never past the bound)
                dt = t - self.duration
                return (_clipped([p + v * dt for p, v in zip(self._end[0], self.end_velocity, strict=True)]),
                        self._end[1], self._end[2])
            return self._end
        t = max(0.0, t)
        segs = self._segments
        if len(segs) == 1:
            sample = segs[0].at_time(t)
        else:
            k = 1 if t >= self._starts[1] else 0
            sample = segs[k].at_time(t - self._starts[k])
        if self._clip:
            return _clipped(sample[0]), sample[1], sample[2]
        return sample

    def samples(self, times: list[float]) -> list[tuple[list[float], list[float], list[float]]]:
        """``sample`` at each of ``times`` [s] (increasing)."""
        segs = self._segments
        if len(segs) == 1 and times and 0.0 <= times[0] and times[-1] < self.duration and not self._clip:
            at_time = segs[0].at_time  # the common case: inside one segment, far from the bound
            return [at_time(t) for t in times]
        return [self.sample(t) for t in times]

    def at(self, t: float) -> Sample:
        """The plan at ``t`` [s], jerk included."""
        p, vel, a = self.sample(t)
        return Sample(tuple(p), tuple(vel), tuple(a), self._jerk(t))

    def position_extrema(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Smallest and largest commanded position per joint over the whole plan [rad] (computed
        once: a plan does not change)."""
        if self._extrema is None:
            lo, hi = list(self.target), list(self.target)
            for seg in self._segments:
                for i, (a, b) in enumerate(_segment_extrema(seg)):
                    lo[i] = min(lo[i], a)
                    hi[i] = max(hi[i], b)
            self._extrema = (tuple(lo), tuple(hi))
        return self._extrema

    def max_speed(self) -> tuple[float, ...]:
        """Largest |commanded velocity| per joint over the whole plan, its continuation past the end
        included (a pass goes on at ``end_velocity``) [rad/s]: exact, from the constant-jerk pieces."""
        top = [abs(x) for x in self.end_velocity]
        for seg in self._segments:
            for i, (lo, hi) in enumerate(_segment_velocity_extrema(seg)):
                top[i] = max(top[i], -lo, hi)
        return tuple(top)

    def _jerk(self, t: float) -> tuple[float, ...]:
        if t >= self.duration or not self._segments:
            return (0.0,) * self.dofs
        t = max(t, 0.0)
        k = 1 if len(self._segments) == 2 and t >= self._starts[1] else 0
        profiles = self._segments[k].profiles[0]
        return tuple(_profile_jerk(p, t - self._starts[k]) for p in profiles)


def _clipped(position: list[float]) -> list[float]:
    """``position`` [rad] clipped onto ±``MAX_POSITION``."""
    return [min(max(x, -MAX_POSITION), MAX_POSITION) for x in position]


def _near_bound(start: State, segments: list[ruckig.Trajectory], *limits: JointLimits) -> bool:
    """Whether the plan of ``segments`` from ``start``, its speed within the largest of
    ``limits``, could reach ±``MAX_POSITION`` (each joint moves at most duration·max_velocity)."""
    duration = sum(seg.duration for seg in segments)
    vmax = [max(vs) for vs in zip(*(lim.max_velocity for lim in limits), strict=True)]
    return any(abs(p) + duration * vm >= MAX_POSITION - 1e-6 for p, vm in zip(start.position, vmax, strict=True))


def _profile_jerk(profile: ruckig.Profile, t: float) -> float:
    """Jerk of one joint's ruckig profile at ``t`` [s]."""
    for *_, j, d in _pieces(profile):
        if t < d:
            return j
        t -= d
    return 0.0


def _pieces(profile: ruckig.Profile) -> list[tuple[float, float, float, float, float]]:
    """The constant-jerk pieces of one joint's profile in time order, each as its start position
    [rad], velocity [rad/s], acceleration [rad/s²], jerk [rad/s³] and duration [s]: the brake
    pre-profile, then the seven main segments (ruckig's ``accel`` post-profile is never used)."""
    pieces = []
    brake = profile.brake
    if brake.duration > 0.0:
        bp, bv, ba, bj, bt = brake.p, brake.v, brake.a, brake.j, brake.t
        pieces += [(bp[k], bv[k], ba[k], bj[k], bt[k]) for k in (0, 1) if bt[k] > 0.0]
    p, vel, acc, jerk, dur = profile.p, profile.v, profile.a, profile.j, profile.t
    pieces += [(p[k], vel[k], acc[k], jerk[k], dur[k]) for k in range(7) if dur[k] > 0.0]
    return pieces


def _segment_extrema(seg: ruckig.Trajectory) -> list[tuple[float, float]]:
    """Exact position extrema per joint, from the constant-jerk pieces of each profile.

    ruckig's own ``position_extrema`` is not a safe bound (wrong for velocity-interface brakes,
    and short of the sampled maximum for some plans that start moving), so the extrema are found
    here from the pieces' boundary states: at every boundary, and where the velocity crosses zero
    inside a piece (velocity is quadratic in time there).
    """
    out = []
    for profile in seg.profiles[0]:
        lo = hi = profile.p[7]
        for p0, v0, a0, j, d in _pieces(profile):
            lo, hi = min(lo, p0), max(hi, p0)
            if j != 0.0:
                disc = a0 * a0 - 2.0 * j * v0
                if disc < 0.0:
                    continue
                r = disc**0.5
                roots: tuple[float, ...] = ((-a0 + r) / j, (-a0 - r) / j)
            elif a0 != 0.0:
                roots = (-v0 / a0,)
            else:
                continue
            for tau in roots:
                if 0.0 < tau < d:
                    x = p0 + tau * (v0 + tau * (a0 / 2.0 + tau * j / 6.0))
                    lo, hi = min(lo, x), max(hi, x)
        out.append((lo, hi))
    return out


def _segment_velocity_extrema(seg: ruckig.Trajectory) -> list[tuple[float, float]]:
    """Exact velocity extrema per joint: at every piece boundary (ruckig's own boundary states),
    and where the acceleration crosses zero inside a piece (velocity is quadratic in time there)."""
    out = []
    for profile in seg.profiles[0]:
        lo = hi = profile.v[7]
        brake = profile.brake
        parts = [(profile.v, profile.a, profile.j, profile.t, 7)]
        if brake.duration > 0.0:
            parts.append((brake.v, brake.a, brake.j, brake.t, 2))
        for vs, accs, js, ts, n in parts:
            for k in range(n):
                v0, a0, j = vs[k], accs[k], js[k]
                lo, hi = min(lo, v0), max(hi, v0)
                if j != 0.0 and 0.0 < -a0 / j < ts[k]:
                    x = v0 - a0 * a0 / (2.0 * j)
                    lo, hi = min(lo, x), max(hi, x)
            if n == 2:  # the brake pre-profile's end: where the main profile starts
                end = vs[1] + ts[1] * (accs[1] + ts[1] * js[1] / 2.0)
                lo, hi = min(lo, end), max(hi, end)
        out.append((lo, hi))
    return out


def plan_hold(position: object) -> Plan:
    """A plan that stays at rest at ``position`` [rad]."""
    p = v.position("position", position, len(position))  # type: ignore[arg-type]
    return Plan([], p, kind=PlanKind.HOLD)


def plan_brake(start: State, limits: JointLimits) -> Plan:
    """Stop as fast as the limits allow, each joint on its own (velocity interface, target 0).

    A state beyond ``limits`` (faster or harder accelerating than they allow, see
    ``JointLimits.admits``) brakes within ``limits.covering(start)``: the limits widened just
    enough to contain it, never past them. ruckig alone would plan such a brake badly (it can run
    away by hundreds of radians).
    """
    start = start.validated(limits.dofs)
    if not any(start.velocity) and not any(start.acceleration):
        return plan_hold(start.position)
    lim = limits if limits.admits(start) else limits.covering(start)
    seg = _brake_segment(start, lim)
    return Plan([seg], _end_position(seg), kind=PlanKind.BRAKE, clip=_near_bound(start, [seg], lim))


def plan_move(
    start: State,
    target: object,
    limits: JointLimits,
    zone: SafeZone | None = None,
    speed: float = 1.0,
    *,
    brake_limits: JointLimits | None = None,
) -> Plan:
    """Plan from ``start`` (the arm may be moving) to ``target`` [rad] at rest, time-optimal.

    Both joints arrive together. ``speed`` in (0, 1] scales every limit for this plan. ``target``
    must lie inside ``zone`` (clamp it first with ``SafeZone.clamp``). The module docstring states
    the safe-zone rule this function guarantees.

    When ``start`` is faster than the (scaled) limits allow (they were just lowered), the plan
    first brakes to rest within ``brake_limits`` (the limits the current motion obeys; default
    the unscaled ``limits``, widened to contain the state), then moves within the new limits.

    Raises:
        InvalidInput: a malformed or out-of-zone argument.
        PlanningError: the move cannot be planned (too long, or ruckig failed).
    """
    n = limits.dofs
    start = start.validated(n)
    goal = v.position("target", target, n)
    zone = SafeZone.widest(n) if zone is None else zone
    if zone.dofs != n:
        raise InvalidInput(f"zone has {zone.dofs} joints, limits have {n}")
    if not zone.contains(goal):
        raise InvalidInput(
            f"target {goal} is outside the safe zone lower={zone.lower} upper={zone.upper}; "
            "clamp it with SafeZone.clamp first"
        )
    lim = limits.scaled(speed)
    _check_duration(start, goal, lim)
    lower = tuple(min(lo, p) for lo, p in zip(zone.lower, start.position, strict=True))
    upper = tuple(max(hi, p) for hi, p in zip(zone.upper, start.position, strict=True))

    if not lim.admits(start):
        # The limits were just lowered below the motion: brake within limits that cover the
        # current state (ruckig's own braking into new limits fails on some such inputs), then
        # move from rest within the new limits.
        covering = (brake_limits or limits).covering(start)
        brake = _brake_segment(start, covering)
        rest = _move_segment(State.at_rest(_end_position(brake)), goal, lim)
        plan = Plan([brake, rest], goal, kind=PlanKind.MOVE, clip=_near_bound(start, [brake, rest], covering, lim))
        plan.leaves_zone = not _within(plan, lower, upper)
        return plan
    segment = _move_segment(start, goal, lim)
    direct = Plan([segment], goal, kind=PlanKind.MOVE, clip=_near_bound(start, [segment], lim))
    if _within(direct, lower, upper):
        return direct
    brake = _brake_segment(start, lim)
    stop = _end_position(brake)
    rest = _move_segment(State.at_rest(stop), goal, lim)
    fallback = Plan([brake, rest], goal, kind=PlanKind.MOVE, clip=_near_bound(start, [brake, rest], lim))
    fallback.leaves_zone = not _within(fallback, lower, upper)
    return fallback


def plan_pass(
    start: State,
    target: object,
    velocity: object,
    limits: JointLimits,
    speed: float = 1.0,
    *,
    brake_limits: JointLimits | None = None,
) -> Plan:
    """Plan to pass through ``target`` [rad] at ``velocity`` [rad/s], time-optimal, then go on
    at that velocity: the way to follow a streamed target without stopping at every sample.

    No safe zone applies (the continuation is unbounded); the caller re-plans at each new sample
    and to rest when the stream stops. ``|velocity|`` must not exceed the (scaled) limit. So that
    the reference never backs up to gain speed, each joint's pass velocity is reduced to what it
    can reach by the target (``v² <= v0² + a_max·|d|``), and to 0 where it points away from it.
    """
    n = limits.dofs
    start = start.validated(n)
    goal = v.position("target", target, n)
    lim = limits.scaled(speed)
    vel = v.signed("velocity", velocity, n)
    for i, (x, vmax) in enumerate(zip(vel, lim.max_velocity, strict=True)):
        if abs(x) > vmax:
            raise InvalidInput(f"velocity[{i}] = {x!r} exceeds max_velocity[{i}] = {vmax!r}")
    if not lim.admits(start):  # brake into the new limits first
        return plan_move(start, goal, limits, None, speed, brake_limits=brake_limits)
    reachable = []
    for x, p0, v0, vmax_a, target_v in zip(goal, start.position, start.velocity, lim.max_acceleration, vel,
                                           strict=True):
        d = x - p0
        if d * target_v <= 0.0:
            reachable.append(0.0)
            continue
        along = max(v0 if d > 0 else -v0, 0.0)
        cap = (along * along + vmax_a * abs(d)) ** 0.5
        reachable.append(max(min(target_v, cap), -cap))
    vel = tuple(reachable)
    if not any(vel):
        return plan_move(start, goal, limits, None, speed)
    _check_duration(start, goal, lim)
    inp = _input(start, lim)
    inp.target_position = list(goal)
    inp.target_velocity = list(vel)
    inp.target_acceleration = [0.0] * n
    seg = _calculate(inp, n, lambda: f"pass through {goal} at {vel} from {start} within {lim}")
    return Plan([seg], goal, kind=PlanKind.PASS, end_velocity=vel, clip=_near_bound(start, [seg], lim))


def _within(plan: Plan, lower: tuple[float, ...], upper: tuple[float, ...]) -> bool:
    lo, hi = plan.position_extrema()
    tol = ZONE_TOLERANCE
    return (all(a >= b - tol for a, b in zip(lo, lower, strict=True))
            and all(a <= b + tol for a, b in zip(hi, upper, strict=True)))


def _check_duration(start: State, goal: tuple[float, ...], lim: JointLimits) -> None:
    for i, (p, g, vmax) in enumerate(zip(start.position, goal, lim.max_velocity, strict=True)):
        least = abs(g - p) / vmax
        if least > MAX_DURATION:
            raise PlanningError(
                f"moving joint {i} from {p:g} to {g:g} rad at {vmax:g} rad/s takes at least "
                f"{least:.4g} s; plans are limited to {MAX_DURATION:g} s"
            )


def _input(start: State, lim: JointLimits) -> ruckig.InputParameter:
    inp = ruckig.InputParameter(lim.dofs)
    inp.current_position = list(start.position)
    inp.current_velocity = list(start.velocity)
    inp.current_acceleration = list(start.acceleration)
    inp.max_velocity = list(lim.max_velocity)
    inp.max_acceleration = list(lim.max_acceleration)
    inp.max_jerk = list(lim.max_jerk)
    return inp


def _move_segment(start: State, goal: tuple[float, ...], lim: JointLimits) -> ruckig.Trajectory:
    inp = _input(start, lim)
    inp.target_position = list(goal)
    inp.target_velocity = [0.0] * lim.dofs
    inp.target_acceleration = [0.0] * lim.dofs
    return _calculate(inp, lim.dofs, lambda: f"move from {start} to {goal} within {lim}")


def _brake_segment(start: State, lim: JointLimits) -> ruckig.Trajectory:
    inp = _input(start, lim)
    inp.control_interface = ruckig.ControlInterface.Velocity
    inp.synchronization = ruckig.Synchronization.No
    inp.target_velocity = [0.0] * lim.dofs
    inp.target_acceleration = [0.0] * lim.dofs
    return _calculate(inp, lim.dofs, lambda: f"brake from {start} within {lim}")


def _calculate(inp: ruckig.InputParameter, dofs: int, what: Callable[[], str]) -> ruckig.Trajectory:
    """ruckig's trajectory for ``inp``; ``what()`` names it in the ``PlanningError`` (made only
    then: a message with the states and limits in it costs more than the plan)."""
    traj = ruckig.Trajectory(dofs)
    try:
        result = ruckig.Ruckig(dofs).calculate(inp, traj)
    except ruckig.RuckigError as exc:
        raise PlanningError(f"ruckig rejected the {what()}: {exc}") from exc
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise PlanningError(f"ruckig could not plan the {what()}: {result.name}")
    if not traj.duration <= MAX_DURATION:
        raise PlanningError(f"the {what()} would take {traj.duration:.4g} s (limit {MAX_DURATION:g} s)")
    return traj


def _end_position(seg: ruckig.Trajectory) -> tuple[float, ...]:
    """Where ``seg`` comes to rest [rad], clipped onto ±``MAX_POSITION`` (as its samples are)."""
    p, _, _ = seg.at_time(seg.duration)
    return tuple(_clipped(p))
