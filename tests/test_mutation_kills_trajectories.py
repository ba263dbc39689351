"""trajectories: the documented rules that mutmut's survivors showed no test pinned down.

Each test names the rule it checks; tests/mutation_triage.toml names the mutants each one kills.
Expected values are recomputed from the rule and the public inputs (sampled motion, limits), not
read back from the code's bookkeeping.
"""

from __future__ import annotations

import math
import re

import pytest

from trajectories import (
    MAX_LIMIT,
    MAX_POSITION,
    MIN_LIMIT,
    InvalidInput,
    JointLimits,
    PlanKind,
    SafeZone,
    State,
    Stepper,
    plan_move,
)
from trajectories import validate as v

DT = 0.001
REL = 1e-9
FAST = JointLimits((2.0, 2.0), (8.0, 8.0), (80.0, 80.0))
SLOW = JointLimits((0.5, 0.5), (1.0, 1.0), (10.0, 10.0))


def run_out(stepper: Stepper, ticks: int | None = None) -> list[tuple[list[float], list[float], list[float]]]:
    """Step until the stepper is done (or ``ticks`` ticks); the samples."""
    out = []
    for _ in range(ticks if ticks is not None else 100_000):
        out.append(stepper.step())
        if ticks is None and stepper.done:
            break
    return out


def peak(samples, k: int) -> float:
    """Largest |velocity| (k=1) or |acceleration| (k=2) over the samples, any joint."""
    return max(abs(x) for s in samples for x in s[k])


def cruising(lim: JointLimits = FAST) -> Stepper:
    """A stepper cruising at ``lim``'s full velocity on joint 0."""
    stepper = Stepper(lim, DT, (0.0, 0.0))
    stepper.move_to((50.0, 0.0))
    run_out(stepper, 2000)
    assert stepper.state.velocity[0] == pytest.approx(lim.max_velocity[0])
    return stepper


# -- the stepper ---------------------------------------------------------------------------------


@pytest.mark.parametrize("dt", [0.0, -0.001, 1.0000001, 2.0, math.inf, math.nan])
def test_the_control_period_is_in_0_to_1_second(dt: float) -> None:
    with pytest.raises(InvalidInput, match=r"^dt must be finite and in \(0, 1\], got"):
        Stepper(FAST, dt, (0.0, 0.0))


def test_a_control_period_of_exactly_1_second_is_accepted() -> None:
    assert Stepper(FAST, 1.0, (0.0, 0.0)).dt == 1.0


def test_a_new_stepper_is_at_rest_at_its_position_and_done() -> None:
    stepper = Stepper(FAST, DT, (0.3, -0.2))
    assert stepper.elapsed == 0.0 and stepper.remaining == 0.0
    assert stepper.done and stepper.ticks_remaining == 0
    assert stepper.state == State((0.3, -0.2), (0.0, 0.0), (0.0, 0.0))
    assert stepper.step()[0] == [0.3, -0.2]


def test_a_brake_from_rest_is_done_at_once() -> None:
    stepper = Stepper(FAST, DT, (0.3, -0.2))
    plan = stepper.brake()
    assert plan.duration == 0.0 and stepper.done and stepper.ticks_remaining == 0


def test_move_to_refuses_a_target_outside_its_zone() -> None:
    stepper = Stepper(FAST, DT, (0.0, 0.0))
    zone = SafeZone((-1.0, -1.0), (1.0, 1.0))
    with pytest.raises(InvalidInput, match="outside the safe zone"):
        stepper.move_to((1.5, 0.0), zone=zone)
    with pytest.raises(InvalidInput, match="outside the safe zone"):
        stepper.follow((1.5, 0.0), zone=zone)  # without a velocity, follow is move_to


