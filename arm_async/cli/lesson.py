"""The lesson's commands: ``demo`` (the launch file), ``move`` (rosservice call /arm_mover/safe_move),
``mover`` (rosrun simple_arm simple_mover) and ``params`` (rosparam list/get).

``demo``, ``move`` and ``mover`` open an arm and take the same options
(``arm_async._cli_args.arm_options``) plus the viz extra's (``arm_async.cli.views``); each runs
until it ends or Ctrl-C, which brakes the arm. Everything but argparse is imported by the command
that needs it.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Awaitable, Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._cli_args import UsageError, arm_options, camera_of, launch_config, log_options, positive, realtime_of
from .views import hold, view_options, views

if TYPE_CHECKING:
    from ..arm import Arm
    from ..config import LaunchConfig
    from ..goals import MoveResult
    from ..params import Value

__all__ = ("OPENS_AN_ARM", "add_parsers", "print_result", "run")

#: The lesson's commands that open an arm (Ctrl-C brakes it).
OPENS_AN_ARM = ("demo", "move", "mover")


def add_parsers(sub: Any) -> None:
    """Add the lesson's commands to the CLI's subparsers."""
    demo = sub.add_parser("demo", help="the lesson's launch: look away from the sky, save before/after images",
                          description="Start the arm looking at the sky, run look_away, and stop once the "
                          "arm has looked away and settled. Saves before.png and after.png.")
    arm_options(demo, camera="on, as the config's [camera] table says", realtime="off, unless --foxglove")
    demo.add_argument("--duration", type=float, default=20.0, metavar="S",
                      help="give up after S seconds of sim time (default 20)")
    demo.add_argument("--out", default=".", metavar="DIR", help="folder for before.png and after.png (default .)")
    view_options(demo, camera=True)

    move = sub.add_parser("move", help="one safe_move on a fresh arm (rosservice call /arm_mover/safe_move)",
                          description="Open a fresh simulated arm and call safe_move once; prints the response.")
    move.add_argument("target", type=float, nargs="+", metavar="Q",
                      help="target of each joint, in order [rad, or m for a slide joint]")
    move.add_argument("--from", dest="start", type=float, nargs="+", metavar="Q",
                      help="start position of each joint (default: the config's start, else the scene's home)")
    move.add_argument("--speed", type=float, default=1.0, help="fraction (0, 1] of the limits (default 1)")
    move.add_argument("--no-clamp", action="store_true", help="reject an out-of-zone target instead of clamping")
    arm_options(move, camera="off (--video turns it on)", realtime="off, unless --foxglove")
    view_options(move, camera=False)

    mover = sub.add_parser("mover", help="run simple_mover and print joint states (rosrun simple_mover)",
                           description="Stream home + sin(2*pi*0.1*t)*pi/2 to every joint, printing joint states.")
    mover.add_argument("--duration", type=float, default=10.0, metavar="S", help="sim seconds (default 10)")
    mover.add_argument("--print-rate", type=float, default=2.0, metavar="HZ",
                       help="joint states printed per sim second (default 2)")
    arm_options(mover, camera="off (--video turns it on)", realtime="off, unless --foxglove")
    view_options(mover, camera=False)

    params = sub.add_parser("params", help="list the arm_mover parameters as move and demo apply them",
                            description="Print every parameter as move and demo apply it (the shipped launch "
                            "file robot_spawn.toml, or --config FILE): value, default, unit, meaning, and "
                            "where the value came from.")
    _scene_options(params)
    log_options(params)


def _scene_options(p: argparse.ArgumentParser) -> None:
    """``--config`` and ``--scene`` of ``params``, which opens no arm."""
    p.add_argument("--config", metavar="FILE",
                   help="launch config (TOML); default: the shipped robot_spawn.toml (its path is printed)")
    p.add_argument("--scene", metavar="SCENE",
                   help="an embedded scene, an MJCF .xml file or a compiled .mjb model; without --config, the "
                   "shipped launch file does not apply to it")


def run(args: argparse.Namespace) -> int:
    """One of the lesson's commands after argument parsing; returns the exit code."""
    if args.command == "params":
        return _params(args)
    cfg = launch_config(args)
    runner = {"demo": _demo, "move": _move, "mover": _mover}[args.command]
    import anyio

    return anyio.run(_interruptible, runner, args, cfg)


