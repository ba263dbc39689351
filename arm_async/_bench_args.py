"""The arguments of ``arm-async bench`` (shared by the CLI and ``python -m arm_async.bench``
without either importing the other)."""

from __future__ import annotations

import argparse

__all__ = ("DESCRIPTION", "add_arguments")

DESCRIPTION = "Run every benchmark figure side by side and print a table."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the bench's options to ``parser``."""
    parser.add_argument("--quick", action="store_true", help="short runs (a smoke test, figures are rough)")
    parser.add_argument("--json", metavar="FILE", help="also write the figures as JSON (with --only, into FILE's "
                        "other figures, which are kept)")
    parser.add_argument("--only", metavar="KEY[,KEY]", help="measure only these figures, by their JSON keys: overhead, "
                        "realtime, camera_designs, subscribers, arms, oracle_and_clock, time_optimality, "
                        "cancel_latency, "
                        "per_goal, lesson_vs_ours, render, planning, remote, viz")
    camera = parser.add_mutually_exclusive_group()
    camera.add_argument("--camera", dest="no_camera", action="store_false", default=False,
                        help="measure the figures that need the camera too (the default)")
    camera.add_argument("--no-camera", dest="no_camera", action="store_true",
                        help="skip the figures that need the camera (no OpenGL needed)")
