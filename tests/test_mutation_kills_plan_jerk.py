"""trajectories/plan.py: ``Plan.at(t).jerk`` is the derivative of the plan's acceleration (its
docstring: "the plan at t, jerk included"), checked against finite differences of ``sample``'s
acceleration wherever that is linear around t; 0 past the end, the first piece's before 0.
Written for the jerk mutants (``_jerk``, ``_profile_jerk``, ``_pieces``) of the first mutmut run.
"""

from __future__ import annotations

import pytest

from trajectories import JointLimits, State, plan_brake, plan_move, plan_pass

FAST = JointLimits((2.0, 2.0), (8.0, 8.0), (80.0, 80.0))
SLOW = JointLimits((0.5, 0.5), (1.0, 1.0), (10.0, 10.0))


def cases():
    return {
        "move": plan_move(State.at_rest((0.0, 0.0)), (1.0, -0.5), FAST),
        "brake then move": plan_move(State((0.0, 0.0), (1.9, -1.0), (0.0, 0.0)), (0.0, 0.0), SLOW, brake_limits=FAST),
        "pass": plan_pass(State.at_rest((0.0, 0.0)), (1.0, 0.5), (0.5, 0.25), FAST),
        "brake": plan_brake(State((0.0, 0.0), (1.5, -0.7), (3.0, 2.0)), FAST),
        "reversing": plan_move(State((0.0, 0.0), (1.9, -1.9), (5.0, -5.0)), (-0.5, 0.5), FAST),
    }


@pytest.mark.parametrize("name", ["move", "brake then move", "pass", "brake", "reversing"])
def test_the_jerk_is_the_derivative_of_the_acceleration(name: str) -> None:
    plan = cases()[name]
    d, h = plan.duration, 1e-6
    checked = 0
    for k in range(1, 400):
        t = d * k / 400
        a0, a_minus, a_plus = (plan.sample(x)[2] for x in (t, t - h, t + h))
        jerk = plan.at(t).jerk
        for j in range(2):
            forward, backward = (a_plus[j] - a0[j]) / h, (a0[j] - a_minus[j]) / h
            if abs(forward - backward) <= 1e-3 * max(1.0, abs(forward)):
                assert jerk[j] == pytest.approx(forward, abs=1e-2 * max(1.0, abs(forward))), (t, j)
                checked += 1
    assert checked > 400
    assert plan.at(d).jerk == (0.0, 0.0) and plan.at(d + 1.0).jerk == (0.0, 0.0)
    assert plan.at(-1.0).jerk == plan.at(0.0).jerk
    assert plan.at(d / 2).position == tuple(plan.sample(d / 2)[0])
