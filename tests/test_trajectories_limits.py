"""trajectories: value types, validation and clamping."""

from __future__ import annotations

import math

import pytest

from trajectories import InvalidInput, JointLimits, SafeZone, State

BAD_NUMBERS = [math.nan, math.inf, -math.inf, 1e300, "1.0", None, True, False, [1.0], 1j]


@pytest.mark.parametrize("bad", BAD_NUMBERS)
@pytest.mark.parametrize("field", ["max_velocity", "max_acceleration", "max_jerk"])
def test_limits_reject_bad_values(field: str, bad: object) -> None:
    values = {"max_velocity": (1.0, 1.0), "max_acceleration": (2.0, 2.0), "max_jerk": (10.0, 10.0)}
    values[field] = (1.0, bad)  # type: ignore[assignment]
    with pytest.raises(InvalidInput, match=rf"{field}\[1\]"):
        JointLimits(**values)  # type: ignore[arg-type]


@pytest.mark.parametrize("bad", [0.0, -1.0, 1e-9])
def test_limits_must_be_positive(bad: float) -> None:
    with pytest.raises(InvalidInput, match=r"max_jerk\[0\] must be finite and in \[0.001, 1e\+06\]"):
        JointLimits((1.0,), (1.0,), (bad,))


def test_limits_wrong_lengths_and_types() -> None:
    with pytest.raises(InvalidInput, match="max_acceleration must have 2 values"):
        JointLimits((1.0, 1.0), (1.0,), (1.0, 1.0))
    with pytest.raises(InvalidInput, match="max_velocity must be a non-empty sequence"):
        JointLimits("ab", "ab", "ab")  # type: ignore[arg-type]
    with pytest.raises(InvalidInput, match="sequence"):
        JointLimits(1.0, 1.0, 1.0)  # type: ignore[arg-type]
    with pytest.raises(InvalidInput):
        JointLimits((), (), ())


def test_limits_are_immutable_tuples_and_scale() -> None:
    lim = JointLimits([1, 2], [3, 4], [5, 6])  # type: ignore[arg-type]
    assert lim.max_velocity == (1.0, 2.0) and isinstance(lim.max_velocity[0], float)
    with pytest.raises(AttributeError):
        lim.max_velocity = (9.0, 9.0)  # type: ignore[misc]
    half = lim.scaled(0.5)
    assert half.max_velocity == (0.5, 1.0) and half.max_jerk == (2.5, 3.0)
    assert lim.scaled(1.0) is lim
    for bad in (0.0, -0.1, 1.5, math.nan, "1", True):
        with pytest.raises(InvalidInput, match=r"speed must"):
            lim.scaled(bad)  # type: ignore[arg-type]


def test_zone_validation_names_the_field() -> None:
    with pytest.raises(InvalidInput, match=r"lower\[1\] = 2.0 is above upper\[1\] = 1.0"):
        SafeZone((0.0, 2.0), (1.0, 1.0))
    with pytest.raises(InvalidInput, match=r"upper\[0\] must be finite"):
        SafeZone((0.0,), (math.inf,))
    with pytest.raises(InvalidInput, match="upper must have 2 values"):
        SafeZone((0.0, 0.0), (1.0,))
    with pytest.raises(InvalidInput, match=r"lower\[0\] must be finite and in \[-1000, 1000\]"):
        SafeZone((1e300,), (1e300,))


def test_clamp_reports_which_joints_moved() -> None:
    zone = SafeZone((0.0, 0.0), (1.57, 1.0))
    assert zone.clamp((1.57, 1.57)) == ((1.57, 1.0), (False, True))
    assert zone.clamp((-1.0, 0.5)) == ((0.0, 0.5), (True, False))
    assert zone.clamp((0.3, 0.4)) == ((0.3, 0.4), (False, False))
    assert zone.contains((1.57, 1.0)) and not zone.contains((1.58, 1.0))
    assert zone.contains((1.58, 1.0), tol=0.02)
    for bad in ((math.nan, 0.0), (0.0,), ("a", 0.0), (None, 0.0), (True, 0.0)):
        with pytest.raises(InvalidInput, match="target"):
            zone.clamp(bad)


def test_state_validation() -> None:
    assert State.at_rest([1, 2]) == ((1.0, 2.0), (0.0, 0.0), (0.0, 0.0))
    with pytest.raises(InvalidInput, match=r"velocity\[0\]"):
        State((0.0,), (math.nan,), (0.0,)).validated(1)
    with pytest.raises(InvalidInput, match="position must have 2 values"):
        State((0.0,), (0.0,), (0.0,)).validated(2)


def test_a_planned_state_an_ulp_past_the_bound_is_clipped_onto_it_never_refused() -> None:
    """ruckig's samples of a plan ending on ±1000 rad can round an ulp past it (issue 21, defect 1):
    a state within ZONE_TOLERANCE past the bound is clipped onto it, and a brake plans from it.
    User input keeps the exact bound, and a state further out is still refused."""
    from trajectories import MAX_POSITION, ZONE_TOLERANCE, plan_brake
    from trajectories.validate import position

    over = math.nextafter(MAX_POSITION, math.inf)
    state = State((over, -over), (0.1, -0.1), (0.0, 0.0))
    assert state.validated(2).position == (MAX_POSITION, -MAX_POSITION)
    brake = plan_brake(state, JointLimits.uniform(2, 1.0, 2.0, 10.0))
    assert brake.at(0.0).position == (MAX_POSITION, -MAX_POSITION)
    with pytest.raises(InvalidInput, match=r"must be finite and in \[-1000, 1000\]"):
        position("target", (over, 0.0), 2)
    with pytest.raises(InvalidInput):
        State((MAX_POSITION + 2 * ZONE_TOLERANCE, 0.0), (0.0, 0.0), (0.0, 0.0)).validated(2)
