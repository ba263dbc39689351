"""``arm-async bench`` and ``python -m arm_async.bench``: run every figure, print the table, write the JSON."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from typing import Any

from .._bench_args import DESCRIPTION, add_arguments
from .runner import run
from .text_table import table

__all__ = ("main", "run_cli")


def _clean(obj: Any) -> Any:
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    return obj


def run_cli(args: argparse.Namespace) -> int:
    """``arm-async bench`` after argument parsing."""
    only = [key.strip() for key in args.only.split(",") if key.strip()] if args.only else []
    report = run(quick=args.quick, camera=not args.no_camera, progress=lambda s: print(s, file=sys.stderr, flush=True),
                 only=only)
    print(table(report))
    if args.json:
        out = _clean(report)
        if only and os.path.exists(args.json):  # the other figures of the file are kept
            with open(args.json) as f:
                kept = json.load(f)
            kept.update({key: out[key] for key in only})
            kept.setdefault("runs", []).append({key: out[key] for key in ("machine", "quick", "command")})
            out = kept
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)
        print(f"figures written to {args.json}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """``python -m arm_async.bench [--quick] [--json FILE] [--no-camera]``."""
    parser = argparse.ArgumentParser(prog="python -m arm_async.bench", description=DESCRIPTION)
    add_arguments(parser)
    return run_cli(parser.parse_args(argv))
