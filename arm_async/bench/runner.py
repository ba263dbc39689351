"""Every figure, in order: ``run`` measures them and returns the report."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import anyio

from .._cli_args import UsageError
from .fig_camera_designs import camera_designs
from .fig_cancel import cancel_latency
from .fig_extras import remote, viz_cost
from .fig_lesson_vs_ours import lesson_vs_ours
from .fig_optimality import optimality
from .fig_oracle_and_clock import oracle_and_clock
from .fig_overhead import overhead
from .fig_per_goal import per_goal
from .fig_planning import planning_cost
from .fig_realtime import realtime
from .fig_render_cost import render_cost
from .fig_rule8 import rule8_cost
from .fig_scaling import arms, subscribers
from .host import machine
from .workload import WORKLOAD

__all__ = ("FIGURES", "run")


#: Keys of the JSON report, one per figure.
FIGURES = (
    "overhead", "realtime", "camera_designs", "subscribers", "arms", "oracle_and_clock", "time_optimality",
    "cancel_latency", "per_goal", "lesson_vs_ours", "render", "planning", "remote", "viz", "rule8",
)


def run(quick: bool = False, camera: bool = True, progress: Callable[[str], None] = lambda s: None,
        only: Sequence[str] = ()) -> dict[str, Any]:
    """Measure every figure (``only``: just these keys of ``FIGURES``); returns the report (as
    written by ``--json``).

    Raises:
        UsageError: a key of ``only`` is not one of ``FIGURES``.
    """
    unknown = sorted(set(only) - set(FIGURES))
    if unknown:
        raise UsageError(f"no bench figure named {', '.join(unknown)}: pick from {', '.join(FIGURES)}")
    command = "arm-async bench" + (" --quick" if quick else "") + (f" --only {','.join(only)}" if only else "")
    report: dict[str, Any] = {"machine": machine(), "quick": quick, "command": command}
    skipped = {"how": "skipped (--no-camera)"}
    steps: list[tuple[str, str, Callable[[], dict[str, Any]]]] = [
        ("overhead", "overhead against the bare loop",
         lambda: overhead(reps=1 if quick else 5, rounds=1 if quick else 4, camera=camera)),
        ("realtime", "realtime pacing", lambda: anyio.run(realtime, 1.0 if quick else 20.0, camera)),
        ("camera_designs", "the render worker: process and thread",
         lambda: camera_designs(1.0 if quick else 10.0, 1 if quick else 3, 1 if quick else len(WORKLOAD))
         if camera else skipped),
        ("subscribers", "many subscribers",
         lambda: subscribers(1 if quick else 5, 10 if quick else 100, 1 if quick else len(WORKLOAD))
         if camera else skipped),
        ("arms", "many arms in one event loop", lambda: arms(1 if quick else 9, 1 if quick else 2)),
        ("oracle_and_clock", "the safety oracle and the clock rule", lambda: oracle_and_clock(1 if quick else 5)),
        ("time_optimality", "time-optimality", lambda: anyio.run(optimality, 5 if quick else 40, 7)),
        ("cancel_latency", "cancel latency", lambda: anyio.run(cancel_latency, 2 if quick else 10)),
        ("per_goal", "per-goal cost and memory",
         lambda: anyio.run(per_goal, 100 if quick else 1000, 200 if quick else 10_000)),
        ("lesson_vs_ours", "the lesson's way vs ours", lesson_vs_ours),
        ("render", "renderer cost", lambda: render_cost(5 if quick else 50) if camera else skipped),
        ("planning", "planning cost", lambda: planning_cost(2000 if quick else 20_000)),
        ("remote", "the arm served over Zenoh", lambda: remote(quick, camera)),
        ("viz", "live view and recording (the viz extra)", lambda: viz_cost(quick, camera)),
        ("rule8", "Safety rule 8's checks", lambda: rule8_cost(quick)),
    ]
    steps = [step for step in steps if not only or step[0] in only]
    for k, (key, what, measure) in enumerate(steps, 1):
        progress(f"{k}/{len(steps)} {what}")
        report[key] = measure()
    return report
