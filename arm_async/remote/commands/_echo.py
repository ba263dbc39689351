"""``echo`` (rostopic echo): each message of a served arm's topic, as text; camera frames as a
one-line summary.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

from ._parsers import connect_to

__all__ = ("numbers", "run_echo")


def numbers(values: Sequence[float], fmt: str = ".6g") -> str:
    """``values`` as ``[a, b, ...]``, each formatted by ``fmt``."""
    return "[" + ", ".join(format(v, fmt) for v in values) + "]"


async def run_echo(args: argparse.Namespace, print_result: Any) -> int:
    """``arm-async echo TOPIC``: print its messages (one with ``--once``)."""
    async with connect_to(args) as arm:
        if args.topic == "joint_states":
            async with arm.joint_states(queue_size=100) as states:
                async for s in states:
                    print(f"stamp: {s.stamp:.3f}\nname: [{', '.join(s.name)}]\nposition: {numbers(s.position)}\n"
                          f"velocity: {numbers(s.velocity)}\neffort: {numbers(s.effort)}\n---", flush=True)
                    if args.once:
                        break
        elif args.topic == "feedback":
            async with arm.action_feedback(queue_size=100) as feedback:
                async for goal_id, fb in feedback:
                    print(f"goal_id: {goal_id}\nstamp: {fb.stamp:.3f}\nstatus: {fb.status.name}\n"
                          f"progress: {fb.progress:.4f}\ntime_remaining: {fb.time_remaining:.3f}\n"
                          f"tracking_error: {fb.tracking_error:.6f}\nposition: {numbers(fb.position)}\n"
                          f"desired: {numbers(fb.desired)}\n---", flush=True)
                    if args.once:
                        break
        else:
            async with arm.frames(queue_size=1) as frames:
                async for f in frames:
                    mean = f.image.reshape(-1, 3).mean(axis=0)
                    print(f"stamp={f.stamp:.3f} seq={f.seq} {f.width}x{f.height} rgb8 "
                          f"mean=({mean[0]:.1f}, {mean[1]:.1f}, {mean[2]:.1f}) uniform={f.is_uniform()}", flush=True)
                    if args.once:
                        break
    return 0