def _out_dir(value: str) -> Path:
    """The demo's --out folder, created if needed; one-line errors when it cannot hold the images."""
    out = Path(value)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {value}: is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"--out {value}: cannot create the folder ({exc.strerror})") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise UsageError(f"--out {value}: the folder is not writable")
    return out


def _save(path: Path, image: object) -> Path:
    from ..png import write_png

    try:
        return write_png(path, image)  # type: ignore[arg-type]
    except OSError as exc:
        raise UsageError(f"cannot write {path} ({exc.strerror})") from None


def _listed(values: Sequence[float], fmt: str = "g") -> str:
    return "[" + ", ".join(format(v, fmt) for v in values) + "]"


def print_result(result: MoveResult, joints: Sequence[str]) -> None:
    """Print a safe_move response as ``rosservice call`` does, one field a line (move and call)."""
    clamped = [name for name, c in zip(joints, result.clamped, strict=True) if c]
    print(f"time_elapsed: {result.time_elapsed:.3f}")
    lesson = ("never (not within 0.05 rad)" if result.lesson_time_elapsed is None
              else f"{result.lesson_time_elapsed:.3f}")
    print(f"lesson_time_elapsed: {lesson}  # the lesson's rule: first 50 Hz joint state within 0.05 rad")
    print(f"status: {result.status.name}")
    print(f"message: {result.message}")
    print(f"requested: {_listed(result.requested)}")
    note = f"  # clamped: {', '.join(clamped)}" if clamped else ""
    print(f"target: {_listed(result.target)}{note}")
    print(f"position: {_listed(result.position, '.4f')}")
    print(f"planned_duration: {result.planned_duration:.3f}")


async def _move(args: argparse.Namespace, cfg: LaunchConfig) -> int:
    from ..arm import open_arm
    from ..errors import MoveError

    start = tuple(args.start) if args.start else cfg.start
    camera = camera_of(args, cfg, default=False)
    async with open_arm(cfg.scene, joints=cfg.joints, realtime=realtime_of(args, cfg), camera=camera or False,
                        params=cfg.params, start=start, keep_out=cfg.keep_out) as arm, views(args, arm):
        try:
            result = await arm.safe_move(*args.target, clamp=not args.no_clamp, speed=args.speed)
        except MoveError as exc:
            result = exc.result
        print_result(result, arm.joint_names)
        await hold(args, arm)
    return 0 if result.succeeded else 1


async def _mover(args: argparse.Namespace, cfg: LaunchConfig) -> int:
    import anyio

    from ..arm import open_arm
    from ..nodes import simple_mover

    duration = positive("--duration", args.duration)
    every = 1.0 / positive("--print-rate", args.print_rate, "rate in Hz (joint states per sim second)")
    camera = camera_of(args, cfg, default=False)
    async with (
        open_arm(cfg.scene, joints=cfg.joints, realtime=realtime_of(args, cfg), camera=camera or False,
                 params=cfg.params, start=cfg.start, keep_out=cfg.keep_out) as arm,
        views(args, arm),
    ):
        async with anyio.create_task_group() as tg:
            tg.start_soon(simple_mover, arm)
            t = 0.0
            while t <= duration + 1e-9:
                await arm.wait_until(t)
                s = arm.joint_state
                joints = "  ".join(f"{n}={q:+.4f}" for n, q in zip(s.name, s.position, strict=True))
                print(f"t={s.stamp:7.2f} s  {joints}  effort={_listed(s.effort, '+.2f')}", flush=True)
                t += every
            tg.cancel_scope.cancel()
        await hold(args, arm)
    return 0


