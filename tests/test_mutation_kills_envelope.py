"""The motion envelope's rules (arm_async/_core/envelope.py's docstring, docs/safety.md), checked on
the reference it plans, without a simulation: limits in force, brakes within them, the zone widened
to where a goal starts, the ±MAX_POSITION clip. Written for the mutants mutmut left alive in
``arm_async/_core/envelope.py`` (tests/mutation_triage.toml). Each expected value is recomputed
from the limits and the sampled reference.
"""

from __future__ import annotations

import logging
import math

import pytest

from arm_async._core.envelope import Envelope, Motion
from trajectories import MAX_POSITION, ZONE_TOLERANCE, JointLimits, PlanKind, SafeZone, State, plan_brake

DT = 0.001
REL = 1e-9
FAST = JointLimits((2.0, 2.0), (8.0, 8.0), (80.0, 80.0))
SLOW = JointLimits((0.5, 0.5), (1.0, 1.0), (10.0, 10.0))
ZONE = SafeZone((-3.0, -3.0), (3.0, 3.0))


def follow(env: Envelope, ticks: int) -> list[tuple[list[float], list[float], list[float]]]:
    return [env.stepper.step() for _ in range(ticks)]


def peak(samples, k: int, joint: int = 0) -> float:
    return max(abs(s[k][joint]) for s in samples)


def cruising() -> Envelope:
    """An envelope whose reference cruises at FAST's velocity on joint 0, toward +."""
    env = Envelope(FAST, DT, (0.0, 0.0))
    env.start(env.plan_goal((100.0, 0.0), FAST, SafeZone.widest(2), 1.0))
    follow(env, 1500)
    assert env.state.velocity[0] == pytest.approx(2.0) and env.state.acceleration[0] == pytest.approx(0.0)
    return env


def test_a_new_envelope_holds_its_position_within_its_limits_and_no_zone() -> None:
    env = Envelope(SLOW, DT, (0.25, -0.5))
    assert env.limits is SLOW and env.stepper.default_limits is SLOW and env.stepper.dt == DT
    assert env.state == State((0.25, -0.5), (0.0, 0.0), (0.0, 0.0))
    assert env.allowed == SafeZone.widest(2) == env.unbounded
    assert env.plan is env.stepper.plan


def test_clip_bounds_each_joint_to_plus_minus_max_position() -> None:
    assert Envelope.clip((1500.0, -1500.0, 3.0, -MAX_POSITION, MAX_POSITION)) == (
        MAX_POSITION, -MAX_POSITION, 3.0, -MAX_POSITION, MAX_POSITION)
    assert Envelope.clip((-1000.5,)) == (-1000.0,) and Envelope.clip((1000.5,)) == (1000.0,)


def test_a_goal_from_rest_obeys_its_scaled_limits_and_stays_in_its_zone() -> None:
    env = Envelope(FAST, DT, (0.0, 0.0))
    motion = env.plan_goal((2.0, -1.0), FAST, ZONE, 0.5)
    assert isinstance(motion, Motion)
    assert motion.limits == FAST.scaled(0.5) and motion.allowed == ZONE
    assert env.limits is FAST and env.allowed == env.unbounded  # planning starts nothing
    assert env.start(motion) is motion.plan and env.plan is motion.plan
    assert env.limits == FAST.scaled(0.5) and env.allowed == ZONE
    samples = follow(env, 6000)
    assert samples[-1][0] == pytest.approx([2.0, -1.0])
    assert peak(samples, 1) <= 1.0 * (1 + REL) and peak(samples, 1) >= 0.99
    assert peak(samples, 2) <= 4.0 * (1 + REL)


def test_a_goal_from_outside_its_zone_widens_the_zone_to_where_it_starts() -> None:
    for start, lower, upper in (((5.0, -4.0), (-3.0, -4.0), (5.0, 3.0)), ((-5.0, 4.0), (-5.0, -3.0), (3.0, 4.0))):
        env = Envelope(FAST, DT, start)
        motion = env.plan_goal((0.0, 0.0), FAST, ZONE, 1.0)
        assert motion.allowed == SafeZone(lower, upper)


def test_a_goal_with_lowered_limits_brakes_within_the_limits_in_force_and_says_so() -> None:
    """Slowed below the motion: the new motion obeys the larger of the old and the new limits, and
    its first part brakes harder than the new limits allow (within the old)."""
    env = cruising()
    motion = env.plan_goal((100.0, 0.0), SLOW, SafeZone.widest(2), 1.0)
    assert motion.limits == SLOW.widest(FAST) == FAST
    env.start(motion)
    samples = follow(env, 3000)
    assert peak(samples, 2) > 1.0 + 0.1 and peak(samples, 2) <= 8.0 * (1 + REL)
    assert samples[-1][1][0] == pytest.approx(0.5)  # then cruises at the new velocity
    # admitted (at rest): the new limits alone
    rest = Envelope(FAST, DT, (0.0, 0.0))
    assert rest.plan_goal((1.0, 0.0), SLOW, ZONE, 0.5).limits == SLOW.scaled(0.5)