def test_speed_scales_the_limits_of_move_to_and_follow() -> None:
    for how in ("move_to", "follow"):
        stepper = Stepper(FAST, DT, (0.0, 0.0))
        getattr(stepper, how)((3.0, 0.0), speed=0.25)
        samples = run_out(stepper)
        assert samples[-1][0][0] == pytest.approx(3.0)
        assert peak(samples, 1) <= 0.25 * 2.0 * (1 + REL)
        assert peak(samples, 1) >= 0.99 * 0.25 * 2.0  # a long move reaches its (scaled) cruise
    stepper = Stepper(FAST, DT, (0.0, 0.0))
    stepper.follow((3.0, 0.0), (0.4, 0.0), speed=0.25)  # a pass: within 0.5 rad/s, not 2
    samples = run_out(stepper, 8000)
    assert samples[-1][0][0] > 3.0 and peak(samples, 1) <= 0.25 * 2.0 * (1 + REL)


def test_limits_replace_the_default_for_move_to_and_follow() -> None:
    for how in ("move_to", "follow"):
        stepper = Stepper(FAST, DT, (0.0, 0.0))
        getattr(stepper, how)((3.0, 0.0), limits=SLOW)
        samples = run_out(stepper)
        assert peak(samples, 1) <= 0.5 * (1 + REL) and peak(samples, 2) <= 1.0 * (1 + REL)
        assert peak(samples, 1) >= 0.99 * 0.5


def test_a_follow_with_velocity_passes_through_the_target_at_it_and_goes_on() -> None:
    stepper = Stepper(FAST, DT, (0.0, 0.0))
    plan = stepper.follow((1.0, 0.5), (0.5, 0.25))
    assert plan.kind is PlanKind.PASS and plan.target == (1.0, 0.5) and plan.end_velocity == (0.5, 0.25)
    ticks = math.ceil(plan.duration / DT)
    run_out(stepper, ticks)
    # at the end of the plan the reference passes through the target at the velocity
    at_end = plan.sample(plan.duration)
    assert at_end[0] == pytest.approx([1.0, 0.5]) and at_end[1] == pytest.approx([0.5, 0.25])
    p, vel, _ = run_out(stepper, 1000)[-1]  # and then goes on at that velocity
    t = stepper.elapsed - plan.duration
    assert vel == pytest.approx([0.5, 0.25]) and p == pytest.approx([1.0 + 0.5 * t, 0.5 + 0.25 * t])
    assert not stepper.done  # never done while passing
    # the same sample again does not re-plan
    assert stepper.follow((1.0, 0.5), (0.5, 0.25)) is plan


def test_a_follow_with_velocity_obeys_its_limits() -> None:
    stepper = Stepper(FAST, DT, (0.0, 0.0))
    stepper.follow((2.0, 0.0), (0.4, 0.0), limits=SLOW)
    samples = run_out(stepper, 5000)
    assert peak(samples, 1) <= 0.5 * (1 + REL) and peak(samples, 2) <= 1.0 * (1 + REL)
    stepper = Stepper(FAST, DT, (0.0, 0.0))
    stepper.follow((2.0, 0.0), (1.8, 0.0))  # the default limits: FAST
    assert peak(run_out(stepper, 3000), 1) > 1.7


@pytest.mark.parametrize("how", ["move_to", "follow", "follow with velocity"])
def test_lowered_limits_brake_within_brake_limits(how: str) -> None:
    """Slowed below its motion, the reference first brakes within ``brake_limits`` (those the
    motion obeys), harder than the new limits allow; without them, within the new limits widened
    only to contain the state (cruising: no harder than the new acceleration)."""
    decelerations = {}
    for brake_limits in (None, FAST):
        stepper = cruising()
        if how == "move_to":
            stepper.move_to((0.0, 0.0), limits=SLOW, brake_limits=brake_limits)
        elif how == "follow":
            stepper.follow((0.0, 0.0), limits=SLOW, brake_limits=brake_limits)
        else:
            stepper.follow((60.0, 0.0), (0.2, 0.0), limits=SLOW, brake_limits=brake_limits)
        decelerations[brake_limits] = peak(run_out(stepper, 3000), 2)
    assert decelerations[None] <= 1.0 * (1 + REL)
    assert decelerations[FAST] > 2.0 and decelerations[FAST] <= 8.0 * (1 + REL)


