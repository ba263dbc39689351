"""Mutants of the core: goals and their handles, the stepping task's supervisor and command follower,
the sim clock, topics, the lesson's nodes and messages, the planner; then the edge cases later
reviews found (the parameter snapshot, a partial set of velocity servos, a full queue, ruckig's
arrival, the monitor's rounding room, fail_after)."""

from __future__ import annotations

from .mutant import Mutant

#: Goals and their handles, the stepping task, the clock, topics, the lesson's nodes, the planner.
GOALS = [
    Mutant(
        "brake-with-goal-limits",
        "a motion obeys its own limits even from a state they do not admit, so brakes use them",
        "arm_async/_core/envelope.py",
        "return limits if limits.admits(state) else limits.widest(self.limits)",
        "return limits",
        ("tests/test_safety.py",),
    ),
    Mutant(
        "clamp-off",
        "safe_move does not clamp its target into the safe zone",
        "arm_async/_intake.py",
        "goal, clamped = zone.clamp(requested)",
        "goal, clamped = requested, (False,) * len(requested)",
        ("tests/test_action.py::test_the_lessons_story",),
    ),
    Mutant(
        "cancel-ignored",
        "GoalHandle.cancel() does nothing",
        "arm_async/goals.py",
        "        if self._status in (GoalStatus.ACCEPTED, GoalStatus.EXECUTING):\n"
        "            self._transition(GoalStatus.CANCELING)\n            if self._on_cancel is not None:\n"
        "                self._on_cancel()\n            return True",
        "        if False:\n            return True",
        ("tests/test_lifecycle.py", "tests/test_action.py"),
    ),
    Mutant(
        "extrema-check-skipped",
        "plan_move never checks the direct plan's position extrema against the zone",
        "trajectories/plan.py",
        "    lo, hi = plan.position_extrema()\n    tol = ZONE_TOLERANCE",
        "    return True\n    lo, hi = plan.position_extrema()\n    tol = ZONE_TOLERANCE",
        ("tests/test_trajectories_plan.py", "tests/test_trajectories_stepper.py"),
    ),
    Mutant(
        "look-away-still-always",
        "look_away's 'moving' test always says still",
        "arm_async/nodes.py",
        '    """Whether the arm moves: a joint moved more than ``STILL_THRESHOLD`` since ``last_moving``',
        '    return False\n'
        '    """Whether the arm moves: a joint moved more than ``STILL_THRESHOLD`` since ``last_moving``',
        ("tests/test_nodes.py",),
    ),
    Mutant(
        "look-away-lesson-rule-only",
        "look_away's 'moving' test without the velocity rule (misses jerk-limited starts)",
        "arm_async/nodes.py",
        ") or any(\n        abs(v) > STILL_VELOCITY for v in state.velocity\n    )",
        ")",
        ("tests/test_nodes.py",),
    ),
    Mutant(
        "uniform-always",
        "Frame.is_uniform always says uniform",
        "arm_async/messages.py",
        "        data = self.image.reshape(-1)",
        "        return True\n        data = self.image.reshape(-1)",
        ("tests/test_nodes.py",),
    ),
    Mutant(
        "uniform-by-pixel",
        "Frame.is_uniform compares pixels, not bytes (a uniform red counts as uniform)",
        "arm_async/messages.py",
        "        data = self.image.reshape(-1)",
        "        data = self.image.reshape(-1, 3)",
        ("tests/test_nodes.py",),
    ),
    Mutant(
        "preempt-unmarked",
        "a new goal takes over without ending the old one",
        "arm_async/_core/supervisor.py",
        '            self.preempt(f"preempted by goal #{request.id}")',
        "            pass",
        ("tests/test_action.py::test_preemption_is_continuous_and_ends_the_old_goal_when_the_new_starts",),
    ),
    Mutant(
        "feedback-never",
        "goal feedback is never published",
        "arm_async/_core/supervisor.py",
        "            handle._feedback.publish(\n",
        "            (lambda *a: None)(\n",
        ("tests/test_action.py::test_feedback_runs_until_the_goal_ends",),
    ),
    Mutant(
        "no-settle",
        "fast mode steps after one checkpoint instead of waiting for every other task to block",
        "arm_async/_core/settle.py",
        '    """``settle()`` for one member: returns once every task but the parked members is blocked."""',
        '    """``settle()`` for one member."""\n        await anyio.lowlevel.checkpoint()\n        return True',
        ("tests/test_determinism.py",),
    ),
    Mutant(
        "one-waiter",
        "a subscription remembers only its newest waiting receiver",
        "arm_async/topics.py",
        "        self._waiters.append(waiter)\n        try:",
        "        self._waiters.clear()\n        self._waiters.append(waiter)\n        try:",
        ("tests/test_topics.py",),
    ),
    Mutant(
        "sleeper-left-behind",
        "a cancelled sim-time sleep leaves its entry in the clock",
        "arm_async/_core/clock.py",
        "            if not entry.event.is_set():  # cancelled: leave the heap now\n"
        "                self._remove(entry)",
        "            pass",
        ("tests/test_lifecycle.py",),
    ),
    Mutant(
        "brake-uncovered",
        "plan_brake brakes within limits that do not cover the state",
        "trajectories/plan.py",
        "    lim = limits if limits.admits(start) else limits.covering(start)",
        "    lim = limits",
        ("tests/test_trajectories_plan.py",),
    ),
    Mutant(
        "same-tick-new-stream",
        "two commands in one tick start a new stream",
        "arm_async/_core/follower.py",
        "        if self._last is not None and self._last[0] == tick:",
        "        if False:",
        ("tests/test_safety.py", "tests/test_stream.py"),
    ),
    Mutant(
        "canceled-then-preempted",
        "a canceled goal that is then preempted ends PREEMPTED",
        "arm_async/_core/supervisor.py",
        "        if active.handle.status is GoalStatus.CANCELING:\n            self._end(GoalStatus.CANCELED,",
        "        if False:\n            self._end(GoalStatus.CANCELED,",
        ("tests/test_lifecycle.py",),
    ),
    Mutant(
        "progress-one-while-canceling",
        "feedback progress reads 1.0 while CANCELING",
        "arm_async/_core/supervisor.py",
        "                else:\n                    progress = active.progress",
        "                else:\n                    progress = 1.0",
        ("tests/test_lifecycle.py",),
    ),
    Mutant(
        "command-unchecked",
        "arm.command accepts a target it cannot reach within the longest plan",
        "arm_async/_intake.py",
        "            if least > 0.99 * MAX_DURATION:",
        "            if False:",
        ("tests/test_safety.py",),
    ),
    Mutant(
        "command-failure-kills",
        "a planning failure on the command path propagates out of the stepping task",
        "arm_async/_core/follower.py",
        "        except TrajectoryError as exc:\n            self.errors += 1",
        "        except ZeroDivisionError as exc:\n            self.errors += 1",
        ("tests/test_safety.py",),
    ),
    Mutant(
        "unplannable-goal-accepted",
        "a goal whose plan fails is accepted (and never ends) instead of rejected",
        "arm_async/_core/supervisor.py",
        "        if request.error is not None:\n            log.warning",
        "        if False:\n            log.warning",
        ("tests/test_lifecycle.py", "tests/test_action.py"),
    ),
    Mutant(
        "cancel-not-immediate",
        "cancel() leaves the status EXECUTING until the stepping task gets to it",
        "arm_async/goals.py",
        "            self._transition(GoalStatus.CANCELING)\n            if self._on_cancel",
        "            self.__dict__['_pending_cancel'] = True\n            if self._on_cancel",
        ("tests/test_lifecycle.py",),
    ),
]

