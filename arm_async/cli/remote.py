"""The remote tools (``serve``, ``router``, ``call``, ``echo``, ``param``, ``list``, ``cancel``): their
parsers and their runs live in ``arm_async.remote.commands``; this module hands them the CLI's shared
options and printers. Neither Zenoh nor MuJoCo is imported to build the parsers.
"""

from __future__ import annotations

import argparse
from typing import Any

from .._cli_args import arm_options, log_options
from .lesson import print_result
from .views import view_options, views

__all__ = ("add_parsers", "is_remote", "run")


def add_parsers(sub: Any) -> None:
    """Add the remote tools to the CLI's subparsers."""
    from ..remote.commands import add_commands  # argparse only: no Zenoh, no MuJoCo

    add_commands(sub, arm_options, log_options, lambda p: view_options(p, camera=True, hold=False))


def is_remote(command: str) -> bool:
    """Whether ``command`` is one of the remote tools."""
    from ..remote.commands import COMMANDS

    return command in COMMANDS


def run(args: argparse.Namespace) -> int:
    """A remote tool after argument parsing."""
    from ..remote.commands import run

    return run(args, print_result=print_result, views=views)
