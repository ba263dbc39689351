"""trajectories/plan.py: ``Plan.samples`` is ``sample`` at each time, exactly, whatever the plan
(one segment or two, a pass that goes on past its end) and whatever the times (before the start,
on the end, past it). Its one-segment fast path is only speed. Written for the mutants of
``trajectories/plan.py`` the first mutmut run left alive (tests/mutation_triage.toml).
"""

from __future__ import annotations

import math

import pytest

from trajectories import (
    ZONE_TOLERANCE,
    InvalidInput,
    JointLimits,
    PlanKind,
    SafeZone,
    State,
    plan_brake,
    plan_hold,
    plan_move,
    plan_pass,
)

FAST = JointLimits((2.0, 2.0), (8.0, 8.0), (80.0, 80.0))
SLOW = JointLimits((0.5, 0.5), (1.0, 1.0), (10.0, 10.0))
MOVING = State((0.0, 0.0), (1.9, -1.0), (0.0, 0.0))


def plans():
    one = plan_move(State.at_rest((0.0, 0.0)), (1.0, -0.5), FAST)
    two = plan_move(MOVING, (0.0, 0.0), SLOW, brake_limits=FAST)  # not admitted: brake, then move
    passing = plan_pass(State.at_rest((0.0, 0.0)), (1.0, 0.5), (0.5, 0.25), FAST)
    return {"one segment": one, "two segments": two, "pass": passing}


@pytest.mark.parametrize("name", ["one segment", "two segments", "pass"])
def test_samples_is_sample_at_each_time(name: str) -> None:
    plan = plans()[name]
    d = plan.duration
    cases = [
        [0.0, d / 3, d / 2],  # inside
        [-0.5, 0.0, d / 4],  # before the start
        [d / 2, d],  # on the end
        [d / 2, d + 0.5, d + 2.0],  # past the end
        [d + 0.1, d + 0.2],  # only past it
        [d * 0.9],
    ]
    for times in cases:
        assert plan.samples(times) == [plan.sample(t) for t in times], times
    assert plan.samples([]) == []


def test_a_two_segment_plan_is_two_segments() -> None:
    plan = plans()["two segments"]
    assert len(plan._segments) == 2  # the premise of the test above


# -- plan_pass: the pass velocity each joint can reach (its docstring's rule) ------------------------

WIDE = JointLimits((4.0, 4.0), (2.0, 2.0), (50.0, 50.0))


def test_a_pass_velocity_is_cut_to_what_each_joint_can_reach_by_the_target() -> None:
    """v² <= v0² + a_max·|d|, with v0 counted only when it points toward the target."""
    rest = State.at_rest((0.5, 0.0))
    plan = plan_pass(rest, (1.0, -0.5), (1.5, -3.0), WIDE)  # d = 0.5 and -0.5 from rest: cap 1.0
    assert plan.kind is PlanKind.PASS and plan.end_velocity == pytest.approx((1.0, -1.0))
    plan = plan_pass(rest, (1.0, -0.5), (0.5, -0.25), WIDE)  # within the cap: kept
    assert plan.end_velocity == (0.5, -0.25)
    toward = State((0.5, 0.0), (1.0, -1.0), (0.0, 0.0))  # moving at 1 rad/s toward each target
    plan = plan_pass(toward, (1.0, -0.5), (3.0, -3.0), WIDE)
    assert plan.end_velocity == pytest.approx((math.sqrt(2.0), -math.sqrt(2.0)))
    away = State((0.5, 0.0), (-1.0, 1.0), (0.0, 0.0))  # moving away: v0 does not help
    plan = plan_pass(away, (1.0, -0.5), (3.0, -3.0), WIDE)
    assert plan.end_velocity == pytest.approx((1.0, -1.0))


def test_a_pass_velocity_pointing_away_from_the_target_or_on_it_is_zero() -> None:
    start = State((0.0, 0.0), (0.0, -0.5), (0.0, 0.0))
    # joint 0 is asked to pass 1.0 going backwards: 0; joint 1 is on its target, moving: 0
    plan = plan_pass(start, (1.0, 0.0), (-0.5, 0.3), WIDE)
    assert plan.end_velocity == (0.0, 0.0) and plan.kind is PlanKind.MOVE  # nothing to pass: a move
    plan = plan_pass(start, (1.0, 0.5), (-0.5, 0.3), WIDE)  # one joint away, the next one passes
    assert plan.kind is PlanKind.PASS and plan.end_velocity == (0.0, 0.3)


