"""The options the ``arm-async`` commands share, built in one place, and what they resolve to.

Every command that opens an arm (``demo``, ``move``, ``mover``, ``serve``) takes ``arm_options``:
``--config``, ``--scene``, ``--camera/--no-camera``, ``--realtime/--fast``, ``--param NAME=VALUE``
(repeatable), ``--keep-out CX,CY,CZ,HX,HY,HZ`` (repeatable), ``--log-level`` and ``--log-file``;
every other command takes ``log_options``. Building the parsers imports argparse only (no MuJoCo,
no anyio): ``arm-async --help`` works without OpenGL.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, Any, NoReturn

if TYPE_CHECKING:
    from .camera import CameraConfig
    from .config import LaunchConfig
    from .keep_out import KeepOut
    from .params import Value

__all__ = (
    "Parser",
    "UsageError",
    "arm_options",
    "camera_of",
    "configure_logging",
    "keep_out_of",
    "launch_config",
    "log_options",
    "parse_params",
    "positive",
    "realtime_of",
)


class UsageError(Exception):
    """A bad argument found after parsing: one line on stderr, exit code 2."""


class Parser(argparse.ArgumentParser):
    """A parser whose errors are one line pointing to the ``--help`` of the command at fault."""

    commands: dict[str, argparse.ArgumentParser]

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")

    def parse_args(self, args: Sequence[str] | None = None, namespace: Any = None) -> Any:  # type: ignore[override]
        """As argparse's, but an option no parser knows is reported by the subcommand it followed."""
        parsed, extras = self.parse_known_args(args, namespace)
        if extras:
            command = getattr(self, "commands", {}).get(getattr(parsed, "command", None) or "")
            (command or self).error(f"unrecognized arguments: {' '.join(extras)}")
        return parsed


def log_options(p: argparse.ArgumentParser, *, level: str = "INFO") -> None:
    """``--log-level`` (default ``level``) and ``--log-file``: on every command."""
    g = p.add_argument_group("logging")
    g.add_argument("--log-level", default=level, metavar="LEVEL",
                   help=f"console log level: DEBUG, INFO, WARNING, ERROR (default {level})")
    g.add_argument("--log-file", metavar="FILE", help="also write every log record, debug included, to FILE")


def arm_options(p: argparse.ArgumentParser, *, camera: str, realtime: str) -> None:
    """The options of every command that opens an arm; ``camera`` and ``realtime`` say the
    command's defaults in its help."""
    g = p.add_argument_group("the arm (the same options on every command that opens one)")
    g.add_argument("--config", metavar="FILE",
                   help="launch config (TOML); default: the shipped robot_spawn.toml (arm-async params shows "
                   "where it is)")
    g.add_argument("--scene", metavar="SCENE",
                   help="an embedded scene, an MJCF .xml file or a compiled .mjb model (any arm of position "
                   "servos); without --config, the shipped launch file does not apply to it")
    g.add_argument("--camera", action=argparse.BooleanOptionalAction, default=None,
                   help=f"render the camera, or not (--no-camera: no OpenGL needed); default: {camera}")
    pace = g.add_mutually_exclusive_group()
    pace.add_argument("--realtime", dest="realtime", action="store_true", default=None,
                      help=f"pace sim time to the wall clock (default: {realtime})")
    pace.add_argument("--fast", dest="realtime", action="store_false",
                      help="run as fast as possible (deterministic; sim time races ahead of the wall clock)")
    g.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="set an arm_mover parameter (repeatable), as rosparam set; VALUE is a number, or "
                   "one per joint separated by commas (max_velocity=0.5,0.8)")
    g.add_argument("--keep-out", action="append", default=[], metavar="CX,CY,CZ,HX,HY,HZ",
                   help="a keep-out box (repeatable; with the config's [[keep_out]]): center and half sizes "
                   "[m], world frame; no collision geom of the arm comes closer than collision_margin (Safety "
                   "rule 8). Needs an MJCF .xml scene. A first coordinate below 0 takes the = form: "
                   "--keep-out=-0.5,0,1,0.1,0.1,0.1")
    log_options(p)


def parse_params(items: Sequence[str]) -> dict[str, Value]:
    """The ``--param NAME=VALUE`` options as a mapping (checked later, against the scene's specs)."""
    values: dict[str, Value] = {}
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise UsageError(f"--param needs NAME=VALUE, got {item!r}")
        try:
            numbers = tuple(float(x) for x in text.split(","))
        except ValueError:
            raise UsageError(f"--param {name}: {text!r} is not a number (or one per joint, separated by "
                             "commas)") from None
        values[name] = numbers[0] if len(numbers) == 1 else numbers
    return values


