"""trajectories: offline plans — limits, the safe zone, time-optimality, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from trajectories import (
    MAX_DURATION,
    InvalidInput,
    JointLimits,
    Plan,
    PlanningError,
    SafeZone,
    State,
    plan_brake,
    plan_move,
    plan_pass,
)

REL = 1e-9
ABS = 1e-12


@st.composite
def limits(draw: st.DrawFn, dofs: int = 2) -> JointLimits:
    f = st.floats
    return JointLimits(
        tuple(draw(f(0.1, 5.0)) for _ in range(dofs)),
        tuple(draw(f(0.2, 20.0)) for _ in range(dofs)),
        tuple(draw(f(0.5, 200.0)) for _ in range(dofs)),
    )


@st.composite
def zones(draw: st.DrawFn, dofs: int = 2) -> SafeZone:
    lower = [draw(st.floats(-3.0, 3.0)) for _ in range(dofs)]
    width = [draw(st.floats(0.05, 4.0)) for _ in range(dofs)]
    return SafeZone(tuple(lower), tuple(lo + w for lo, w in zip(lower, width, strict=True)))


def inside(draw: st.DrawFn, zone: SafeZone) -> tuple[float, ...]:
    return tuple(lo + draw(st.floats(0.0, 1.0)) * (hi - lo) for lo, hi in zip(zone.lower, zone.upper, strict=True))


@st.composite
def moving_states(draw: st.DrawFn, zone: SafeZone, lim: JointLimits) -> State:
    """A state the arm can really be in: somewhere along a plan inside the zone."""
    start, goal = inside(draw, zone), inside(draw, zone)
    plan = plan_move(State.at_rest(start), goal, lim, zone)
    s = plan.at(draw(st.floats(0.0, 1.0)) * plan.duration)
    return State(s.position, s.velocity, s.acceleration)


def dense_samples(plan: Plan, n: int = 400):
    ts = np.concatenate([np.linspace(0.0, plan.duration, n), [plan.duration + 0.1]])
    return [plan.at(float(t)) for t in ts]


def assert_within_limits(samples, lim: JointLimits) -> None:
    for s in samples:
        for i in range(lim.dofs):
            assert abs(s.velocity[i]) <= lim.max_velocity[i] * (1 + REL) + ABS
            assert abs(s.acceleration[i]) <= lim.max_acceleration[i] * (1 + REL) + ABS
            assert abs(s.jerk[i]) <= lim.max_jerk[i] * (1 + REL) + ABS


def assert_in_zone(samples, zone: SafeZone) -> None:
    for s in samples:
        assert zone.contains(s.position, tol=1e-9), (s.position, zone)


@given(data=st.data(), lim=limits(), zone=zones())
def test_plan_from_any_reachable_state_respects_limits_zone_and_target(data, lim, zone) -> None:
    start = data.draw(moving_states(zone, lim))
    goal = inside(data.draw, zone)
    plan = plan_move(start, goal, lim, zone)
    samples = dense_samples(plan)
    assert_within_limits(samples, lim)
    assert_in_zone(samples, zone)
    assert not plan.leaves_zone
    end = plan.at(plan.duration)
    assert max(abs(a - b) for a, b in zip(end.position, goal, strict=True)) <= 1e-8
    assert end.velocity == (0.0, 0.0) and end.acceleration == (0.0, 0.0)
    lo, hi = plan.position_extrema()
    sampled = np.array([s.position for s in samples])
    assert np.all(sampled.min(axis=0) >= np.array(lo) - 1e-9)
    assert np.all(sampled.max(axis=0) <= np.array(hi) + 1e-9)
    # The plan starts exactly where the arm is: no jump.
    first = plan.at(0.0)
    assert np.allclose(first.position, start.position, atol=1e-12)
    assert np.allclose(first.velocity, start.velocity, atol=1e-12)
    assert np.allclose(first.acceleration, start.acceleration, atol=1e-12)


@given(data=st.data(), lim=limits(), zone=zones())
def test_brake_from_a_reachable_state_stays_in_zone(data, lim, zone) -> None:
    start = data.draw(moving_states(zone, lim))
    plan = plan_brake(start, lim)
    samples = dense_samples(plan)
    assert_within_limits(samples, lim)
    assert_in_zone(samples, zone)


@given(data=st.data(), lim=limits(), zone=zones())
def test_outside_the_zone_motion_only_goes_toward_it(data, lim, zone) -> None:
    start = tuple(
        data.draw(st.one_of(st.floats(lo - 2.0, lo - 0.01), st.floats(hi + 0.01, hi + 2.0)))
        for lo, hi in zip(zone.lower, zone.upper, strict=True)
    )
    goal = inside(data.draw, zone)
    plan = plan_move(State.at_rest(start), goal, lim, zone)
    for s in dense_samples(plan):
        for i, (lo, hi) in enumerate(zip(zone.lower, zone.upper, strict=True)):
            out_before = max(lo - start[i], start[i] - hi, 0.0)
            out_now = max(lo - s.position[i], s.position[i] - hi, 0.0)
            assert out_now <= out_before + 1e-9


def test_overshooting_direct_plan_falls_back_to_brake_then_move() -> None:
    lim = JointLimits.uniform(2, 1.0, 2.0, 10.0)
    zone = SafeZone((0.0, 0.0), (1.0, 1.0))
    start = State((0.5, 0.5), (1.0, 0.0), (0.0, 0.0))  # heading for the bound at full speed
    # Direct to 0.9 would overshoot 1.0? Braking from 1 rad/s needs 0.35 rad: it ends at 0.85.
    plan = plan_move(start, (0.6, 0.5), lim, zone)
    samples = dense_samples(plan, 2000)
    assert_in_zone(samples, zone)
    assert_within_limits(samples, lim)
    assert max(s.position[0] for s in samples) > 0.8  # it had to brake past the target and return


def test_unstoppable_state_brakes_at_once_and_is_flagged() -> None:
    lim = JointLimits.uniform(2, 1.0, 2.0, 10.0)
    zone = SafeZone((0.0, 0.0), (1.0, 1.0))
    start = State((0.95, 0.5), (1.0, 0.0), (0.0, 0.0))  # needs 0.35 rad to stop, has 0.05
    plan = plan_move(start, (0.5, 0.5), lim, zone)
    assert plan.leaves_zone
    _, hi = plan.position_extrema()
    assert hi[0] == pytest.approx(0.95 + 0.35, abs=1e-9)  # the least overshoot the limits allow
    assert plan.at(plan.duration).position == pytest.approx((0.5, 0.5), abs=1e-8)


def test_seven_segment_rest_to_rest_is_time_optimal() -> None:
    plan = plan_move(State.at_rest([0.0]), [1.0], JointLimits((1.0,), (2.0,), (10.0,)))
    assert plan.duration == pytest.approx(1.7, abs=1e-9)


@given(
    v=st.floats(0.2, 3.0), a=st.floats(0.5, 10.0), j=st.floats(1.0, 100.0), extra=st.floats(0.0, 5.0)
)
def test_rest_to_rest_matches_the_analytic_duration(v: float, a: float, j: float, extra: float) -> None:
    assume(v >= a * a / j)  # maximum acceleration is reached
    d = v * (v / a + a / j) + extra  # and so is maximum velocity
    plan = plan_move(State.at_rest([0.0]), [d], JointLimits((v,), (a,), (j,)))
    assert plan.duration == pytest.approx(d / v + v / a + a / j, rel=1e-9, abs=1e-9)


@given(v=st.floats(0.2, 3.0), a=st.floats(0.5, 10.0), j=st.floats(1.0, 100.0))
def test_brake_takes_v_over_a_plus_a_over_j(v: float, a: float, j: float) -> None:
    assume(v >= a * a / j)
    plan = plan_brake(State((0.0,), (v,), (0.0,)), JointLimits((v,), (a,), (j,)))
    assert plan.duration == pytest.approx(v / a + a / j, rel=1e-9, abs=1e-9)


def test_two_joints_arrive_together() -> None:
    lim = JointLimits.uniform(2, 1.0, 2.0, 10.0)
    plan = plan_move(State.at_rest((0.0, 0.0)), (2.0, 0.3), lim)
    for t in (0.5 * plan.duration, plan.duration - 0.05):
        assert all(abs(v) > 1e-6 for v in plan.at(t).velocity)


def test_speed_factor_scales_the_plan() -> None:
    lim = JointLimits((1.0,), (2.0,), (10.0,))
    fast = plan_move(State.at_rest([0.0]), [1.0], lim)
    slow = plan_move(State.at_rest([0.0]), [1.0], lim, speed=0.5)
    assert slow.duration > fast.duration
    assert max(abs(s.velocity[0]) for s in dense_samples(slow)) <= 0.5 + 1e-9


BAD_TARGETS = [(math.nan, 0.0), (math.inf, 0.0), (-math.inf, 0.0), (1e300, 0.0), ("0", 0.0),
               (None, 0.0), (True, 0.0), (0.0,), (0.0, 0.0, 0.0), "ab", 5]


@pytest.mark.parametrize("bad", BAD_TARGETS)
def test_bad_targets_raise_invalid_input(bad: object) -> None:
    lim = JointLimits.uniform(2, 1.0, 2.0, 10.0)
    with pytest.raises(InvalidInput, match="target"):
        plan_move(State.at_rest((0.0, 0.0)), bad, lim)


@pytest.mark.parametrize(
    "state",
    [
        State((math.nan, 0.0), (0.0, 0.0), (0.0, 0.0)),
        State((0.0, 0.0), (math.inf, 0.0), (0.0, 0.0)),
        State((0.0, 0.0), (0.0, 0.0), (1e300, 0.0)),
        State((0.0,), (0.0,), (0.0,)),
    ],
)
def test_bad_states_raise_invalid_input(state: State) -> None:
    with pytest.raises(InvalidInput):
        plan_move(state, (0.0, 0.0), JointLimits.uniform(2, 1.0, 2.0, 10.0))


def test_target_outside_zone_is_refused() -> None:
    with pytest.raises(InvalidInput, match="outside the safe zone"):
        plan_move(State.at_rest((0.0, 0.0)), (2.0, 0.0), JointLimits.uniform(2, 1, 2, 10),
                  SafeZone((0.0, 0.0), (1.0, 1.0)))


def test_too_long_a_move_is_a_planning_error() -> None:
    lim = JointLimits.uniform(1, 0.001, 0.001, 0.001)
    with pytest.raises(PlanningError, match=rf"takes at least .* limited to {MAX_DURATION:g} s"):
        plan_move(State.at_rest([0.0]), [900.0], lim)


def test_ruckig_failures_become_planning_errors(monkeypatch: pytest.MonkeyPatch) -> None:
    import ruckig

    from trajectories import plan as plan_module

    class Failing:
        def __init__(self, dofs: int) -> None:
            pass

        def calculate(self, inp, traj):
            raise ruckig.RuckigError("simulated failure")

    monkeypatch.setattr(plan_module.ruckig, "Ruckig", Failing)
    with pytest.raises(PlanningError, match="ruckig rejected the move from .*simulated failure"):
        plan_move(State.at_rest([0.0]), [1.0], JointLimits((1.0,), (1.0,), (1.0,)))


def test_never_uses_intermediate_waypoints(monkeypatch: pytest.MonkeyPatch) -> None:
    import ruckig

    from trajectories import plan as plan_module

    seen = []
    real = ruckig.Ruckig

    class Spy:
        def __init__(self, dofs: int) -> None:
            self._r = real(dofs)

        def calculate(self, inp, traj):
            seen.append(list(inp.intermediate_positions))
            return self._r.calculate(inp, traj)

    monkeypatch.setattr(plan_module.ruckig, "Ruckig", Spy)
    plan_move(State((0.5, 0.5), (1.0, 0.0), (0.0, 0.0)), (0.6, 0.5), JointLimits.uniform(2, 1, 2, 10),
              SafeZone((0.0, 0.0), (1.0, 1.0)))
    assert seen and all(w == [] for w in seen)


# -- states beyond the limits (the limits were lowered under a moving arm) --------------------------


def feasible_brake_time(v0: float, a0: float, amax: float, jmax: float) -> float:
    """An upper bound on the time-optimal stop, computed independently of ruckig: first cut the
    acceleration to 0 at the jerk limit, then stop from the velocity reached with a symmetric
    jerk-limited profile. The optimal brake can only be faster."""
    t_cut = abs(a0) / jmax
    v1 = abs(v0 + a0 * abs(a0) / (2 * jmax))
    t_stop = v1 / amax + amax / jmax if v1 >= amax * amax / jmax else 2 * (v1 / jmax) ** 0.5
    return t_cut + t_stop


@st.composite
def beyond(draw: st.DrawFn) -> tuple[State, JointLimits]:
    """A 1-joint state and limits that do not admit it: faster or harder accelerating."""
    lim = draw(limits(dofs=1))
    vmax, amax = lim.max_velocity[0], lim.max_acceleration[0]
    v0 = draw(st.floats(1.0, 4.0)) * vmax * draw(st.sampled_from([1, -1]))
    a0 = draw(st.floats(-3.0, 3.0)) * amax
    state = State((0.0,), (v0,), (a0,))
    assume(not lim.admits(state))
    return state, lim


@given(case=beyond())
def test_a_brake_from_beyond_the_limits_stays_within_limits_that_cover_it(case) -> None:
    start, lim = case
    plan = plan_brake(start, lim)
    cover = lim.covering(start)
    assert cover.max_jerk == lim.max_jerk  # the jerk limit is never widened
    assert cover.max_acceleration[0] == pytest.approx(max(lim.max_acceleration[0], abs(start.acceleration[0])))
    samples = dense_samples(plan, 2000)
    assert_within_limits(samples, cover)
    end = plan.at(plan.duration)
    assert end.velocity == (0.0,) and end.acceleration == (0.0,)
    v0, a0 = start.velocity[0], start.acceleration[0]
    assert plan.duration <= feasible_brake_time(v0, a0, cover.max_acceleration[0], lim.max_jerk[0]) * (1 + 1e-9) + 1e-9


@given(old=limits(dofs=1), fv=st.floats(-1.0, 1.0), fa=st.floats(-1.0, 1.0), target=st.floats(-5.0, 5.0),
       velocity=st.floats(-1.0, 1.0), cut=st.floats(0.05, 0.9))
def test_a_pass_from_beyond_the_limits_brakes_within_the_old_limits_then_obeys_the_new(
    old, fv, fa, target, velocity, cut
) -> None:
    start = State((0.0,), (fv * old.max_velocity[0],), (fa * old.max_acceleration[0],))
    assume(old.admits(start))  # a state the arm can be in under the old limits
    new = JointLimits(tuple(v * cut for v in old.max_velocity), tuple(a * cut for a in old.max_acceleration),
                      old.max_jerk)
    assume(not new.admits(start))  # which the lowered limits do not admit
    plan = plan_pass(start, (target,), (velocity * new.max_velocity[0],), new, brake_limits=old)
    assert_within_limits(dense_samples(plan, 2000), old.covering(start).widest(new))
    end = plan.at(plan.duration)
    assert end.position == pytest.approx((target,), abs=1e-8) and end.velocity == (0.0,)  # rests: no pass


@given(lim=limits(dofs=1), v=st.floats(-5.0, 5.0), a=st.floats(-20.0, 20.0))
def test_admits_is_the_documented_rule(lim: JointLimits, v: float, a: float) -> None:
    vmax, amax, jmax = lim.max_velocity[0], lim.max_acceleration[0], lim.max_jerk[0]
    runout = abs(v + a * abs(a) / (2 * jmax))
    bound = vmax * (1 - 1e-6) if a * v >= 0 else vmax  # pushing away from zero, or braking
    expected = abs(v) <= vmax and abs(a) <= amax and (a == 0 or runout <= bound)
    assert lim.admits(State((0.0,), (v,), (a,))) is expected


def test_a_plan_ruckig_ends_short_of_its_target_holds_where_it_arrives_without_a_jerk() -> None:
    """Found by the soak fuzzer: a pass-through of a few micro-radians that ruckig ends 0.86 nrad
    off its target. Holding at the target itself would close that in one tick: a jerk of
    0.86 rad/s³ on top of the profile's 10, by the commanded positions' third differences."""
    start = State(position=(0.00020898943036349118, -2.499977512407381e-06),
                  velocity=(0.00071628671783355, -0.0013303384102620608),
                  acceleration=(0.0, 0.16105931062367684))
    limits = JointLimits((1.0, 1.0), (2.0, 2.0), (10.0, 10.0))
    plan = plan_pass(start, (3.640591124675957e-05, 0.0), (-0.00012135303748919857, 0.0), limits, brake_limits=limits)
    dt = 0.001
    ticks = int(plan.duration / dt) + 8
    xs = np.array([plan.sample(k * dt)[0] for k in range(ticks)])
    third = np.abs(np.diff(xs, n=3, axis=0)) / dt**3
    rounding = 16 * 2.2e-16 / dt**3
    assert third.max() <= 10.0 * (1 + 1e-9) + rounding  # the mean jerk over any 3 ticks
    assert abs(xs[-1, 1] - 0.0) < 1e-8  # within ruckig's precision of the target, and still
    assert np.all(xs[-5:, 1] == xs[-1, 1])