def test_a_command_without_velocity_stops_at_its_aim_and_has_no_zone() -> None:
    for velocity in (None, (0.0, 0.0)):
        env = Envelope(FAST, DT, (0.0, 0.0))
        env.start(env.plan_goal((1.0, 1.0), FAST, ZONE, 1.0))
        motion = env.plan_command((4.0, -5.0), velocity, SLOW)  # outside ZONE: commands have no zone
        assert motion.plan.kind is PlanKind.MOVE and motion.plan.target == (4.0, -5.0)
        assert motion.allowed == SafeZone.widest(2) and motion.limits == SLOW
        env.start(motion)
        assert env.allowed == SafeZone.widest(2)
        samples = follow(env, 20000)
        assert samples[-1][0] == pytest.approx([4.0, -5.0]) and samples[-1][1] == pytest.approx([0.0, 0.0])
        assert peak(samples, 1, 1) <= 0.5 * (1 + REL)


def test_a_command_with_velocity_passes_its_aim_and_goes_on() -> None:
    env = Envelope(FAST, DT, (0.0, 0.0))
    motion = env.plan_command((1.0, 0.0), (0.5, 0.0), FAST)
    assert motion.plan.kind is PlanKind.PASS and motion.plan.end_velocity == (0.5, 0.0)
    env.start(motion)
    samples = follow(env, 5000)
    assert samples[-1][1] == pytest.approx([0.5, 0.0]) and samples[-1][0][0] > 1.0


def test_a_command_with_lowered_limits_brakes_within_the_limits_in_force() -> None:
    for velocity in (None, (0.2, 0.0)):
        env = cruising()
        motion = env.plan_command((env.state.position[0] + 50.0, 0.0), velocity, SLOW)
        assert motion.limits == FAST
        env.start(motion)
        samples = follow(env, 3000)
        assert peak(samples, 2) > 1.1 and peak(samples, 2) <= 8.0 * (1 + REL)


def test_a_brake_stops_within_the_limits_in_force_not_the_next_goals() -> None:
    env = cruising()
    plan = env.brake()
    assert plan.kind is PlanKind.BRAKE and env.plan is plan
    samples = follow(env, 2000)
    assert samples[-1][1] == pytest.approx([0.0, 0.0], abs=1e-12)
    assert peak(samples, 2) > 1.1 and peak(samples, 2) <= 8.0 * (1 + REL)
    # the distance is the one FAST gives: v²/(2a) plus the jerk ramps, less than at SLOW's deceleration
    travelled = samples[-1][0][0] - samples[0][0][0]
    assert travelled < 2.0**2 / (2 * 1.0)


def exact_edge(edge: float, sign: float) -> float:
    """A bound b with b + sign·ZONE_TOLERANCE == edge exactly in floating point."""
    b = edge - sign * ZONE_TOLERANCE
    for _ in range(64):
        widened = b + sign * ZONE_TOLERANCE
        if widened == edge:
            return b
        b = math.nextafter(b, math.inf if widened < edge else -math.inf)
    raise AssertionError(f"no bound b with b + {sign * ZONE_TOLERANCE} == {edge!r}")


@pytest.mark.parametrize("side", ["upper", "lower"])
def test_a_brake_that_leaves_the_zone_in_force_is_logged_and_one_inside_is_not(side: str, caplog) -> None:
    sign = 1.0 if side == "upper" else -1.0
    for margin, logged in ((+0.5 * ZONE_TOLERANCE, False), (0.0, False), (-ZONE_TOLERANCE, False), (-1e-6, True)):
        env = Envelope(FAST, DT, (0.0, 0.0))
        env.start(env.plan_goal((sign * 100.0, 0.0), FAST, SafeZone.widest(2), 1.0))
        follow(env, 1500)
        stop = plan_brake(env.state, env.limits).position_extrema()
        edge = stop[1][0] if side == "upper" else stop[0][0]
        bound = edge + sign * margin
        if margin == -ZONE_TOLERANCE:  # the brake ends exactly on the zone widened by the tolerance
            bound = exact_edge(edge, sign)
        zone = SafeZone((bound if side == "lower" else -1000.0, -1.0),
                        (bound if side == "upper" else 1000.0, 1.0))
        env.allowed = zone
        caplog.clear()
        with caplog.at_level(logging.ERROR, logger="arm_async.arm_mover"):
            env.brake()
        messages = [r.getMessage() for r in caplog.records]
        if logged:
            assert len(messages) == 1 and messages[0].startswith("the brake from State(") and (
                f"leaves the zone in force {zone}") in messages[0]
        else:
            assert messages == []
        follow(env, 2000)
        assert env.state.velocity == (0.0, 0.0)


def test_a_goal_is_planned_in_its_zone() -> None:
    """The zone reaches the planner: a target outside it is refused, and a goal that moves too fast
    toward a bound to stop inside it is marked ``leaves_zone`` (the arm refuses such a goal)."""
    from trajectories import InvalidInput

    env = Envelope(FAST, DT, (0.0, 0.0))
    with pytest.raises(InvalidInput, match="outside the safe zone"):
        env.plan_goal((4.0, 0.0), FAST, ZONE, 1.0)
    env = cruising()  # 2 rad/s toward +: about 0.3 rad to stop at FAST
    x = env.state.position[0]
    near = SafeZone((x - 1.0, -1.0), (x + 0.05, 1.0))
    assert env.plan_goal((x + 0.01, 0.0), FAST, near, 1.0).plan.leaves_zone
    assert not env.plan_goal((x + 0.01, 0.0), FAST, SafeZone.widest(2), 1.0).plan.leaves_zone
