"""trajectories/plan.py: ``Plan.samples`` is ``sample`` at each time, exactly, whatever the plan
(one segment or two, a pass that goes on past its end) and whatever the times (before the start,
on the end, past it). Its one-segment fast path is only speed. Written for the mutants of
``trajectories/plan.py`` the first mutmut run left alive (tests/mutation_triage.toml).
"""

from __future__ import annotations

import pytest

from trajectories import JointLimits, State, plan_move, plan_pass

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
