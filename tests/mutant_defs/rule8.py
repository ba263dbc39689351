"""Safety rule 8's mutants (issue 24): a sparse check, an ignored box, a pair wrongly excluded, a
stream that does not brake, a goal accepted through a collision, a brake that starts at once into
one, a blind oracle."""

from __future__ import annotations

from .mutant import Mutant

MUTANTS = [
    # -- Safety rule 8 (issue 24) --------------------------------------------------------------
    Mutant(
        "rule8-sparse-check",
        "the plan check steps twice as far as its bound proves clear: ticks in between go unchecked",
        "arm_async/_core/clearance.py",
        "            k = min(k + max(steps, 1), last)",
        "            k = min(k + max(2 * steps, 1), last)",
        ("tests/test_rule8_bounds.py::test_the_check_of_a_plan_finds_its_first_tick_too_close_exactly",),
    ),
    Mutant(
        "rule8-box-ignored",
        "the keep-out boxes are added to the checker's model as geoms that collide with nothing",
        "arm_async/_core/rule8_model.py",
        "size=list(box.half_size), contype=-1, conaffinity=-1, group=5",
        "size=list(box.half_size), contype=0, conaffinity=0, group=5",
        ("tests/test_rule8.py::test_a_box_in_front_of_simple_arm_turns_the_lessons_move_into_a_rejection",
         "tests/test_rule8.py::test_a_command_stream_into_a_box_brakes_short_of_it"),
    ),
    Mutant(
        "rule8-pair-wrongly-excluded",
        "the parent filter spares no pair with the world: the first moving link never meets a box or the floor",
        "arm_async/_core/rule8_model.py",
        "if filter_parent and w1 != 0 and w2 != 0 and (w1 == weld[parent[w2]] or w2 == weld[parent[w1]]):",
        "if filter_parent and (w1 == weld[parent[w2]] or w2 == weld[parent[w1]]):",
        ("tests/test_rule8.py::test_a_box_by_the_first_moving_link_is_an_obstacle_to_it",),
    ),
    Mutant(
        "rule8-stream-does-not-brake",
        "a command plan rule 8 refuses is followed anyway",
        "arm_async/_core/follower.py",
        "            hit = guard.check_command(motion, margin_of(ps), horizon)\n"
        "            if hit is not None:\n"
        "                return self._refuse(tick, hit, margin_of(ps), envelope)\n",
        "            hit = guard.check_command(motion, margin_of(ps), horizon)\n",
        ("tests/test_rule8.py::test_a_command_stream_into_a_box_brakes_short_of_it",
         "tests/test_rule8.py::test_the_ur5e_mover_stops_short_of_itself_and_never_commands_a_collision"),
    ),
    Mutant(
        "rule8-goal-accepted",
        "the stepping task accepts a goal whose plan breaks rule 8 (no rejection beside rule 3's)",
        "arm_async/_core/supervisor.py",
        "            elif (hit := check_goal(self._envelope, motion, ps)) is not None:  # rule 8, beside rule 3",
        "            elif False:",
        ("tests/test_rule8.py::test_the_ur5e_refuses_the_issues_folded_pose_naming_the_links_and_goes_on",
         "tests/test_rule8.py::test_a_box_in_front_of_simple_arm_turns_the_lessons_move_into_a_rejection"),
    ),
    Mutant(
        "rule8-brake-at-once",
        "a brake that rule 8 refuses starts at once anyway (no stop along the checked plan)",
        "arm_async/_core/guard.py",
        "        if hit is None or self._unchecked:",
        "        if True:",
        ("tests/test_rule8.py::test_a_cancel_whose_brake_would_cut_the_corner_stops_along_the_checked_path",),
    ),
    Mutant(
        "rule8-monitor-blind",
        "the safety monitor's rule 8 never reports a pair",
        "arm_async/testing/_collisions.py",
        "if (hit[1], hit[2]) not in self._excluded and hit[0] < self.margin - SLACK and (",
        "if False and (",
        ("tests/test_rule8.py::test_the_monitor_catches_an_arm_without_the_rule",),
    ),
]
