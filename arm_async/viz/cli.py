"""The command line's side of the viz package: ``--foxglove``, ``--record``, ``--video`` and
``--hold`` on ``demo``, ``mover`` and ``move``, and the ``plot`` command.

``arm_async.cli`` defines the options and imports this module only when one of them is used, so
``arm-async --help`` and the commands without them import nothing of the viz extra.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import time
import warnings
from collections.abc import AsyncIterator
from contextlib import AsyncExitStack, asynccontextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..arm import Arm

__all__ = ("hold", "plot_command", "views", "wanted")


def wanted(args: argparse.Namespace) -> bool:
    """Whether the command line asked for a live view, a recording or a video."""
    return bool(getattr(args, "foxglove", False) or getattr(args, "record", None) or getattr(args, "video", None))


def _size(path: Path) -> str:
    try:
        size = path.stat().st_size
    except OSError:
        return "?"
    return f"{size / 1e6:.1f} MB" if size >= 1e6 else f"{size / 1e3:.1f} kB"


def _gate_options(args: argparse.Namespace) -> dict[str, Any]:
    """``--foxglove-origin`` and ``--foxglove-tls`` as ``foxglove``'s arguments (left out when not given)."""
    options: dict[str, Any] = {}
    if getattr(args, "foxglove_origin", None):
        options["origins"] = args.foxglove_origin
    if getattr(args, "foxglove_tls", None):
        options["tls"] = tuple(args.foxglove_tls)
    return options


@asynccontextmanager
async def views(args: argparse.Namespace, arm: Arm) -> AsyncIterator[None]:
    """What the options ask for, around the command's work; a summary line for each at the end."""
    async with AsyncExitStack() as stack:
        # Each summary is registered before its context is entered, so it prints after that
        # context has closed: after its last message is written.
        if args.foxglove:
            from .live import InsecureListenWarning, foxglove

            seen: dict[str, Any] = {}
            if args.record:

                def live_recorded() -> None:
                    if "live" in seen:
                        _recorded(Path(args.record), seen["live"].feed.stats.messages)

                stack.callback(live_recorded)
            with warnings.catch_warnings(record=True) as caught:  # said on one line, as the remote says it
                warnings.simplefilter("always", InsecureListenWarning)
                live = await stack.enter_async_context(
                    foxglove(arm, host=args.foxglove_host, port=args.foxglove_port, image=args.image,
                             record=args.record, control=getattr(args, "foxglove_control", False),
                             **_gate_options(args)))
            for w in caught:
                print(f"  warning: {w.message}", file=sys.stderr, flush=True)
            seen["live"] = live
            print(f"  live view: {live.url} (Foxglove: Open connection > Foxglove WebSocket), "
                  f"{'realtime' if arm.realtime else 'fast mode: sim time races ahead of the wall clock'}", flush=True)
            if args.record:
                print(f"  recording to {args.record} (the live view's channels)", flush=True)
        elif args.record:
            from .recorder import record

            seen = {}

            def recorded() -> None:
                if "rec" in seen:
                    _recorded(seen["rec"].path, seen["rec"].messages)

            stack.callback(recorded)
            seen["rec"] = await stack.enter_async_context(record(arm, args.record, image=args.image or "raw"))
            print(f"  recording to {seen['rec'].path}", flush=True)
        if args.video:
            from .video_writer import video

            clip: dict[str, Any] = {}

            def videoed() -> None:
                if "video" in clip:
                    _videoed(clip["video"])

            stack.callback(videoed)
            clip["video"] = vid = await stack.enter_async_context(video(arm, args.video))
            print(f"  writing the camera to {vid.path} at {vid.fps:g} fps", flush=True)
        yield


def _recorded(path: Path, messages: dict[str, int]) -> None:
    states = messages.get("/joint_states", 0)
    frames = sum(n for topic, n in messages.items() if "/image_raw" in topic)
    print(f"  recorded {path}: {sum(messages.values())} messages ({states} joint states, {frames} camera frames) "
          f"in {len(messages)} topics, {_size(path)}; arm-async plot {path} -o {path.with_suffix('.png')}", flush=True)


def _videoed(vid: Any) -> None:
    extra = f", {vid.repeated} repeated for camera periods without a frame" if vid.repeated else ""
    print(f"  video {vid.path}: {vid.frames} frames ({vid.frames / vid.fps:.2f} s at {vid.fps:g} fps){extra}, "
          f"{_size(vid.path)}", flush=True)


async def hold(args: argparse.Namespace, arm: Arm) -> None:
    """``--hold S``: keep the arm and its views up S more seconds of sim time after the work
    (default 0, or with ``--foxglove`` until Ctrl-C). Ctrl-C (or SIGTERM) ends the hold normally."""

    seconds = args.hold if args.hold is not None else (math.inf if args.foxglove else 0.0)
    if seconds <= 0:
        return
    span = "until Ctrl-C" if math.isinf(seconds) else f"{seconds:g} s of sim time"
    notes = ([] if math.isinf(seconds) else ["Ctrl-C ends it"]) + (
        [] if arm.realtime else ["fast mode: sim time paced to the wall clock meanwhile"])
    print(f"  holding: the arm and its views stay up {span}" + (f" ({'; '.join(notes)})" if notes else ""),
          flush=True)
    with arm.paced():  # nobody waits on sim time any more: do not race ahead for nothing
        await _held(arm, seconds)


async def _held(arm: Arm, seconds: float) -> None:
    import anyio

    with anyio.open_signal_receiver(signal.SIGINT, signal.SIGTERM) as signals:
        async with anyio.create_task_group() as tg:

            async def wait() -> None:
                if not math.isinf(seconds):
                    await arm.sleep(seconds)
                else:
                    await anyio.sleep_forever()
                tg.cancel_scope.cancel()

            async def interrupted() -> None:
                async for _ in signals:
                    print("  hold ended by a signal", flush=True)
                    tg.cancel_scope.cancel()
                    return

            tg.start_soon(wait)
            tg.start_soon(interrupted)


def plot_command(args: argparse.Namespace) -> int:
    """``arm-async plot FILE.mcap [-o FILE.png] [--joints ...] [--lesson]``."""
    from .plot import plot_lesson_vs_recording, plot_recording, read_recording

    source = Path(args.mcap)
    if not source.is_file():
        raise FileNotFoundError(f"{args.mcap}: no such file (record one with arm-async demo --record FILE.mcap)")
    out = Path(args.out) if args.out else source.with_suffix(".lesson.png" if args.lesson else ".png")
    start = time.perf_counter()
    shown = [0.0]

    def progress(done: int, total: int) -> None:
        now = time.perf_counter()
        if now - shown[0] >= 1.0 and now - start >= 1.0:  # only long reads show progress
            shown[0] = now
            share = f" ({100 * done / total:.0f}%)" if total else ""
            print(f"  reading {source}: {done} messages{share}", file=sys.stderr, flush=True)

    data = read_recording(source, progress)
    if args.lesson:
        path = plot_lesson_vs_recording(data, out)
    else:
        path = plot_recording(data, out, joints=args.joints, title=f"{source.name}: {len(data.states)} joint states, "
                              f"{len(data.goals)} goal(s)")
    drawn = "the lesson's step command beside the first goal" if args.lesson else ", ".join(args.joints or data.joints)
    print(f"wrote {os.fspath(path)} ({drawn}; {len(data.states)} joint states over "
          f"{data.states[-1] - data.states[0]:.2f} s, {len(data.goals)} goal(s)), {_size(path)}")
    return 0
