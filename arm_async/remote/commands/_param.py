"""``param list|get|set`` (rosparam) for a served arm: the table of every parameter, one value, or a
change (applied before the tool prints it).
"""

from __future__ import annotations

import argparse
from typing import Any

from ._echo import numbers
from ._parsers import connect_to

__all__ = ("run_param",)


def _show(value: Any) -> str:
    return f"{value:.6g}" if isinstance(value, float) else numbers(value)


async def run_param(args: argparse.Namespace, print_result: Any) -> int:
    """``arm-async param list|get NAME|set NAME VALUE...``."""
    from ...errors import ParameterError

    if args.verb == "list" and (args.name or args.value):
        extra = " ".join([args.name or "", *(f"{v:g}" for v in args.value)]).strip()
        raise ParameterError(f"param list takes no argument, got {extra!r} (`arm-async param get NAME` reads one)")
    async with connect_to(args) as arm:
        params = arm.params
        if args.verb == "list":
            width = max(len(s.doc) for s in params.specs.values())
            print(f"{'name':<22} {'value':>12} {'default':>12}  {'unit':<8} {'meaning':<{width}}")
            for name, spec in params.specs.items():
                print(f"{name:<22} {_show(params[name]):>12} {_show(spec.default):>12}  {spec.unit:<8} "
                      f"{spec.doc:<{width}}")
            return 0
        if not args.name:
            raise ParameterError(f"param {args.verb} needs a parameter name; `arm-async param list` lists them")
        if args.verb == "get":
            if args.value:
                raise ParameterError("param get takes a name only")
            print(_show(params[args.name]))
            return 0
        if not args.value:
            raise ParameterError(f"param set {args.name} needs a value (or one per joint)")
        params[args.name] = args.value[0] if len(args.value) == 1 else args.value
        await params.wait_applied()
        print(f"{args.name}: {_show(params[args.name])}")
    return 0