def test_a_bad_follow_names_the_argument() -> None:
    stepper = Stepper(FAST, DT, (0.0, 0.0))
    with pytest.raises(InvalidInput, match=r"^target\[1\] must be finite"):
        stepper.follow((0.0, math.nan))
    with pytest.raises(InvalidInput, match=r"^velocity\[0\] must be finite"):
        stepper.follow((0.0, 0.0), (math.inf, 0.0))
    with pytest.raises(InvalidInput, match=r"^velocity must have 2 values"):
        stepper.follow((0.0, 0.0), (0.0,))


def test_run_follows_a_plan_made_from_the_stepper_state_and_refuses_another_arity() -> None:
    stepper = cruising()
    plan = plan_move(stepper.state, (0.0, 1.0), FAST)
    assert stepper.run(plan) is plan and stepper.plan is plan and stepper.elapsed == 0.0
    for k in range(1, 50):
        assert stepper.step() == plan.sample(k * DT)
    three = plan_move(State.at_rest((0.0, 0.0, 0.0)), (1.0, 0.0, 0.0), JointLimits.uniform(3, 1.0, 1.0, 1.0))
    with pytest.raises(InvalidInput, match="plan has 3 joints, the stepper 2"):
        stepper.run(three)


@pytest.mark.parametrize("n", [1, 7, 400])
def test_advance_is_n_steps(n: int) -> None:
    a, b = cruising(), cruising()
    a.move_to((0.0, 1.0))
    b.move_to((0.0, 1.0))
    a.step()
    b.step()  # not at the plan's start
    stepped = [a.step() for _ in range(n)]
    assert b.advance(n) == stepped
    assert b.elapsed == a.elapsed == pytest.approx((n + 1) * DT) and b.state == a.state


# -- the one input rule (validate) ------------------------------------------------------------------


def test_the_position_bound_is_1000_rad_on_both_sides() -> None:
    lim = JointLimits.uniform(1, 1.0, 1.0, 1.0)
    for x in (MAX_POSITION, -MAX_POSITION):
        assert Stepper(lim, DT, (x,)).state.position == (x,)
    for x in (MAX_POSITION * (1 + 1e-12), -MAX_POSITION * (1 + 1e-12), 1001.0, -1001.0):
        with pytest.raises(InvalidInput, match=r"position\[0\] must be finite and in \[-1000, 1000\]"):
            Stepper(lim, DT, (x,))
    assert MAX_POSITION == 1000.0


def test_the_limit_bounds_are_inclusive_and_named() -> None:
    assert (MIN_LIMIT, MAX_LIMIT) == (1e-3, 1e6)
    JointLimits((MIN_LIMIT,), (MAX_LIMIT,), (1.0,))
    for bad in (MIN_LIMIT * (1 - 1e-9), MAX_LIMIT * (1 + 1e-9), 0.0, -1.0):
        with pytest.raises(InvalidInput, match=r"max_velocity\[0\] must be finite and in \[0.001, 1e\+06\], got"):
            JointLimits((bad,), (1.0,), (1.0,))


class Refused(ValueError):
    """A caller's own error class (each package raises its own typed error)."""


def test_number_accepts_its_closed_bounds_and_refuses_its_open_ones() -> None:
    assert v.number("x", 0.0, 0.0, 1.0) == 0.0 and v.number("x", 1, 0.0, 1.0) == 1.0  # closed by default
    with pytest.raises(InvalidInput, match=r"^x must be finite and in \(0, 1\], got 0.0$"):
        v.number("x", 0.0, 0.0, 1.0, open_low=True)
    with pytest.raises(InvalidInput, match=r"^x must be finite and in \[0, 1\), got 1.0$"):
        v.number("x", 1.0, 0.0, 1.0, open_high=True)
    assert v.number("x", 0.5, 0.0, 1.0, open_low=True, open_high=True) == 0.5