def test_a_pass_from_a_state_its_limits_do_not_admit_brakes_at_the_goals_speed() -> None:
    moving = State((0.0, 0.0), (1.9, 0.0), (0.0, 0.0))
    plan = plan_pass(moving, (3.0, 0.0), (0.1, 0.0), FAST, 0.5, brake_limits=FAST)
    expected = plan_move(moving, (3.0, 0.0), FAST, None, 0.5, brake_limits=FAST)
    assert plan.duration == pytest.approx(expected.duration) and plan.kind is PlanKind.MOVE


def test_a_pass_names_its_bad_argument() -> None:
    rest = State.at_rest((0.0, 0.0))
    with pytest.raises(InvalidInput, match=r"^velocity\[1\] = 3.0 exceeds max_velocity\[1\] = 2.0$"):
        plan_pass(rest, (1.0, 1.0), (0.0, 3.0), FAST)
    with pytest.raises(InvalidInput, match=r"^target\[0\] must be finite"):
        plan_pass(rest, (math.nan, 1.0), (0.0, 0.5), FAST)
    with pytest.raises(InvalidInput, match=r"^velocity\[0\] must be finite"):
        plan_pass(rest, (1.0, 1.0), (math.inf, 0.5), FAST)


def test_a_hold_stays_at_its_position() -> None:
    plan = plan_hold((0.5, -0.25))
    assert plan.kind is PlanKind.HOLD and plan.duration == 0.0 and plan.sample(3.0)[0] == [0.5, -0.25]
    with pytest.raises(InvalidInput, match=r"^position\[1\] must be finite"):
        plan_hold((0.5, math.nan))


def test_a_brake_from_rest_holds_and_one_from_an_accelerating_stop_brakes() -> None:
    assert plan_brake(State.at_rest((0.5, 0.0)), FAST).kind is PlanKind.HOLD
    pushing = State((0.5, 0.0), (0.0, 0.0), (0.0, 4.0))  # still, but accelerating: it must brake
    plan = plan_brake(pushing, FAST)
    assert plan.kind is PlanKind.BRAKE and plan.duration > 0.0
    p, vel, acc = plan.sample(plan.duration)
    assert vel == pytest.approx([0.0, 0.0], abs=1e-9) and acc == pytest.approx([0.0, 0.0], abs=1e-9)
    assert p[1] > 0.0  # it moved on while the acceleration was cut


def test_a_pass_with_nothing_to_pass_is_a_move_at_the_goals_speed() -> None:
    start = State.at_rest((0.0, 0.0))
    plan = plan_pass(start, (1.0, 0.5), (-0.5, -0.3), WIDE, 0.5)  # both point away: a move to rest
    assert plan.kind is PlanKind.MOVE and plan.end_velocity == (0.0, 0.0)
    assert plan.duration == pytest.approx(plan_move(start, (1.0, 0.5), WIDE, None, 0.5).duration)


# -- plan_move: its errors, its kinds, the zone check at its exact edge ------------------------------


def test_plan_move_names_its_bad_argument() -> None:
    rest = State.at_rest((0.0, 0.0))
    with pytest.raises(InvalidInput, match=r"^target\[0\] must be finite"):
        plan_move(rest, (math.nan, 0.0), FAST)
    with pytest.raises(InvalidInput, match=r"^zone has 1 joints, limits have 2$"):
        plan_move(rest, (0.0, 0.0), FAST, SafeZone((0.0,), (1.0,)))
    with pytest.raises(InvalidInput, match=r"outside the safe zone .*clamp it with SafeZone\.clamp first$"):
        plan_move(rest, (2.0, 0.0), FAST, SafeZone((0.0, 0.0), (1.0, 1.0)))


