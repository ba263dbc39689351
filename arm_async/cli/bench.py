"""``arm-async bench``: its options (``arm_async._bench_args``, shared with ``python -m arm_async.bench``);
the benchmark itself (``arm_async.bench``) is imported only when the command runs."""

from __future__ import annotations

import argparse
from typing import Any

from .. import _bench_args
from .._cli_args import log_options

__all__ = ("add_parser", "run")


def add_parser(sub: Any) -> None:
    """Add ``bench`` to the CLI's subparsers."""
    bench = sub.add_parser("bench", help="measure the async design against the bare loop and the lesson's way",
                           description=_bench_args.DESCRIPTION)
    _bench_args.add_arguments(bench)
    log_options(bench, level="WARNING")  # (the lesson's INFO lines of every goal would be measured too)


def run(args: argparse.Namespace) -> int:
    """``arm-async bench`` after argument parsing."""
    from ..bench import run_cli

    return run_cli(args)