def test_number_messages_name_the_interval_and_the_unit() -> None:
    with pytest.raises(Refused, match=r"^speed must be finite and in \(0, 2\) m/s, got 3.0$"):
        v.number("speed", 3, 0.0, 2.0, unit="m/s", open_low=True, open_high=True, error=Refused)
    with pytest.raises(Refused, match=r"^speed must be a number in \(0, 2\) m/s, got 'fast' \(str\)$"):
        v.number("speed", "fast", 0.0, 2.0, unit="m/s", open_low=True, open_high=True, error=Refused)
    with pytest.raises(InvalidInput, match=r"^speed must be a number in \[0, 2\], got True \(bool\)$"):
        v.number("speed", True, 0.0, 2.0)
    with pytest.raises(InvalidInput, match=r"^speed must be a number, got None$"):
        v.number("speed", None)  # no bound on either side: none is named
    with pytest.raises(InvalidInput, match=r"^speed must be finite, got an integer of 401 digits$"):
        v.number("speed", 10**400)
    with pytest.raises(InvalidInput, match=r"^speed must be finite and in \[0, 2\], got an integer of 401 digits$"):
        v.number("speed", 10**400, 0.0, 2.0)


def test_integer_is_an_int_in_a_closed_range() -> None:
    assert v.integer("n", 3, 3, 5) == 3 and v.integer("n", 5, 3, 5) == 5
    for bad in (2, 6, 4.0, True, "4", None):
        with pytest.raises(Refused, match=rf"^n must be an integer in \[3, 5\] ticks, got {re.escape(repr(bad))}$"):
            v.integer("n", bad, 3, 5, unit="ticks", error=Refused)
    with pytest.raises(InvalidInput, match=r"^n must be an integer in \[3, 5\], got 9$"):
        v.integer("n", 9, 3, 5)


def test_vector_checks_each_value_with_the_unit_the_open_bound_and_the_error() -> None:
    assert v.vector("q", [0.5, 1.0], 2, 0.0, 1.0, open_low=True) == (0.5, 1.0)  # the high bound is closed
    with pytest.raises(Refused, match=r"^q\[1\] must be finite and in \(0, 1\] rad, got 0.0$"):
        v.vector("q", [0.5, 0.0], 2, 0.0, 1.0, unit="rad", open_low=True, error=Refused)
    with pytest.raises(InvalidInput, match=r"^q\[0\] must be finite and in \[0, 1\], got 2.0$"):
        v.vector("q", [2.0, 0.0], 2, 0.0, 1.0)
    with pytest.raises(Refused, match=r"^q must have 2 values \(one per joint\), got 3$"):
        v.vector("q", [0.0] * 3, 2, 0.0, 1.0, error=Refused)
    with pytest.raises(Refused, match=r"^q must be a sequence of 2 numbers, got 'ab'$"):
        v.vector("q", "ab", 2, 0.0, 1.0, error=Refused)


# -- limits, zone and state (limits.py) -------------------------------------------------------------

LIM = JointLimits((1.0,), (2.0,), (10.0,))


def one(v0: float, a0: float) -> State:
    return State((0.0,), (v0,), (a0,))


def test_admits_takes_the_acceleration_limit_itself() -> None:
    assert LIM.admits(one(0.0, 2.0)) and LIM.admits(one(0.0, -2.0))  # run-out 0.2 rad/s
    assert not LIM.admits(one(0.0, 2.0 + 1e-12))


def test_admits_the_run_out_is_v_plus_a_abs_a_over_2_jerk() -> None:
    # r = 0.85 + 2·2/20 = 1.05 > 1: refused (with a/|a| or 3·j in place of a·|a| and 2·j it would pass)
    assert not LIM.admits(one(0.85, 2.0)) and not LIM.admits(one(-0.85, -2.0))
    assert LIM.admits(one(0.79, 2.0))  # r = 0.99


