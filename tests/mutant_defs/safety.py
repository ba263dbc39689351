"""Mutants of the Safety rules no earlier mutant touched (issue 21): the zone widened to the start,
goals that would leave their zone, the run-out near ±1000 rad, path_tolerance, the goal's parameter
snapshot, look_away never preempting."""

from __future__ import annotations

from .mutant import Mutant

MUTANTS = [
    # -- issue 21: Safety rules no mutant touched ----------------------------------------------
    Mutant(
        "zone-not-widened",
        "a goal's zone is not widened to where the reference started (a goal from outside is refused)",
        "trajectories/plan.py",
        "    lower = tuple(min(lo, p) for lo, p in zip(zone.lower, start.position, strict=True))\n"
        "    upper = tuple(max(hi, p) for hi, p in zip(zone.upper, start.position, strict=True))",
        "    lower, upper = zone.lower, zone.upper",
        ("tests/test_safety.py::test_a_goal_from_outside_its_zone_goes_toward_it_never_further_out",
         "tests/test_safety.py"),
    ),
    Mutant(
        "zone-widened-past-the-start",
        "a goal's zone is widened half a radian past where the reference started",
        "trajectories/plan.py",
        "    lower = tuple(min(lo, p) for lo, p in zip(zone.lower, start.position, strict=True))\n"
        "    upper = tuple(max(hi, p) for hi, p in zip(zone.upper, start.position, strict=True))",
        "    lower = tuple(min(lo, p) - 0.5 for lo, p in zip(zone.lower, start.position, strict=True))\n"
        "    upper = tuple(max(hi, p) + 0.5 for hi, p in zip(zone.upper, start.position, strict=True))",
        ("tests/test_safety.py::test_a_goal_that_would_carry_the_arm_further_out_of_its_zone_is_rejected",
         "tests/test_safety.py"),
    ),
    Mutant(
        "leaving-goal-accepted",
        "a goal that would leave its zone (too fast toward a bound to stop inside) is accepted",
        "arm_async/_core/supervisor.py",
        "            if motion.plan.leaves_zone:",
        "            if False:",
        ("tests/test_safety.py::test_a_goal_that_would_carry_the_arm_further_out_of_its_zone_is_rejected",
         "tests/test_safety.py"),
    ),
    Mutant(
        "command-runs-past-the-bound",
        "the command follower passes through a sample whatever its run-out past ±1000 rad",
        "arm_async/_core/follower.py",
        "            if any(abs(x) + _runout(v, limits, i, coast) > MAX_POSITION",
        "            if False and any(abs(x) + _runout(v, limits, i, coast) > MAX_POSITION",
        ("tests/test_safety.py::test_commands_at_the_bound_never_end_the_arm",
         "tests/test_fuzz_bound.py::test_the_bound_is_never_passed_by_an_ulp",
         "tests/test_fuzz_bound.py::test_fuzz_at_the_bound"),
    ),
    Mutant(
        "command-runout-without-coast",
        "the run-out near ±1000 rad forgets the coast until the stream counts as stopped",
        "arm_async/_core/follower.py",
        "    return abs(v) * (seconds + abs(v) / a + a / j)",
        "    return abs(v) * (abs(v) / a + a / j)",
        ("tests/test_safety.py::test_a_sparse_stream_near_the_bound_counts_the_coast_in_its_run_out",
         "tests/test_safety.py::test_commands_at_the_bound_never_end_the_arm",
         "tests/test_fuzz_bound.py::test_the_bound_is_never_passed_by_an_ulp",
         "tests/test_fuzz_bound.py::test_fuzz_at_the_bound"),
    ),
    Mutant(
        "path-tolerance-ignored",
        "a goal whose tracking error exceeds path_tolerance is not aborted",
        "arm_async/_core/supervisor.py",
        "                if error > active.path_tolerance:",
        "                if False:",
        ("tests/test_action.py::test_an_obstructed_arm_aborts_with_the_path_tolerance_reason",
         "tests/test_cli_papercuts.py::test_demo_fails_when_the_move_does_not_succeed"),
    ),
    Mutant(
        "path-tolerance-loose",
        "the path_tolerance abort allows ten times the tolerance",
        "arm_async/_core/supervisor.py",
        "                if error > active.path_tolerance:",
        "                if error > 10 * active.path_tolerance:",
        ("tests/test_action.py::test_an_obstructed_arm_aborts_with_the_path_tolerance_reason",
         "tests/test_cli_papercuts.py::test_demo_fails_when_the_move_does_not_succeed"),
    ),
    Mutant(
        "goal-snapshot-at-decide",
        "a goal is planned with the parameters live at the tick that decides it, not those of its call",
        "arm_async/_core/requests.py",
        "            if kind is RequestKind.GOAL:\n                supervisor.submit(payload)\n"
        "                woke = supervisor.apply() or woke",
        "            if kind is RequestKind.GOAL:\n                payload.params = self.params.snapshot()\n"
        "                supervisor.submit(payload)\n                woke = supervisor.apply() or woke",
        ("tests/test_safety.py::test_a_parameter_set_inside_the_start_move_window_does_not_reach_the_goal",
         "tests/test_safety.py"),
    ),
    Mutant(
        "look-away-preempts",
        "look_away sends its goal while another goal is active (it preempts a goal it did not send)",
        "arm_async/nodes.py",
        "                if arm.active_goal is not None:  # somebody's goal: never preempt it\n"
        "                    busy_at, moving = arm.time, True\n                    continue\n",
        "",
        ("tests/test_nodes.py::test_look_away_takes_no_joint_state_from_during_a_goal_as_still",
         "tests/test_nodes.py::test_look_away_never_preempts_a_goal_it_did_not_send", "tests/test_nodes.py"),
    ),
    Mutant(
        "look-away-still-right-after-a-goal",
        "look_away's joint-state watcher forgets the goals it saw active (a state from the goal says still)",
        "arm_async/nodes.py",
        "                if arm.active_goal is not None:\n                    busy_at = arm.time\n",
        "",
        ("tests/test_nodes.py::test_look_away_takes_no_joint_state_from_during_a_goal_as_still", "tests/test_nodes.py"),
    ),
]