def keep_out_of(text: str) -> KeepOut:
    """One ``--keep-out CX,CY,CZ,HX,HY,HZ`` option as a box, or a one-line error naming it."""
    from .errors import ConfigError
    from .keep_out import parse_keep_out

    try:
        return parse_keep_out(text)
    except ConfigError as exc:
        raise UsageError(f"--keep-out {text}: {exc}") from None


def launch_config(args: argparse.Namespace) -> LaunchConfig:
    """The launch config a command runs: ``--config`` (or the shipped one), on ``--scene`` if given
    (then, without ``--config``, only that scene's defaults apply), with the ``--param`` values."""
    from .config import LaunchConfig
    from .errors import ConfigError, ParameterError
    from .scene import load_scene

    scene = getattr(args, "scene", None)
    if scene:
        load_scene(scene)  # a SceneError about the file itself, not about a launch file's [arm] table
    if scene and not args.config:
        cfg = LaunchConfig(scene=scene, source=f"the defaults of {scene}").with_scene(scene)
    else:
        cfg = LaunchConfig.load(args.config) if args.config else LaunchConfig.default()
        if scene:
            try:
                cfg = cfg.with_scene(scene)
            except ConfigError as exc:
                raise UsageError(f"--scene {scene} with --config {args.config or cfg.source}: {exc}") from None
    boxes = getattr(args, "keep_out", ())
    if boxes:  # rule 8
        cfg = replace(cfg, keep_out=cfg.keep_out + tuple(keep_out_of(text) for text in boxes))
    params = parse_params(getattr(args, "param", ()))
    if params:
        try:
            cfg = cfg.with_params(params)
        except ParameterError as exc:
            shown = " ".join(f"--param {item}" for item in args.param)
            raise UsageError(f"{shown}: {exc}") from None
    return cfg


def camera_of(args: argparse.Namespace, cfg: LaunchConfig, *, default: bool) -> CameraConfig | None:
    """The camera a command renders: ``--camera``/``--no-camera``, else the command's default (on:
    the config's ``[camera]``); ``--video`` turns it on. None when off."""
    from .camera import CameraConfig

    wanted = args.camera
    if getattr(args, "video", None):
        if wanted is False:
            raise UsageError("--video writes the camera: drop --no-camera")
        wanted = True
    if wanted is None:
        wanted = default and cfg.camera is not None
    if not wanted:
        return None
    config = cfg.camera or CameraConfig()
    _check_camera(cfg.scene, cfg.joints, config.name)
    return config


def _check_camera(scene: str, joints: tuple[str, ...] | None, name: str) -> None:
    """The camera ``name`` exists in ``scene``, or a one-line error naming the flags that fix it."""
    from .errors import SceneError
    from .scene import load_scene

    try:
        load_scene(scene, joints).camera(name)
    except SceneError:
        model = load_scene(scene, joints).model
        import mujoco

        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(model.ncam)]
        found = ", ".join(repr(n) for n in names if n) or "no named camera"
        raise UsageError(f"scene {scene!r} has no camera named {name!r} (it has {found}): run with --no-camera, "
                         "or name one of its cameras in the [camera] table of a --config file "
                         "(name = \"...\")") from None


def realtime_of(args: argparse.Namespace, cfg: LaunchConfig, *, default: bool | None = None) -> bool:
    """``--realtime``/``--fast``; else realtime with a live view (it is watched), else ``default``,
    else the config's ``[arm] realtime``."""
    if args.realtime is not None:
        return bool(args.realtime)
    if getattr(args, "foxglove", False):
        return True
    return cfg.realtime if default is None else default


def configure_logging(args: argparse.Namespace) -> None:
    """``--log-level`` and ``--log-file``."""
    from .logs import configure

    try:
        configure(args.log_level, args.log_file)
    except OSError as exc:
        raise UsageError(f"--log-file {args.log_file}: cannot open it ({exc.strerror})") from None


def positive(name: str, value: float, what: str = "number of seconds") -> float:
    """A positive finite option value, or a one-line error naming the option."""
    if not (math.isfinite(value) and value > 0):
        raise UsageError(f"{name} must be a positive {what}, got {value!r}")
    return value