def test_admits_pushing_away_from_zero_keeps_1e_6_of_room_braking_does_not() -> None:
    # pushing (a·v > 0, small a·v): r = 0.9999995 + 5e-10 is in (1 - 1e-6, 1]: refused
    assert not LIM.admits(one(0.9999995, 1e-4)) and not LIM.admits(one(-0.9999995, -1e-4))
    assert LIM.admits(one(0.999998, 1e-4))
    # braking (a·v < 0): |r| <= 1 is enough
    assert LIM.admits(one(-0.9999995, 1e-4)) and LIM.admits(one(1.0, -1e-4))
    # a brake whose run-out lands exactly on the limit: r = 0.25 - 2.5·2.5/(2·2.5) = -1.0 (exact in binary)
    assert JointLimits((1.0,), (3.0,), (2.5,)).admits(one(0.25, -2.5))
    # from rest (a·v = 0) with a run-out a²/(2j) in (1 - 1e-6, 1]: the pushing rule, refused
    soft = JointLimits((1.0,), (2.0,), (0.5,))
    a = 0.9999998  # a² = 0.9999996
    assert not soft.admits(one(0.0, a)) and not soft.admits(one(0.0, -a))
    assert soft.admits(one(0.0, 0.999999))  # r = 0.999998


def test_covering_widens_just_enough_to_admit_the_state() -> None:
    assert LIM.covering(one(0.5, 1.0)) is LIM  # admitted: the same limits
    fast = one(1.5, 0.0)
    c = LIM.covering(fast)
    assert 1.5 < c.max_velocity[0] <= 1.5 * (1 + 2e-12) and c.max_acceleration == (2.0,) and c.admits(fast)
    pushed = one(0.9, 3.0)  # velocity to 0.9 + 9/20 = 1.35, acceleration to 3
    c = LIM.covering(pushed)
    assert c.max_velocity[0] == pytest.approx(1.35, rel=1e-11) and c.max_velocity[0] > 1.35
    assert 3.0 < c.max_acceleration[0] <= 3.0 * (1 + 2e-12) and c.max_jerk == (10.0,)
    hard = one(0.0, 2.5)  # only the acceleration is past (run-out 0.3125 rad/s)
    c = LIM.covering(hard)
    assert c.max_velocity == (1.0,) and 2.5 < c.max_acceleration[0] <= 2.5 * (1 + 2e-12)


def test_widest_refuses_limits_of_another_arity_naming_both() -> None:
    with pytest.raises(InvalidInput, match=r"^limits have 1 joints, other limits 2$"):
        LIM.widest(JointLimits.uniform(2, 1.0, 1.0, 1.0))


def test_a_zone_may_be_a_single_point_and_its_errors_name_the_argument() -> None:
    assert SafeZone((1.0,), (1.0,)).clamp((3.0,)).position == (1.0,)
    for bad, message in (((), r"^lower must be a non-empty sequence of numbers, got \(\)$"),
                         (3.0, r"^lower must be a sequence of numbers, got 3.0$")):
        with pytest.raises(InvalidInput, match=message):
            SafeZone(bad, (1.0,))  # type: ignore[arg-type]
    with pytest.raises(InvalidInput, match=r"^target\[0\] must be finite"):
        SafeZone((0.0,), (1.0,)).clamp((math.nan,))


def test_a_states_errors_name_the_field() -> None:
    with pytest.raises(InvalidInput, match=r"^position\[0\] must be finite"):
        State.at_rest((math.nan,))
    with pytest.raises(InvalidInput, match=r"^position must be a non-empty sequence of numbers, got \(\)$"):
        State.at_rest(())
    with pytest.raises(InvalidInput, match=r"^acceleration\[0\] must be finite"):
        State((0.0,), (0.0,), (math.inf,)).validated(1)
