"""The ``arm-async`` command line: the lesson's rosrun/roslaunch/rosservice/rosparam, the async way.

Commands: ``demo`` (the launch file), ``move`` (rosservice call /arm_mover/safe_move),
``mover`` (rosrun simple_arm simple_mover), ``params`` (rosparam list/get), ``plot`` (a recording's
joints), ``bench``; for an arm served over Zenoh (``arm_async.remote.commands``): ``serve``,
``router``, ``call``, ``echo``, ``param``, ``list``, ``cancel``. ``demo``, ``move``, ``mover`` and
``serve`` open an arm and take the same options (``arm_async._cli_args.arm_options``), and
``--foxglove``, ``--record`` and ``--video`` (the viz extra; rviz, rosbag and rqt_image_view of today).
Bad arguments give a one-line error pointing to the command's ``--help`` and exit code 2; output into
a pipe closed early ends a command quietly with exit code 0.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Awaitable, Callable, Sequence
from contextlib import AbstractAsyncContextManager, nullcontext
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import _bench_args
from ._cli_args import (
    Parser,
    UsageError,
    arm_options,
    camera_of,
    configure_logging,
    launch_config,
    log_options,
    positive,
    realtime_of,
)

# Everything else is imported by the command that needs it: ``arm-async --help`` and ``--version``
# import neither MuJoCo nor anyio, and a broken OpenGL setup cannot break them.
if TYPE_CHECKING:
    from .arm import Arm
    from .config import LaunchConfig
    from .goals import MoveResult
    from .params import Value

__all__ = ("main",)

#: The top-level --help text: the docstring's first line without its markup.
DESCRIPTION = "The arm-async command line: the lesson's rosrun/roslaunch/rosservice/rosparam, the async way."


def _scene_options(p: argparse.ArgumentParser) -> None:
    """``--config`` and ``--scene`` of ``params``, which opens no arm."""
    p.add_argument("--config", metavar="FILE",
                   help="launch config (TOML); default: the shipped robot_spawn.toml (its path is printed)")
    p.add_argument("--scene", metavar="SCENE",
                   help="an embedded scene, an MJCF .xml file or a compiled .mjb model; without --config, the "
                   "shipped launch file does not apply to it")


def _viz_options(p: argparse.ArgumentParser, *, camera: bool, hold: bool = True) -> None:
    """See it and keep it: the live view, the recording, the video (the viz extra)."""
    g = p.add_argument_group("see it and keep it (the viz extra: pip install 'arm_async[viz]')")
    g.add_argument("--foxglove", action="store_true",
                   help="serve a Foxglove live view on ws://HOST:PORT (realtime unless --fast; stays up after the "
                   "work until Ctrl-C, see --hold)")
    g.add_argument("--foxglove-host", default="127.0.0.1", metavar="HOST",
                   help="address of the live view (default 127.0.0.1: this machine only; any other warns: "
                   "everyone who reaches it can watch, and with --foxglove-control move the arm)")
    g.add_argument("--foxglove-control", action="store_true",
                   help="let the live view's clients move the arm (safe_move, cancel) and set parameters "
                   "(default: read-only)")
    g.add_argument("--foxglove-origin", action="append", default=None, metavar="ORIGIN",
                   help="with --foxglove-control, a web page allowed control, e.g. https://app.foxglove.dev "
                   "(the default); repeatable. Native clients (no Origin) always are")
    g.add_argument("--foxglove-tls", nargs=2, default=None, metavar=("CERT.pem", "KEY.pem"),
                   help="serve the live view over wss:// with this PEM certificate and PKCS#8 key")
    g.add_argument("--foxglove-port", type=int, default=8765, metavar="PORT", help="port of the live view (default 8765)")
    g.add_argument("--record", metavar="FILE.mcap", help="record the live view's channels to an MCAP file (zstd)")
    g.add_argument("--video", metavar="FILE.mp4", help="write the camera to a video file"
                   + ("" if camera else " (turns the camera on)"))
    g.add_argument("--image", choices=("raw", "jpeg"), default=None,
                   help="camera channel format (default: jpeg for --foxglove, raw for a --record alone)")
    if hold:
        g.add_argument("--hold", type=float, metavar="S", default=None,
                       help="after the work, keep the arm and its views up S s of sim time (default 0; with "
                       "--foxglove until Ctrl-C)")


def _parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = Parser(prog="arm-async", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"arm-async {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    sub.required = True

    demo = sub.add_parser("demo", help="the lesson's launch: look away from the sky, save before/after images",
                          description="Start the arm looking at the sky, run look_away, and stop once the "
                          "arm has looked away and settled. Saves before.png and after.png.")
    arm_options(demo, camera="on, as the config's [camera] table says", realtime="off, unless --foxglove")
    demo.add_argument("--duration", type=float, default=20.0, metavar="S",
                      help="give up after S seconds of sim time (default 20)")
    demo.add_argument("--out", default=".", metavar="DIR", help="folder for before.png and after.png (default .)")
    _viz_options(demo, camera=True)

    move = sub.add_parser("move", help="one safe_move on a fresh arm (rosservice call /arm_mover/safe_move)",
                          description="Open a fresh simulated arm and call safe_move once; prints the response.")
    move.add_argument("target", type=float, nargs="+", metavar="Q",
                      help="target of each joint, in order [rad, or m for a slide joint]")
    move.add_argument("--from", dest="start", type=float, nargs="+", metavar="Q",
                      help="start position of each joint (default: the config's start, else the scene's home)")
    move.add_argument("--speed", type=float, default=1.0, help="fraction (0, 1] of the limits (default 1)")
    move.add_argument("--no-clamp", action="store_true", help="reject an out-of-zone target instead of clamping")
    arm_options(move, camera="off (--video turns it on)", realtime="off, unless --foxglove")
    _viz_options(move, camera=False)

    mover = sub.add_parser("mover", help="run simple_mover and print joint states (rosrun simple_mover)",
                           description="Stream home + sin(2*pi*0.1*t)*pi/2 to every joint, printing joint states.")
    mover.add_argument("--duration", type=float, default=10.0, metavar="S", help="sim seconds (default 10)")
    mover.add_argument("--print-rate", type=float, default=2.0, metavar="HZ",
                       help="joint states printed per sim second (default 2)")
    arm_options(mover, camera="off (--video turns it on)", realtime="off, unless --foxglove")
    _viz_options(mover, camera=False)

    params = sub.add_parser("params", help="list the arm_mover parameters as move and demo apply them",
                            description="Print every parameter as move and demo apply it (the shipped launch "
                            "file robot_spawn.toml, or --config FILE): value, default, unit, meaning, and "
                            "where the value came from.")
    _scene_options(params)
    log_options(params)

    plot = sub.add_parser("plot", help="draw a recording's joints against their limits (the viz extra)",
                          description="Draw each joint's position, velocity, acceleration and jerk from an MCAP "
                          "recording (--record) against the limits in force, with goal phases shaded.")
    plot.add_argument("mcap", metavar="FILE.mcap", help="a recording made with --record")
    plot.add_argument("-o", "--out", metavar="FILE.png", help="the image (default: FILE.png beside the recording)")
    plot.add_argument("--joints", nargs="+", metavar="NAME", help="only these joints (default: all)")
    plot.add_argument("--lesson", action="store_true",
                      help="instead, the lesson's step command beside the recorded move (the bench's figure 6)")
    log_options(plot)

    bench = sub.add_parser("bench", help="measure the async design against the bare loop and the lesson's way",
                           description=_bench_args.DESCRIPTION)
    _bench_args.add_arguments(bench)
    log_options(bench)

    from .remote.commands import add_commands  # argparse only: no Zenoh, no MuJoCo

    add_commands(sub, arm_options, log_options, lambda p: _viz_options(p, camera=True, hold=False))
    parser.commands = dict(sub.choices)
    return parser


def _views(args: argparse.Namespace, arm: Arm) -> AbstractAsyncContextManager[None]:
    """The live view, recording and video the options ask for (nothing to import without them)."""
    if not (args.foxglove or args.record or args.video):
        return nullcontext()
    from .viz.cli import views

    return views(args, arm)


async def _hold(args: argparse.Namespace, arm: Arm) -> None:
    if args.hold is not None or args.foxglove:
        from .viz.cli import hold

        await hold(args, arm)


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
    from .png import write_png

    try:
        return write_png(path, image)  # type: ignore[arg-type]
    except OSError as exc:
        raise UsageError(f"cannot write {path} ({exc.strerror})") from None


def _listed(values: Sequence[float], fmt: str = "g") -> str:
    return "[" + ", ".join(format(v, fmt) for v in values) + "]"


def _print_result(result: MoveResult, joints: Sequence[str]) -> None:
    clamped = [name for name, c in zip(joints, result.clamped) if c]
    print(f"time_elapsed: {result.time_elapsed:.3f}")
    lesson = "never (not within 0.05 rad)" if result.lesson_time_elapsed is None else f"{result.lesson_time_elapsed:.3f}"
    print(f"lesson_time_elapsed: {lesson}  # the lesson's rule: first 50 Hz joint state within 0.05 rad")
    print(f"status: {result.status.name}")
    print(f"message: {result.message}")
    print(f"requested: {_listed(result.requested)}")
    note = f"  # clamped: {', '.join(clamped)}" if clamped else ""
    print(f"target: {_listed(result.target)}{note}")
    print(f"position: {_listed(result.position, '.4f')}")
    print(f"planned_duration: {result.planned_duration:.3f}")


async def _move(args: argparse.Namespace, cfg: LaunchConfig) -> int:
    from .arm import open_arm
    from .errors import MoveError

    start = tuple(args.start) if args.start else cfg.start
    camera = camera_of(args, cfg, default=False)
    async with open_arm(cfg.scene, joints=cfg.joints, realtime=realtime_of(args, cfg), camera=camera or False,
                        params=cfg.params, start=start) as arm, _views(args, arm):
        try:
            result = await arm.safe_move(*args.target, clamp=not args.no_clamp, speed=args.speed)
        except MoveError as exc:
            result = exc.result
        _print_result(result, arm.joint_names)
        await _hold(args, arm)
    return 0 if result.succeeded else 1


async def _mover(args: argparse.Namespace, cfg: LaunchConfig) -> int:
    import anyio

    from .arm import open_arm
    from .nodes import simple_mover

    duration = positive("--duration", args.duration)
    every = 1.0 / positive("--print-rate", args.print_rate, "rate in Hz (joint states per sim second)")
    camera = camera_of(args, cfg, default=False)
    async with (
        open_arm(cfg.scene, joints=cfg.joints, realtime=realtime_of(args, cfg), camera=camera or False,
                 params=cfg.params, start=cfg.start) as arm,
        _views(args, arm),
    ):
        async with anyio.create_task_group() as tg:
            tg.start_soon(simple_mover, arm)
            t = 0.0
            while t <= duration + 1e-9:
                await arm.wait_until(t)
                s = arm.joint_state
                joints = "  ".join(f"{n}={q:+.4f}" for n, q in zip(s.name, s.position))
                print(f"t={s.stamp:7.2f} s  {joints}  effort={_listed(s.effort, '+.2f')}", flush=True)
                t += every
            tg.cancel_scope.cancel()
        await _hold(args, arm)
    return 0


async def _demo(args: argparse.Namespace, cfg: LaunchConfig) -> int:
    import anyio

    from .arm import open_arm
    from .errors import MoveError
    from .nodes import look_away, simple_mover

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
                        params=cfg.params, start=cfg.start) as arm, _views(args, arm):
        start = ", ".join(f"{n}={q:g}" for n, q in zip(arm.joint_names, arm.joint_state.position))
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
        pose = ", ".join(f"{n}={q:.4f}" for n, q in zip(state.name, state.position))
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
        await _hold(args, arm)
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
    from .params import Params, specs_for
    from .scene import load_scene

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
    print(f"  {'name':<22} {'value':>10} {'default':>10}  {'unit':<8} {'meaning':<{width}}  from")
    for name, spec in specs.items():
        mark, source = ("*", cfg.source) if name in values else (" ", "default")
        print(f" {mark}{name:<22} {show(current[name]):>10} {show(spec.default):>10}  {spec.unit:<8} "
              f"{spec.doc:<{width}}  {source}")
    if values:
        print("  (* set by the config file)")
    return 0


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
    from .errors import ArmError

    try:
        configure_logging(args)
        if args.command == "params":
            return _params(args)
        if args.command == "plot":
            from .viz.cli import plot_command

            return plot_command(args)
        if args.command == "bench":
            from .bench import run_cli

            return run_cli(args)
        from .remote.commands import COMMANDS, run

        if args.command in COMMANDS:
            return run(args, print_result=_print_result, views=_views)
        cfg = launch_config(args)
        runner = {"demo": _demo, "move": _move, "mover": _mover}[args.command]
        import anyio

        return anyio.run(_interruptible, runner, args, cfg)
    except BrokenPipeError:
        raise
    except (UsageError, ArmError, ValueError, OSError) as exc:
        print(f"arm-async {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except ImportError as exc:
        from .viz._deps import MissingExtra

        if not isinstance(exc, MissingExtra):
            raise
        print(f"arm-async {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        opened = args.command in ("demo", "move", "mover")  # the others open no arm (call and serve say theirs)
        print(f"arm-async {args.command}: interrupted" + ("; the arm braked to a stop and closed" if opened else ""),
              file=sys.stderr)
        return 130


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


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