async def _demo(args: argparse.Namespace, cfg: LaunchConfig) -> int:
    import anyio

    from ..arm import open_arm
    from ..errors import MoveError
    from ..nodes import look_away, simple_mover

    duration = positive("--duration", args.duration)
    out = _out_dir(args.out)
    camera = camera_of(args, cfg, default=True)
    realtime = realtime_of(args, cfg)
    zone = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={_listed(v)}" for k, v in cfg.params.items())
    print(f"arm_async demo: the simple_arm lesson's launch ({cfg.source})")
    cam = "off" if camera is None else f"{camera.width}x{camera.height} @ {camera.rate:g} Hz"
    print(f"  scene {cfg.scene}, {'realtime' if realtime else 'fast'} mode, camera {cam}; "
          f"arm_mover: {zone or 'defaults'}")
    wall = time.perf_counter()
    async with open_arm(cfg.scene, joints=cfg.joints, realtime=realtime, camera=camera or False,
                        params=cfg.params, start=cfg.start, keep_out=cfg.keep_out) as arm, views(args, arm):
        start = ", ".join(f"{n}={q:g}" for n, q in zip(arm.joint_names, arm.joint_state.position, strict=True))
        print(f"  t={arm.time:.3f} s  start at {start}")
        results: list[MoveResult] = []
        ended: list[float] = []  # the sim time the goal ended at (its waiter wakes on that tick)
        if camera is None:
            target = cfg.look_away_target or _demo_target(arm)
            print(f"  camera off: look_away has nothing to watch; calling safe_move{tuple(target)} directly")
            try:
                results.append(await arm.safe_move(*target))
            except MoveError as exc:
                results.append(exc.result)
            ended.append(arm.time)
        else:
            async with arm.frames() as frames:
                before = await frames.receive()
            path = _save(out / "before.png", before.image)
            what = "a uniform image (the sky)" if before.is_uniform() else "a non-uniform image"
            print(f"  t={before.stamp:.3f} s  the camera sees {what} -> {path}")
            async with anyio.create_task_group() as tg:
                if cfg.simple_mover:
                    tg.start_soon(simple_mover, arm)

                async def watch() -> None:
                    results.extend(await look_away(arm, target=cfg.look_away_target,
                                                   tolerance=cfg.look_away_tolerance, max_moves=1))
                    ended.append(arm.time)
                    tg.cancel_scope.cancel()

                if cfg.look_away:
                    tg.start_soon(watch)
                await arm.sleep(duration)
                tg.cancel_scope.cancel()
        if not results:
            _fail(f"look_away did not move the arm within {duration:g} s of sim time "
                  "(is [nodes] look_away on, and is the arm looking at the sky?)")
            return 1
        result = results[0]
        lesson = "never" if result.lesson_time_elapsed is None else f"{result.lesson_time_elapsed:.3f} s"
        end = ended[0] if ended else arm.time
        print(f"  t={end:.3f} s  safe_move {result.status.name}: time_elapsed {result.time_elapsed:.3f} s "
              f"(optimal plan {result.planned_duration:.3f} s; by the lesson's rule, within 0.05 rad: {lesson})")
        await arm.sleep(0.5)  # settle
        settled = arm.time
        state = arm.joint_state
        pose = ", ".join(f"{n}={q:.4f}" for n, q in zip(state.name, state.position, strict=True))
        print(f"  t={state.stamp:.3f} s  final pose: {pose}")
        still = False
        if camera is not None:
            async with arm.frames() as frames:
                after = await frames.receive()
                while after.stamp < settled:  # a frame of before the settle (the camera streams already)
                    after = await frames.receive()
            path = _save(out / "after.png", after.image)
            still = after.is_uniform(cfg.look_away_tolerance)
            what = "still a uniform image" if still else "the numbered boards, no longer the sky"
            print(f"  t={after.stamp:.3f} s  the camera sees {what} -> {path}")
        await hold(args, arm)
        sim = arm.time  # the hold included: the wall time below includes it too
    elapsed = time.perf_counter() - wall
    print(f"done: {sim:.2f} s of sim time in {elapsed:.2f} s of wall time ({sim / elapsed:.1f}x real time)")
    if not result.succeeded:
        requested = ", ".join(f"{v:g}" for v in result.requested)
        _fail(f"safe_move({requested}) ended {result.status.name}: {result.message}")
        return 1
    if still:
        reached = ", ".join(f"{v:g}" for v in result.target)
        _fail(f"the camera still sees a uniform image after look_away moved the arm to ({reached}): "
              "the numbers are not in view")
        return 1
    return 0


