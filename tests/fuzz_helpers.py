"""What the two fuzzers share (tests/test_fuzz.py, the stateful one; tests/test_fuzz_bound.py, the one at
±1000 rad): the soak switch, the limits strategy and the observers that check every tick."""

from __future__ import annotations

import os

from hypothesis import strategies as st

from arm_async import GoalStatus
from arm_async.events import GoalChanged
from trajectories import MAX_POSITION

SOAK = os.environ.get("HYPOTHESIS_PROFILE") == "soak"

#: The goal status transitions ROS 2's action state machine allows.
A, E, C = GoalStatus.ACCEPTED, GoalStatus.EXECUTING, GoalStatus.CANCELING
ROS2 = {
    (A, E), (A, C), (E, C), (E, GoalStatus.SUCCEEDED), (E, GoalStatus.ABORTED), (E, GoalStatus.PREEMPTED),
    (C, GoalStatus.SUCCEEDED), (C, GoalStatus.ABORTED), (C, GoalStatus.CANCELED), (C, GoalStatus.PREEMPTED),
}

#: Kinematic limits, each varied over its whole simple_arm range.
limits = st.fixed_dictionaries({
    "max_velocity": st.floats(0.01, 1.0), "max_acceleration": st.floats(0.01, 100.0),
    "max_jerk": st.floats(0.01, 10000.0),
})


class Transitions:
    """Records each goal's announced statuses; checks them against ROS 2's state machine."""

    def __init__(self) -> None:
        self.seen: dict[int, list[GoalStatus]] = {}

    def on_attach(self, tick, reference, params) -> None:
        pass

    def on_event(self, event) -> None:
        if isinstance(event, GoalChanged):
            statuses = self.seen.setdefault(event.goal_id, [A])
            assert (statuses[-1], event.status) in ROS2, (event.goal_id, statuses, event.status)
            statuses.append(event.status)

    def on_tick(self, *args) -> None:
        pass


class Bounded:
    """An observer: every commanded position within ±1000 rad, exactly (the monitor checks it too)."""

    def __init__(self) -> None:
        self.peak = 0.0

    def on_attach(self, tick, reference, params) -> None:
        pass

    def on_event(self, event) -> None:
        pass

    def on_tick(self, tick, reference, position, velocity, effort) -> None:
        self.peak = max(self.peak, max(abs(x) for x in reference[0]))
        assert self.peak <= MAX_POSITION, reference
