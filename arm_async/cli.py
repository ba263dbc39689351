"""The ``arm-async`` command line: the lesson's rosrun/roslaunch/rosservice/rosparam, the async way.

Commands: ``demo`` (the launch file), ``move`` (rosservice call /arm_mover/safe_move),
``mover`` (rosrun simple_arm simple_mover), ``params`` (rosparam list/get), ``plot`` (a recording's
joints), ``bench``; for an arm served over Zenoh (``arm_async.remote.commands``): ``serve``, ``call``,
``echo``, ``param``, ``list``, ``cancel``. ``demo``, ``move``, ``mover`` and ``serve`` take
``--foxglove``, ``--record`` and ``--video`` (the viz extra; rviz, rosbag and rqt_image_view of today).
Bad arguments give a one-line error and exit code 2.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections.abc import Awaitable, Callable, Sequence
from contextlib import AbstractAsyncContextManager, nullcontext
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from . import _bench_args

# Everything else is imported by the command that needs it: ``arm-async --help`` and ``--version``
# import neither MuJoCo nor anyio, and a broken OpenGL setup cannot break them.
if TYPE_CHECKING:
    from .arm import Arm
    from .camera import CameraConfig
    from .config import LaunchConfig
    from .goals import MoveResult
    from .params import Value

__all__ = ("main",)

#: The top-level --help text: the docstring's first line without its markup.
DESCRIPTION = "The arm-async command line: the lesson's rosrun/roslaunch/rosservice/rosparam, the async way."


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class UsageError(Exception):
    """A bad argument found after parsing: one line on stderr, exit code 2."""


def _scene_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="FILE", help="launch config (TOML); default: the shipped robot_spawn.toml")
    p.add_argument("--scene", metavar="SCENE",
                   help="an embedded scene or an MJCF file (any arm of position servos); without --config, "
                   "the shipped launch file does not apply to it")


def _common(p: argparse.ArgumentParser, *, camera: bool = False) -> None:
    _scene_options(p)
    pace = p.add_mutually_exclusive_group()
    pace.add_argument("--realtime", dest="realtime", action="store_true", default=None,
                      help="pace sim time to the wall clock")
    pace.add_argument("--fast", dest="realtime", action="store_false",
                      help="run as fast as possible (deterministic; the default)")
    p.add_argument("--log-level", default="INFO", metavar="LEVEL",
                   help="console log level: DEBUG, INFO, WARNING, ERROR (default INFO)")
    p.add_argument("--log-file", metavar="FILE", help="also write every log record, debug included, to FILE")
    if camera:
        p.add_argument("--no-camera", action="store_true", help="run without the camera (no OpenGL needed)")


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
    if not camera:
        g.add_argument("--camera", action="store_true", help="render the camera (for --foxglove and --record)")


def _parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = _Parser(prog="arm-async", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"arm-async {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    demo = sub.add_parser("demo", help="the lesson's launch: look away from the sky, save before/after images",
                          description="Start the arm looking at the sky, run look_away, and stop once the "
                          "arm has looked away and settled. Saves before.png and after.png.")
    _common(demo, camera=True)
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
    move.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                      help="set an arm_mover parameter (repeatable), as rosparam set")
    move.add_argument("--speed", type=float, default=1.0, help="fraction (0, 1] of the limits (default 1)")
    move.add_argument("--no-clamp", action="store_true", help="reject an out-of-zone target instead of clamping")
    _common(move)
    _viz_options(move, camera=False)

    mover = sub.add_parser("mover", help="run simple_mover and print joint states (rosrun simple_mover)",
                           description="Stream home + sin(2*pi*0.1*t)*pi/2 to every joint, printing joint states.")
    mover.add_argument("--duration", type=float, default=10.0, metavar="S", help="sim seconds (default 10)")
    mover.add_argument("--print-rate", type=float, default=2.0, metavar="HZ",
                       help="joint states printed per sim second (default 2)")
    _common(mover)
    _viz_options(mover, camera=False)

    params = sub.add_parser("params", help="list the arm_mover parameters as move and demo apply them",
                            description="Print every parameter as move and demo apply it (the shipped launch "
                            "file robot_spawn.toml, or --config FILE): value, default, unit, meaning, and "
                            "where the value came from.")
    _scene_options(params)

    plot = sub.add_parser("plot", help="draw a recording's joints against their limits (the viz extra)",
                          description="Draw each joint's position, velocity, acceleration and jerk from an MCAP "
                          "recording (--record) against the limits in force, with goal phases shaded.")
    plot.add_argument("mcap", metavar="FILE.mcap", help="a recording made with --record")
    plot.add_argument("-o", "--out", metavar="FILE.png", help="the image (default: FILE.png beside the recording)")
    plot.add_argument("--joints", nargs="+", metavar="NAME", help="only these joints (default: all)")
    plot.add_argument("--lesson", action="store_true",
                      help="instead, the lesson's step command beside the recorded move (the bench's figure 6)")

    bench = sub.add_parser("bench", help="measure the async design against the bare loop and the lesson's way",
                           description=_bench_args.DESCRIPTION)
    _bench_args.add_arguments(bench)

    from .remote.commands import add_commands  # argparse only: no Zenoh, no MuJoCo

    add_commands(sub, _scene_options, lambda p: _viz_options(p, camera=True, hold=False))
    return parser


def _config(args: argparse.Namespace) -> LaunchConfig:
    """The launch config a command runs: ``--config`` (or the shipped one), on ``--scene`` if given
    (then, without ``--config``, only that scene's defaults apply)."""
    from .config import LaunchConfig

    scene = getattr(args, "scene", None)
    if scene and not args.config:
        return LaunchConfig(scene=scene, source=f"defaults of {scene}").with_scene(scene)
    cfg = LaunchConfig.load(args.config) if args.config else LaunchConfig.default()
    return cfg.with_scene(scene) if scene else cfg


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


def _realtime(args: argparse.Namespace, cfg: LaunchConfig) -> bool:
    """``--realtime``/``--fast``, else the config's; a live view is watched, so realtime by default."""
    if args.realtime is not None:
        return bool(args.realtime)
    return True if getattr(args, "foxglove", False) else cfg.realtime


def _camera(args: argparse.Namespace, cfg: LaunchConfig) -> bool | CameraConfig:
    """The camera of ``move`` and ``mover``: off, unless --camera or --video asks for it."""
    if not (args.camera or args.video):
        return False
    from .camera import CameraConfig

    return cfg.camera or CameraConfig()


def _positive(name: str, value: float, what: str = "number of seconds") -> float:
    if not (math.isfinite(value) and value > 0):
        raise UsageError(f"{name} must be a positive {what}, got {value!r}")
    return value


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
    from .params import Params, specs_for
    from .scene import load_scene

    params = Params(cfg.params, specs_for(load_scene(cfg.scene, cfg.joints)))
    for item in args.param:
        name, sep, value = item.partition("=")
        if not sep:
            raise UsageError(f"--param needs NAME=VALUE, got {item!r}")
        try:
            number = float(value)
        except ValueError:
            raise UsageError(f"--param {name}: {value!r} is not a number") from None
        params[name.strip()] = number
    start = tuple(args.start) if args.start else cfg.start
    realtime = _realtime(args, cfg)
    async with open_arm(cfg.scene, joints=cfg.joints, realtime=realtime, camera=_camera(args, cfg), params=params,
                        start=start) as arm, _views(args, arm):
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

    duration = _positive("--duration", args.duration)
    every = 1.0 / _positive("--print-rate", args.print_rate, "rate in Hz (joint states per sim second)")
    realtime = _realtime(args, cfg)
    async with (
        open_arm(cfg.scene, joints=cfg.joints, realtime=realtime, camera=_camera(args, cfg), params=cfg.params,
                 start=cfg.start) as arm,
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

    duration = _positive("--duration", args.duration)
    out = _out_dir(args.out)
    camera = None if args.no_camera else cfg.camera
    realtime = _realtime(args, cfg)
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
        if camera is None:
            target = cfg.look_away_target or _demo_target(arm)
            print(f"  camera off: look_away has nothing to watch; calling safe_move{tuple(target)} directly")
            try:
                results.append(await arm.safe_move(*target))
            except MoveError as exc:
                results.append(exc.result)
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
        await arm.sleep(0.5)  # settle
        state = arm.joint_state
        lesson = "never" if result.lesson_time_elapsed is None else f"{result.lesson_time_elapsed:.3f} s"
        print(f"  t={arm.time:.3f} s  safe_move {result.status.name}: time_elapsed {result.time_elapsed:.3f} s "
              f"(optimal plan {result.planned_duration:.3f} s; by the lesson's rule, within 0.05 rad: {lesson})")
        pose = ", ".join(f"{n}={q:.4f}" for n, q in zip(state.name, state.position))
        print(f"  final pose: {pose}")
        still = False
        if camera is not None:
            async with arm.frames() as frames:
                after = await frames.receive()
            path = _save(out / "after.png", after.image)
            still = after.is_uniform(cfg.look_away_tolerance)
            what = "still a uniform image" if still else "the numbered boards, no longer the sky"
            print(f"  t={after.stamp:.3f} s  the camera sees {what} -> {path}")
        sim = arm.time
        await _hold(args, arm)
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

    cfg = _config(args)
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


def _logging(level: str, log_file: str | None) -> None:
    from .logs import configure

    try:
        configure(level, log_file)
    except OSError as exc:
        raise UsageError(f"--log-file {log_file}: cannot open it ({exc.strerror})") from None


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``arm-async``; returns the exit code."""
    parser = _parser()
    args = parser.parse_args(argv)
    from .errors import ArmError

    try:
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
            return run(args, config=_config, configure_logging=_logging, print_result=_print_result, views=_views)
        _logging(args.log_level, args.log_file)
        cfg = _config(args)
        runner = {"demo": _demo, "move": _move, "mover": _mover}[args.command]
        import anyio

        return anyio.run(_interruptible, runner, args, cfg)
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
        print(f"arm-async {args.command}: interrupted; the arm braked to a stop and closed", file=sys.stderr)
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