def _demo_target(arm: Arm) -> tuple[float, ...]:
    """Where the camera-less demo moves: the lesson's (1.57, 1.57) on a two-joint arm, else 0.5 rad
    from home on every joint (clamped into the safe zone by safe_move, as the lesson clamps)."""
    if len(arm.joint_names) == 2:
        return (1.57, 1.57)
    return tuple(q + 0.5 for q in arm.home)


def _fail(message: str) -> None:
    """The demo's own failures: one plain line on stderr (the exit code is 1)."""
    print(f"arm-async demo: {message}", file=sys.stderr)


def _params(args: argparse.Namespace) -> int:
    from ..params import Params, specs_for
    from ..scene import load_scene

    cfg = launch_config(args)
    scene = load_scene(cfg.scene, cfg.joints)
    specs = specs_for(scene)
    values = cfg.params
    current = Params(values, specs)
    shipped = "" if args.config or args.scene else ", the shipped launch file"
    joints = ", ".join(f"{i + 1}={name}" for i, name in enumerate(scene.joints))
    print(f"arm_mover parameters as move and demo apply them ({cfg.source}{shipped}):")
    print(f"  scene {cfg.scene}: joints {joints}")

    def show(v: Value) -> str:
        return f"{v:.6g}" if isinstance(v, float) else _listed(v, ".6g")

    width = max(len(spec.doc) for spec in specs.values())
    span = max(len(spec.range_text()) for spec in specs.values())
    print(f"  {'name':<22} {'value':>10} {'default':>10}  {'valid range':<{span}}  {'unit':<8} "
          f"{'meaning':<{width}}  from")
    for name, spec in specs.items():
        mark, source = ("*", cfg.source) if name in values else (" ", "default")
        print(f" {mark}{name:<22} {show(current[name]):>10} {show(spec.default):>10}  {spec.range_text():<{span}}  "
              f"{spec.unit:<8} {spec.doc:<{width}}  {source}")
    if values:
        print("  (* set by the config file)")
    by_source: dict[str, list[str]] = {}
    for name, spec in specs.items():
        by_source.setdefault(spec.source, []).append(name)
    print("  defaults and ranges come from:")
    for origin, names in by_source.items():
        print(f"    {', '.join(names)}: {origin}")
    return 0


async def _interruptible(runner: Callable[[argparse.Namespace, Any], Awaitable[int]], args: argparse.Namespace,
                         cfg: Any) -> int:
    """Run ``runner`` until it ends or Ctrl-C (SIGINT), which then raises ``KeyboardInterrupt``.

    The signal cancels the runner's cancel scope, which stays cancelled until the runner has left
    it (level-triggered): no scope inside can swallow it, as one can swallow the event loop's
    own, edge-triggered, task cancel. Leaving ``open_arm`` that way brakes the arm.
    """
    import signal

    import anyio

    interrupted = False
    result = 0
    error: Exception | None = None
    async with anyio.create_task_group() as tg:

        async def watch() -> None:
            nonlocal interrupted
            with anyio.open_signal_receiver(signal.SIGINT) as signals:
                async for _ in signals:
                    interrupted = True
                    tg.cancel_scope.cancel()
                    return

        tg.start_soon(watch)
        try:
            result = await runner(args, cfg)
        except Exception as exc:  # noqa: BLE001 - raised below as itself, not in a task group's group
            error = exc
        tg.cancel_scope.cancel()
    if interrupted:
        raise KeyboardInterrupt
    if error is not None:
        raise error
    return result

