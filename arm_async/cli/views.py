"""See it and keep it: the options of the viz extra (``--foxglove``, ``--record``, ``--video``) that
``demo``, ``move``, ``mover`` and ``serve`` take, the views they open, and the ``plot`` command.

Only the options live here: ``arm_async.viz.cli`` (the extra's glue) is imported when one of them is
used, so a command without them imports nothing of the extra.
"""

from __future__ import annotations

import argparse
from contextlib import AbstractAsyncContextManager, nullcontext
from typing import TYPE_CHECKING, Any

from .._cli_args import log_options

if TYPE_CHECKING:
    from ..arm import Arm

__all__ = ("add_plot_parser", "hold", "run_plot", "view_options", "views")


def view_options(p: argparse.ArgumentParser, *, camera: bool, hold: bool = True) -> None:
    """See it and keep it: the live view, the recording, the video (the viz extra)."""
    g = p.add_argument_group("see it and keep it (the viz extra: pip install 'arm_async[viz]')")
    g.add_argument("--foxglove", action="store_true",
                   help="serve a Foxglove live view on ws://HOST:PORT (realtime unless --fast; stays up after the "
                   "work until Ctrl-C, see --hold)")
    g.add_argument("--foxglove-host", default="127.0.0.1", metavar="HOST",
                   help="address of the live view (default 127.0.0.1: this machine only; any other warns: "
                   "everyone who reaches it can watch, and with --foxglove-control move the arm)")
    g.add_argument("--foxglove-control", action="store_true",
                   help="let the live view's clients move the arm (safe_move, cancel) and set parameters "
                   "(default: read-only)")
    g.add_argument("--foxglove-origin", action="append", default=None, metavar="ORIGIN",
                   help="with --foxglove-control, a web page allowed control, e.g. https://app.foxglove.dev "
                   "(the default); repeatable. Native clients (no Origin) always are")
    g.add_argument("--foxglove-tls", nargs=2, default=None, metavar=("CERT.pem", "KEY.pem"),
                   help="serve the live view over wss:// with this PEM certificate and PKCS#8 key")
    g.add_argument("--foxglove-port", type=int, default=8765, metavar="PORT",
                   help="port of the live view (default 8765)")
    g.add_argument("--record", metavar="FILE.mcap", help="record the live view's channels to an MCAP file (zstd)")
    g.add_argument("--video", metavar="FILE.mp4", help="write the camera to a video file"
                   + ("" if camera else " (turns the camera on)"))
    g.add_argument("--image", choices=("raw", "jpeg"), default=None,
                   help="camera channel format (default: jpeg for --foxglove, raw for a --record alone)")
    if hold:
        g.add_argument("--hold", type=float, metavar="S", default=None,
                       help="after the work, keep the arm and its views up S s of sim time (default 0; with "
                       "--foxglove until Ctrl-C)")


def views(args: argparse.Namespace, arm: Arm) -> AbstractAsyncContextManager[None]:
    """The live view, recording and video the options ask for (nothing to import without them)."""
    if not (args.foxglove or args.record or args.video):
        return nullcontext()
    from ..viz.cli import views as open_views

    return open_views(args, arm)


async def hold(args: argparse.Namespace, arm: Arm) -> None:
    """After the work: keep the arm and its views up as ``--hold`` and ``--foxglove`` ask."""
    if args.hold is not None or args.foxglove:
        from ..viz.cli import hold as hold_views

        await hold_views(args, arm)


def add_plot_parser(sub: Any) -> None:
    """Add ``plot`` (a recording's joints against their limits) to the CLI's subparsers."""
    plot = sub.add_parser("plot", help="draw a recording's joints against their limits (the viz extra)",
                          description="Draw each joint's position, velocity, acceleration and jerk from an MCAP "
                          "recording (--record) against the limits in force, with goal phases shaded.")
    plot.add_argument("mcap", metavar="FILE.mcap", help="a recording made with --record")
    plot.add_argument("-o", "--out", metavar="FILE.png", help="the image (default: FILE.png beside the recording)")
    plot.add_argument("--joints", nargs="+", metavar="NAME", help="only these joints (default: all)")
    plot.add_argument("--lesson", action="store_true",
                      help="instead, the lesson's step command beside the recorded move (the bench's figure 6)")
    log_options(plot)


def run_plot(args: argparse.Namespace) -> int:
    """``arm-async plot`` after argument parsing."""
    from ..viz.cli import plot_command

    return plot_command(args)