#: The edge cases later reviews found.
EDGE_CASES = [
    Mutant(
        "paramset-writable",
        "a parameter snapshot hands out its dict: writing through it skips validation",
        "arm_async/params.py",
        '        object.__setattr__(self, "values", _Frozen({k:',
        '        object.__setattr__(self, "values", dict({k:',
        ("tests/test_action.py::test_a_goals_parameter_snapshot_cannot_be_written_through",),
    ),
    Mutant(
        "partial-velocity-servos-accepted",
        "a scene with velocity servos on some arm joints only loads (those servos then drag the arm)",
        "arm_async/scene.py",
        "    if 0 < len(vel_ids) < len(jids):",
        "    if False:",
        ("tests/test_any_arm.py::test_velocity_servos_on_some_joints_only_are_refused_by_name",),
    ),
    Mutant(
        "handed-back-evicts-newest",
        "an item handed back by a cancelled receiver goes to the front of a full queue, evicting the newest",
        "arm_async/topics.py",
        "                elif len(self._queue) == self._queue.maxlen:",
        "                elif False:",
        ("tests/test_topics.py::test_an_item_handed_back_by_a_cancelled_receiver_is_the_oldest_and_a_full_queue_drops_it",),
    ),
    Mutant(
        "arrival-snapped",
        "a plan that ruckig ends a hair off its target snaps to the target in one tick (a jerk spike)",
        "trajectories/plan.py",
        "            arrival = [g if abs(p - g) <= ARRIVAL_ROUNDING * max(1.0, abs(g)) else p\n"
        "                       for p, g in zip(reached, target, strict=True)]",
        "            arrival = list(target)",
        ("tests/test_trajectories_plan.py::test_a_plan_ruckig_ends_short_of_its_target_holds_where_it_arrives_without_a_jerk",
         "tests/test_safety.py::test_a_command_stream_that_ends_a_hair_off_its_target_keeps_the_jerk_limit"),
    ),
    Mutant(
        "monitor-rounding-too-tight",
        "the monitor allows the finite differences only 16 ulps of rounding (the soak's false alarm)",
        "arm_async/testing/monitor.py",
        "ROUNDING_ULPS = 64",
        "ROUNDING_ULPS = 16",
        ("tests/test_fuzz.py::test_soak_example_ur5e_trio_jerk_rounding",),
    ),
    Mutant(
        "fail-after-never-times-out",
        "a sim-time fail_after scope (local or remote) swallows its deadline instead of raising TimeoutError",
        "arm_async/_scopes.py",
        "        if self._fail and fired and self._scope.cancelled_caught:",
        "        if False:",
        ("tests/test_lifecycle.py::test_fail_after_raises_timeout_error_and_move_on_at_past_deadline_cancels_at_once",
         "tests/test_remote_api.py"),
    ),
]
