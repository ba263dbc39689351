"""trajectories: the online stepper — ticks, retargets, brakes and streamed targets."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st
from test_trajectories_plan import REL, inside, limits, zones

from trajectories import InvalidInput, JointLimits, PlanKind, SafeZone, Stepper

DT = 0.001


def check_tick(prev, cur, lim: JointLimits) -> None:
    """Limits on the sample and, between consecutive ticks, on each difference: continuity."""
    (p0, v0, a0), (p1, v1, a1) = prev, cur
    for i in range(lim.dofs):
        vmax, amax, jmax = lim.max_velocity[i], lim.max_acceleration[i], lim.max_jerk[i]
        assert abs(v1[i]) <= vmax * (1 + REL) + 1e-12
        assert abs(a1[i]) <= amax * (1 + REL) + 1e-12
        assert abs(p1[i] - p0[i]) <= vmax * DT * (1 + REL) + 1e-12
        assert abs(v1[i] - v0[i]) <= amax * DT * (1 + REL) + 1e-12
        assert abs(a1[i] - a0[i]) <= jmax * DT * (1 + REL) + 1e-12


operations = st.lists(
    st.tuples(st.sampled_from(["move", "brake", "follow"]), st.floats(0, 1), st.floats(0, 1),
              st.integers(1, 400)),
    min_size=1,
    max_size=12,
)


@given(data=st.data(), lim=limits(), zone=zones(), ops=operations)
def test_random_retargets_and_brakes_stay_safe_and_continuous(data, lim, zone, ops) -> None:
    start = inside(data.draw, zone)
    stepper = Stepper(lim, DT, start)
    prev = (list(start), [0.0, 0.0], [0.0, 0.0])
    for kind, fx, fy, ticks in ops:
        target = tuple(lo + f * (hi - lo) for f, lo, hi in zip((fx, fy), zone.lower, zone.upper, strict=True))
        if kind == "move":
            plan = stepper.move_to(target, zone=zone)
        elif kind == "follow":
            plan = stepper.follow(target, zone=zone)
        else:
            plan = stepper.brake()
        assert not plan.leaves_zone
        for _ in range(ticks):
            cur = stepper.step()
            check_tick(prev, cur, lim)
            assert zone.contains(cur[0], tol=1e-9), (cur[0], zone)
            prev = cur
    # Finally it settles exactly on the last target.
    target = stepper.plan.target
    while not stepper.done:
        cur = stepper.step()
        check_tick(prev, cur, lim)
        prev = cur
    assert max(abs(a - b) for a, b in zip(stepper.state.position, target, strict=True)) <= 1e-8
    assert stepper.state.velocity == (0.0, 0.0)


def test_step_reaches_target_and_holds() -> None:
    s = Stepper(JointLimits((1.0,), (2.0,), (10.0,)), DT, [0.0])
    plan = s.move_to([1.0])
    assert s.ticks_remaining == 1700 and s.remaining == pytest.approx(1.7)
    for _ in range(1700):
        s.step()
    assert s.done and s.state.position == (1.0,) and s.remaining == 0.0
    assert s.step()[0] == [1.0]
    assert plan.duration == pytest.approx(1.7)


def test_retarget_mid_flight_starts_from_the_commanded_state() -> None:
    s = Stepper(JointLimits.uniform(2, 1.0, 2.0, 10.0), DT, [0.0, 0.0])
    s.move_to([1.0, 1.0])
    for _ in range(500):
        s.step()
    before = s.state
    plan = s.move_to([0.2, 0.4])
    after = plan.at(0.0)
    assert after.position == pytest.approx(before.position, abs=1e-12)
    assert after.velocity == pytest.approx(before.velocity, abs=1e-12)
    assert after.acceleration == pytest.approx(before.acceleration, abs=1e-12)


def test_brake_is_as_fast_as_the_limits_allow() -> None:
    s = Stepper(JointLimits((1.0,), (2.0,), (10.0,)), DT, [0.0])
    s.move_to([10.0])
    while s.state.velocity[0] < 1.0 - 1e-12:
        s.step()
    plan = s.brake()
    assert plan.kind is PlanKind.BRAKE
    assert plan.duration == pytest.approx(1.0 / 2.0 + 2.0 / 10.0, abs=1e-9)


def test_follow_replans_only_when_the_target_changes() -> None:
    s = Stepper(JointLimits.uniform(2, 1.0, 2.0, 10.0), DT, [0.0, 0.0])
    first = s.follow([0.5, 0.5])
    for _ in range(10):
        s.step()
    assert s.follow([0.5, 0.5]) is first
    assert s.follow([0.6, 0.5]) is not first


def test_zone_change_while_outside_moves_back_in() -> None:
    zone = SafeZone((0.0, 0.0), (1.0, 1.0))
    s = Stepper(JointLimits.uniform(2, 1.0, 2.0, 10.0), DT, [1.5, -0.5])
    s.move_to([1.0, 0.0], zone=zone)
    worst = [1.5, 0.5]
    while not s.done:
        p = s.step()[0]
        assert p[0] <= worst[0] + 1e-12 and -p[1] <= worst[1] + 1e-12


def test_stepper_validates_its_arguments() -> None:
    lim = JointLimits.uniform(2, 1.0, 2.0, 10.0)
    with pytest.raises(InvalidInput, match="dt must be finite and in"):
        Stepper(lim, 0.0, [0.0, 0.0])
    with pytest.raises(InvalidInput, match="position must have 2 values"):
        Stepper(lim, DT, [0.0])
    s = Stepper(lim, DT, [0.0, 0.0])
    with pytest.raises(InvalidInput, match="target"):
        s.move_to([float("nan"), 0.0])
    assert s.state.position == (0.0, 0.0)  # nothing changed
