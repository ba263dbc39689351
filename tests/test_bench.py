"""The benchmark: the command runs and reports every figure, and figure 6 models the lesson honestly."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from arm_async.bench import FIGURES, LessonJoint, lesson_at_goal, lesson_motion, lesson_vs_ours, soft_limited_effort


def test_bench_quick_writes_every_figure(tmp_path) -> None:
    out_file = tmp_path / "bench.json"
    out = subprocess.run(
        [sys.executable, "-m", "arm_async.bench", "--quick", "--json", str(out_file)],
        capture_output=True, text=True, timeout=600, check=False,
    )
    assert out.returncode == 0, out.stderr
    report = json.loads(out_file.read_text())
    assert set(FIGURES) <= set(report)
    for key in FIGURES:
        assert report[key]["how"], key
    assert {"camera_off", "camera_on"} <= set(report["overhead"])
    assert "ratio" in report["overhead"]["camera_off"]
    assert {"rtf", "lateness_p99_ms", "camera_off_lateness", "bare_timer_lateness"} <= set(report["realtime"])
    assert {"step_us", "retarget_tick_us", "plan_us"} <= set(report["planning"])
    assert {"lesson", "arm_async"} <= set(report["lesson_vs_ours"])
    assert "640x480_ms" in report["render"]
    remote = report["remote"]  # skipped with a note without eclipse-zenoh, else every remote figure
    assert remote.get("skipped") or {"goals", "joint_states", "frames", "lateness_with_frames"} <= set(remote)
    viz = report["viz"]  # figure 9: the live view's cost, with a client in another process
    assert viz["realtime"]["camera_off: view + client"]["client_messages"] > 0
    assert {"lateness_p50_ms", "lateness_p99_ms"} <= set(viz["realtime"]["camera_on: record, raw"])
    assert "How each figure was measured" in out.stdout


# -- figure 6: the lesson's servo as Gazebo runs it --------------------------------------------

TARGET = (1.57, 1.57)


def test_the_soft_limits_handle_is_ros_controls() -> None:
    """EffortJointSoftLimitsHandle::enforceLimits, values worked by hand (k_velocity 10, 1 rad/s, 30 N·m)."""
    joint = LessonJoint()  # continuous: velocity bounds are the limit itself
    assert soft_limited_effort(100.0, 0.0, 0.0, joint) == 10.0  # at rest: -10 (v - 1)
    assert soft_limited_effort(100.0, 0.0, 1.0, joint) == 0.0  # at the limit: no more push
    assert soft_limited_effort(100.0, 0.0, 1.5, joint) == -5.0  # above it: braking
    assert soft_limited_effort(-100.0, 0.0, 1.0, joint) == -20.0  # braking from +1 rad/s: -10 (v + 1)
    assert soft_limited_effort(1000.0, 0.0, -5.0, joint) == 30.0  # the effort limit
    assert soft_limited_effort(3.0, 0.0, 0.2, joint) == 3.0  # inside the bounds: untouched
    revolute = LessonJoint(soft_limits=(-2.0, 0.5))  # k_position 15 pulls the velocity bounds in
    assert soft_limited_effort(100.0, 0.6, 0.0, revolute) == -10.0  # past the soft upper limit
    assert soft_limited_effort(100.0, 0.45, 0.0, revolute) == pytest.approx(7.5)  # max_vel = 15 * 0.05


def test_the_lessons_servo_tops_out_near_the_velocity_limit_and_reaches_the_goal() -> None:
    dt, qs, efforts = lesson_motion(TARGET, 4.0)
    assert dt == 0.001 and qs.shape == (4001, 2) and efforts.shape == (4000, 2)
    v = np.abs(np.diff(qs, axis=0) / dt)  # from the recorded motion, not the bench's figures
    # joint_1 turns about the vertical: nothing but the handle acts, and it holds the URDF's 1 rad/s.
    assert 0.97 <= v[:, 0].max() <= 1.05
    # joint_2: gravity helps it along by at most m g l = 1 kg * 9.8 * 0.375 m against the handle's
    # k_velocity 10 N·m per rad/s, and near horizontal it nearly does.
    gravity_push = 1.0 * 9.8 * 0.375 / 10.0
    assert 1.0 + 0.9 * gravity_push <= v[:, 1].max() <= 1.0 + gravity_push + 0.005
    assert np.abs(efforts).max() <= 30.0
    # The lesson's at_goal on its 50 Hz joint states: both joints within 0.05 rad, and it stays.
    states = qs[::20]
    within = np.all(np.abs(states - TARGET) <= 0.05, axis=1)
    first = int(np.argmax(within))
    assert within[first] and within[first:].all() and 1.0 < first * 0.02 < 2.0
    assert lesson_at_goal(qs, dt, TARGET) == pytest.approx(first * 0.02)
    # No integral action, no gravity compensation: joint_2 settles m g l / p past the target.
    assert qs[-1, 0] == pytest.approx(1.57, abs=1e-6)
    assert qs[-1, 1] - 1.57 == pytest.approx(1.0 * 9.8 * 0.375 / 100.0, rel=1e-3)


def test_figure_6_reports_the_lesson_against_ours() -> None:
    figure = lesson_vs_ours()
    lesson, ours = figure["lesson"], figure["arm_async"]
    assert lesson["time_to_goal_s"] == lesson["at_goal_0_05_s"]  # the lesson's own rule
    assert lesson["peak_velocity_rad_s"] < 1.4 and ours["peak_velocity_rad_s"] < 1.01
    assert ours["at_goal_0_05_s"] < ours["time_to_goal_s"]  # ours is done only within 0.01 rad and still
    assert ours["peak_jerk_rad_s3"] < 11 and lesson["peak_jerk_rad_s3"] > 1000
    assert "EffortJointSoftLimitsHandle" in figure["how"]


def test_bench_only_measures_the_figures_named_and_keeps_the_others_of_the_json(tmp_path) -> None:
    from arm_async._cli_args import UsageError
    from arm_async.bench import run

    with pytest.raises(UsageError, match="no bench figure named nope: pick from overhead, realtime"):
        run(quick=True, only=["nope"])
    out_file = tmp_path / "bench.json"
    out_file.write_text(json.dumps({"render": {"how": "kept"}, "lesson_vs_ours": {"how": "replaced"}}))
    out = subprocess.run(
        [sys.executable, "-m", "arm_async.bench", "--quick", "--only", "lesson_vs_ours", "--json", str(out_file)],
        capture_output=True, text=True, timeout=600, check=False,
    )
    assert out.returncode == 0, out.stderr
    assert "6 lesson vs us" in out.stdout and "1 overhead" not in out.stdout
    report = json.loads(out_file.read_text())
    assert report["render"] == {"how": "kept"} and report["lesson_vs_ours"]["how"] != "replaced"
    assert report["runs"][-1]["command"] == "arm-async bench --quick --only lesson_vs_ours"
