"""``run``: one remote tool after argument parsing. Its options are checked first (every endpoint,
the Zenoh configuration file), before any session opens; without eclipse-zenoh it says which extra
to install.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from contextlib import AbstractAsyncContextManager
from typing import Any

__all__ = ("run",)


def run(args: argparse.Namespace, *, print_result: Callable[[Any, Sequence[str]], None],
        views: Callable[[argparse.Namespace, Any], AbstractAsyncContextManager[None]] | None = None) -> int:
    """Run the subcommand ``args.command`` (one of ``COMMANDS``); returns the exit code."""
    from ..._cli_args import launch_config
    from ..errors import require_zenoh
    from ._action import run_call, run_cancel
    from ._echo import run_echo
    from ._listing import run_list
    from ._param import run_param
    from ._serving import run_router, run_serve

    require_zenoh()  # MissingExtra (an ArmError): the CLI prints it on one line
    _check_options(args)
    import anyio

    if args.command == "serve":
        return anyio.run(run_serve, args, launch_config(args), views)
    if args.command == "router":
        return anyio.run(run_router, args)
    runner = {"call": run_call, "echo": run_echo, "param": run_param, "list": run_list,
              "cancel": run_cancel}[args.command]
    return anyio.run(runner, args, print_result)


def _check_options(args: argparse.Namespace) -> None:
    """The endpoints and the Zenoh configuration file the options name, before any session opens."""
    from pathlib import Path

    from ..._cli_args import UsageError
    from .._zenoh import endpoint_problem

    for flag in ("listen", "connect"):
        value = getattr(args, flag, None)
        for ep in [value] if isinstance(value, str) else value or ():
            problem = endpoint_problem(ep)
            if problem is not None:
                raise UsageError(f"--{flag} {ep}: {problem}")
    config = getattr(args, "zenoh_config", None)
    if config is not None and not Path(config).is_file():
        what = "is a directory, not a file" if Path(config).is_dir() else "no such file"
        raise UsageError(f"--zenoh-config {config}: {what} (a Zenoh configuration in JSON5)")