def test_a_move_from_a_state_its_limits_do_not_admit_is_a_move_that_says_whether_it_leaves_the_zone() -> None:
    wide = plan_move(MOVING, (0.0, 0.0), SLOW, SafeZone((-50.0, -50.0), (50.0, 50.0)), brake_limits=FAST)
    assert wide.kind is PlanKind.MOVE and wide.leaves_zone is False
    tight = plan_move(MOVING, (0.0, 0.0), SLOW, SafeZone((-0.1, -0.1), (0.1, 0.1)), brake_limits=FAST)
    assert tight.kind is PlanKind.MOVE and tight.leaves_zone is True


def _bound_with(edge: float, sign: float) -> float:
    """b with b + sign·ZONE_TOLERANCE == edge exactly in floating point."""
    b = edge - sign * ZONE_TOLERANCE
    for _ in range(64):
        widened = b + sign * ZONE_TOLERANCE
        if widened == edge:
            return b
        b = math.nextafter(b, math.inf if widened < edge else -math.inf)
    raise AssertionError(edge)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_an_overshoot_that_reaches_the_zone_widened_by_the_tolerance_exactly_is_inside(sign: float) -> None:
    start = State((0.0, 0.0), (sign * 1.5, 0.0), (0.0, 0.0))
    target = (sign * 0.05, 0.0)
    direct = plan_move(start, target, FAST)
    lo, hi = direct.position_extrema()
    edge = hi[0] if sign > 0 else lo[0]
    assert abs(edge) > 0.05  # the premise: it overshoots its target
    b = _bound_with(edge, sign)
    zone = SafeZone((b if sign < 0 else -10.0, -10.0), (b if sign > 0 else 10.0, 10.0))
    plan = plan_move(start, target, FAST, zone)
    assert len(plan._segments) == 1 and not plan.leaves_zone  # the direct move, not brake-then-move


@pytest.mark.parametrize("name", ["one segment", "two segments", "pass"])
def test_position_extrema_are_the_sampled_extremes(name: str) -> None:
    plan = plans()[name]
    reversing = plan_move(State((0.0, 0.0), (1.9, -1.9), (5.0, -5.0)), (-0.5, 0.5), FAST)
    for p in (plan, reversing):
        lo, hi = p.position_extrema()
        n = 20000
        xs = [p.sample(p.duration * k / n)[0] for k in range(n + 1)]
        for j in range(2):
            seen_lo, seen_hi = min(x[j] for x in xs), max(x[j] for x in xs)
            assert lo[j] <= seen_lo + 1e-12 and hi[j] >= seen_hi - 1e-12
            assert lo[j] >= seen_lo - 1e-6 and hi[j] <= seen_hi + 1e-6


def test_a_direct_move_does_not_leave_its_zone_and_a_fallback_is_a_move() -> None:
    assert plan_move(State.at_rest((0.0, 0.0)), (1.0, 0.0), FAST).leaves_zone is False
    moving = State((0.0, 0.0), (2.0, 0.0), (0.0, 0.0))  # the direct move would overshoot 0.15
    fallback = plan_move(moving, (0.1, 0.0), FAST, SafeZone((-1.0, -1.0), (0.15, 1.0)))
    assert len(fallback._segments) == 2 and fallback.kind is PlanKind.MOVE


def test_a_plan_longer_than_an_hour_is_refused_before_ruckig_or_by_its_duration() -> None:
    from trajectories import PlanningError

    slow = JointLimits((0.001, 0.001), (1.0, 1.0), (10.0, 10.0))
    rest = State.at_rest((2.0, 0.0))
    with pytest.raises(PlanningError, match=r"^moving joint 0 from 2 to -2 rad at 0.001 rad/s takes at least 4000 s; "
                                            r"plans are limited to 3600 s$"):
        plan_pass(rest, (-2.0, 0.0), (-0.0005, 0.0), slow)
    # exactly 3600 s at full speed passes the first check; with its ramps ruckig's plan is longer
    half = JointLimits((0.5, 0.5), (1.0, 1.0), (10.0, 10.0))
    with pytest.raises(PlanningError, match=r"^the pass through .* would take 360\d s \(limit 3600 s\)$"):
        plan_pass(State.at_rest((-900.0, 0.0)), (900.0, 0.0), (0.1, 0.0), half)
