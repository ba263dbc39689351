"""``arm-async bench``: what the async design costs and gains, measured side by side in one run.

Run ``arm-async bench`` (or ``python -m arm_async.bench``); ``--quick`` for a smoke run, ``--json FILE``
to keep the figures. Speed figures are medians over alternating repetitions of both sides, so
machine noise hits both alike; the ratio is what to read.

One module a figure (``fig_*``): ``fig_overhead`` (1), ``fig_realtime`` (2), ``fig_camera_designs``
(2b, with ``render_thread``, the render thread it measures), ``fig_scaling`` (2c), ``fig_oracle_and_clock``
(2d), ``fig_optimality`` (3), ``fig_cancel`` (4), ``fig_per_goal`` (5), ``fig_lesson_vs_ours`` (6),
``fig_render_cost`` (7), ``fig_planning`` (8), ``fig_extras`` (9 and 10, measured by
``arm_async.remote.bench`` and ``arm_async.viz.bench``), ``fig_rule8`` (11, Safety rule 8's
checks). Beside them: ``lesson_servo`` (the lesson's ROS servo as Gazebo runs it), ``workload``
(the moves the figures share), ``host`` (this machine), ``runner`` (``run``: every figure in
order), ``text_table`` (the printed table) and ``cli`` (the command).
"""

from __future__ import annotations

from .cli import main, run_cli
from .fig_camera_designs import camera_designs
from .fig_extras import viz_cost
from .fig_lesson_vs_ours import lesson_vs_ours
from .fig_oracle_and_clock import oracle_and_clock
from .fig_overhead import bare_loop, ours, overhead
from .fig_planning import planning_cost
from .fig_render_cost import render_cost
from .fig_scaling import arms, subscribers
from .host import machine, rss_bytes
from .lesson_servo import LESSON_JOINT, LessonJoint, lesson_at_goal, lesson_motion, soft_limited_effort
from .runner import FIGURES, run
from .text_table import table
from .workload import UR5E_WORKLOAD, WORKLOAD, drain_frames

__all__ = (
    "FIGURES", "LESSON_JOINT", "UR5E_WORKLOAD", "WORKLOAD", "LessonJoint", "arms", "bare_loop", "camera_designs",
    "drain_frames", "lesson_at_goal", "lesson_motion", "lesson_vs_ours", "machine", "main", "oracle_and_clock",
    "ours", "overhead", "planning_cost", "render_cost", "rss_bytes", "run", "run_cli", "soft_limited_effort",
    "subscribers", "table", "viz_cost",
)
