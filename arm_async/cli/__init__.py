"""The ``arm-async`` command line: the lesson's rosrun/roslaunch/rosservice/rosparam, the async way.

Commands: ``demo`` (the launch file), ``move`` (rosservice call /arm_mover/safe_move),
``mover`` (rosrun simple_arm simple_mover), ``params`` (rosparam list/get), ``plot`` (a recording's
joints), ``bench``; for an arm served over Zenoh (``arm_async.remote.commands``): ``serve``,
``router``, ``call``, ``echo``, ``param``, ``list``, ``cancel``. ``demo``, ``move``, ``mover`` and
``serve`` open an arm and take the same options (``arm_async._cli_args.arm_options``), and
``--foxglove``, ``--record`` and ``--video`` (the viz extra; rviz, rosbag and rqt_image_view of today).
Bad arguments give a one-line error pointing to the command's ``--help`` and exit code 2; output into
a pipe closed early ends a command quietly with exit code 0.

One module a command group: ``lesson`` (demo, move, mover, params), ``views`` (the viz extra's
options and ``plot``), ``bench``, and ``remote`` (the remote tools); this one builds the parser
and runs the command.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from .._cli_args import Parser, UsageError, configure_logging
from . import bench, lesson, remote, views

# Everything else is imported by the command that needs it: ``arm-async --help`` and ``--version``
# import neither MuJoCo nor anyio, and a broken OpenGL setup cannot break them.

__all__ = ("main",)


#: The top-level --help text: the docstring's first line without its markup.
DESCRIPTION = "The arm-async command line: the lesson's rosrun/roslaunch/rosservice/rosparam, the async way."


def _parser() -> argparse.ArgumentParser:
    from .. import __version__

    parser = Parser(prog="arm-async", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"arm-async {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    sub.required = True
    lesson.add_parsers(sub)
    views.add_plot_parser(sub)
    bench.add_parser(sub)
    remote.add_parsers(sub)
    parser.commands = dict(sub.choices)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``arm-async``; returns the exit code.

    A reader that closes the pipe early (``arm-async mover | head -2``) ends the command quietly
    with exit code 0: what it asked for was printed; the arm closes (braking) as on any other end.
    """
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        code = _run(args)
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's own flush at exit
    except BaseException as exc:
        if not _broken_pipe(exc):
            raise
        # The standard recipe: stdout goes to /dev/null so that the interpreter's last flush of
        # what is still buffered cannot fail again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
        return 0
    return code


def _broken_pipe(exc: BaseException) -> bool:
    """Whether ``exc`` is a ``BrokenPipeError``, alone or as every leaf of an exception group."""
    if isinstance(exc, BaseExceptionGroup):
        return all(_broken_pipe(e) for e in exc.exceptions)
    return isinstance(exc, BrokenPipeError)


def _run(args: argparse.Namespace) -> int:
    from ..errors import ArmError

    try:
        configure_logging(args)
        if args.command == "plot":
            return views.run_plot(args)
        if args.command == "bench":
            return bench.run(args)
        if remote.is_remote(args.command):
            return remote.run(args)
        return lesson.run(args)
    except BrokenPipeError:
        raise
    except (UsageError, ArmError, ValueError, OSError) as exc:
        print(f"arm-async {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except ImportError as exc:
        from ..viz._deps import MissingExtra

        if not isinstance(exc, MissingExtra):
            raise
        print(f"arm-async {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        opened = args.command in lesson.OPENS_AN_ARM  # the others open no arm (call and serve say theirs)
        print(f"arm-async {args.command}: interrupted" + ("; the arm braked to a stop and closed" if opened else ""),
              file=sys.stderr)
        return 130
