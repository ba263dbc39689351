"""The tools of the safe_move action: ``call`` (rosservice call: a progress bar from the feedback,
then the result; Ctrl-C cancels the goal) and ``cancel`` (one goal, or every goal).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from typing import Any

from ._parsers import connect_to

__all__ = ("run_call", "run_cancel")


def _bar(fraction: float, width: int = 30) -> str:
    filled = round(max(0.0, min(fraction, 1.0)) * width)
    return "[" + "#" * filled + " " * (width - filled) + "]"


async def run_call(args: argparse.Namespace, print_result: Callable[[Any, Sequence[str]], None]) -> int:
    """Send the goal, show its progress (on a terminal), print the result. Ctrl-C (or SIGTERM)
    cancels the goal: the arm brakes, and the result says where it stopped."""
    import signal

    import anyio

    handle: Any = None
    interrupted = ""
    with anyio.open_signal_receiver(signal.SIGINT, signal.SIGTERM) as signals:
        async with connect_to(args) as arm, anyio.create_task_group() as tg:

            async def watch() -> None:
                nonlocal interrupted
                async for signum in signals:
                    interrupted = signal.Signals(signum).name
                    if handle is None:
                        tg.cancel_scope.cancel()  # no goal yet: leaving cancels one that was accepted
                    else:
                        handle.cancel()  # the result below says how it ended
                    return

            tg.start_soon(watch)
            handle = await arm.start_move(*args.target, clamp=not args.no_clamp, speed=args.speed)
            show = not args.no_progress and sys.stdout.isatty()
            progress = 0.0
            async for fb in handle.feedback():
                progress = fb.progress
                if show:
                    print(f"\r{_bar(fb.progress)} {fb.progress * 100:5.1f}%  t={fb.stamp:7.3f} s  "
                          f"{fb.status.name.lower():<9} remaining {fb.time_remaining:5.2f} s", end="", flush=True)
            result = await handle.wait()
            tg.cancel_scope.cancel()
            if show:
                done = 1.0 if result.succeeded else progress
                print(f"\r{_bar(done)} {done * 100:5.1f}%  {result.status.name} after {result.time_elapsed:.3f} s"
                      + " " * 20, flush=True)
            print_result(result, arm.joint_names)
    if interrupted:
        if handle is None:
            print(f"arm-async call: {interrupted}: stopped before the goal was accepted (none runs)", file=sys.stderr)
        elif result.status.name == "CANCELED":
            where = ", ".join(f"{n}={q:.4f}" for n, q in zip(arm.joint_names, result.position, strict=True))
            print(f"arm-async call: {interrupted}: goal {handle.goal_id} canceled; the arm braked to a stop at "
                  f"{where}", file=sys.stderr)
        else:
            print(f"arm-async call: {interrupted}: goal {handle.goal_id} had already ended {result.status.name}",
                  file=sys.stderr)
        return 130
    return 0 if result.succeeded else 1


async def run_cancel(args: argparse.Namespace, print_result: Any) -> int:
    """``arm-async cancel``: one goal (``--goal``) or every goal; exit 1 when no such goal runs."""
    from .. import wire

    async with connect_to(args) as arm:
        if args.goal:
            goal_id = wire.ident("--goal", args.goal)
            data = await arm._request(arm._keys.cancel_goal, wire.encode_goal_ref(goal_id), "cancel")
            code, canceling, _ = wire.decode_cancel_reply(data)
            print({wire.CANCEL_OK: f"canceling {goal_id}", wire.CANCEL_UNKNOWN_GOAL: f"no goal {goal_id}",
                   wire.CANCEL_TERMINATED: f"goal {goal_id} had already ended",
                   wire.CANCEL_REJECTED: f"the server refused to cancel {goal_id}"}[code])
            return 0 if code == wire.CANCEL_OK else 1
        canceling = await arm.cancel_all()
        print(f"canceling {len(canceling)} goal(s)" + "".join(f"\n  {g}" for g in canceling))
    return 0
