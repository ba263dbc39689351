"""The ``arm-async`` tools of a served arm, as ROS has them.

``serve`` (rosrun the arm as a node), ``call safe_move Q...`` (rosservice call: a progress bar from the
feedback, then the result), ``echo joint_states|feedback|rgb_camera/image_raw`` (rostopic echo),
``param list|get|set`` (rosparam), ``list`` (every arm the endpoints reach), ``cancel`` (cancel goals),
``router`` (a Zenoh router that several servers join, so that clients reach them all at one
endpoint). Each client tool takes ``--connect ENDPOINT`` (default: a server on this machine,
tcp/127.0.0.1:7447; repeatable for ``list``), ``--prefix`` and ``--zenoh-config``.

``add_commands`` adds the subcommands to the CLI's parser and imports nothing else; ``run`` runs one.
Without eclipse-zenoh every one of them says which extra to install.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from contextlib import AbstractAsyncContextManager, nullcontext
from typing import Any

__all__ = ("COMMANDS", "DEFAULT_ENDPOINT", "add_commands", "run")

COMMANDS = ("serve", "router", "call", "echo", "param", "list", "cancel")
DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
TOPICS = ("joint_states", "feedback", "rgb_camera/image_raw")


def _client_options(p: argparse.ArgumentParser, log_options: Callable[[argparse.ArgumentParser], None], *,
                    many: bool = False) -> None:
    if many:
        p.add_argument("--connect", action="append", metavar="ENDPOINT",
                       help=f"a server or a Zenoh router to ask (repeatable; default {DEFAULT_ENDPOINT})")
        p.add_argument("--prefix", help="only the arms whose prefix is this one or starts with it followed by / "
                       "(default: every arm)")
    else:
        p.add_argument("--connect", default=DEFAULT_ENDPOINT, metavar="ENDPOINT",
                       help=f"where the server (or a Zenoh router) listens (default {DEFAULT_ENDPOINT})")
        p.add_argument("--prefix", default="simple_arm",
                       help="the prefix the arm is served under (default simple_arm)")
    p.add_argument("--zenoh-config", metavar="FILE", help="Zenoh configuration (JSON5): TLS root certificate, "
                   "user and password")
    log_options(p)


def add_commands(
    sub: Any,
    arm_options: Callable[..., None],
    log_options: Callable[[argparse.ArgumentParser], None],
    view_options: Callable[[argparse.ArgumentParser], None] | None = None,
) -> None:
    """Add ``serve``, ``router`` and the client tools to the CLI's subparsers (``arm_options`` adds the
    options of every command that opens an arm, ``log_options`` --log-level and --log-file,
    ``view_options`` the live view, recording and video options of ``serve``)."""
    serve = sub.add_parser("serve", help="serve an arm over Zenoh for other processes and machines",
                           description="Open the arm of the launch config and serve it over Zenoh until "
                           "interrupted (Ctrl-C or SIGTERM). Realtime by default: remote clients live in wall "
                           "time. Loopback only unless --listen names another interface. The config's "
                           "[nodes] do not run: clients drive the arm.")
    arm_options(serve, camera="on, as the config's [camera] table says",
                realtime="on: remote clients live in wall time")
    serve.add_argument("--prefix", default="simple_arm", help="prefix of every key expression (default simple_arm)")
    serve.add_argument("--listen", action="append", metavar="ENDPOINT",
                       help=f"endpoint to listen on (default {DEFAULT_ENDPOINT}, none with --connect; "
                       "repeatable); another interface than loopback gets a warning: configure TLS and a "
                       "password with --zenoh-config")
    serve.add_argument("--connect", action="append", metavar="ENDPOINT",
                       help="a Zenoh router to join (repeatable; arm-async router): clients reach the arm "
                       "through it")
    serve.add_argument("--zenoh-config", metavar="FILE", help="Zenoh configuration (JSON5): TLS certificates, "
                       "transport/auth/usrpwd")
    if view_options is not None:
        view_options(serve)

    router = sub.add_parser("router", help="a Zenoh router: several served arms reached through one endpoint",
                            description="Run a Zenoh router (eclipse-zenoh's own, in router mode; no zenohd "
                            "needed) until interrupted. Servers join it with `serve --connect ENDPOINT`, clients "
                            "reach every arm through it with `--connect ENDPOINT`. Loopback only unless --listen "
                            "names another interface.")
    router.add_argument("--listen", action="append", metavar="ENDPOINT",
                        help=f"endpoint to listen on (default {DEFAULT_ENDPOINT}; repeatable); another interface "
                        "than loopback gets a warning: configure TLS and a password with --zenoh-config")
    router.add_argument("--zenoh-config", metavar="FILE", help="Zenoh configuration (JSON5): TLS certificates, "
                        "transport/auth/usrpwd")
    log_options(router)

    call = sub.add_parser("call", help="call the safe_move action of a served arm (rosservice call)",
                          description="Send one safe_move goal, show its progress from the feedback, print the "
                          "result. Ctrl-C cancels the goal (the arm brakes).")
    call.add_argument("action", choices=("safe_move",), help="the action (safe_move)")
    call.add_argument("target", type=float, nargs="+", metavar="Q", help="target of each joint, in order [rad]")
    call.add_argument("--speed", type=float, default=1.0, help="fraction (0, 1] of the limits (default 1)")
    call.add_argument("--no-clamp", action="store_true", help="reject an out-of-zone target instead of clamping")
    call.add_argument("--no-progress", action="store_true",
                      help="print no progress bar (there is none either when stdout is not a terminal)")
    _client_options(call, log_options)

    echo = sub.add_parser("echo", help="print a served arm's topic (rostopic echo)",
                          description="Print each message of a topic; camera frames as a one-line summary.")
    echo.add_argument("topic", choices=TOPICS, help="the topic")
    echo.add_argument("--once", action="store_true", help="print one message and exit")
    _client_options(echo, log_options)

    param = sub.add_parser("param", help="list, get or set a served arm's parameters (rosparam)",
                           description="rosparam for a served arm: list, get NAME, set NAME VALUE [VALUE ...] "
                           "(one value, or one per joint for max_velocity, max_acceleration, max_jerk).")
    param.add_argument("verb", choices=("list", "get", "set"))
    param.add_argument("name", nargs="?", help="the parameter (get, set)")
    param.add_argument("value", nargs="*", type=float, help="the value(s) (set)")
    _client_options(param, log_options)

    listing = sub.add_parser("list", help="what a server offers: its arms, joints, topics, action, parameters",
                             description="List every arm served at the endpoints (servers, or Zenoh routers "
                             "they joined), and for each its joints, camera, key expressions with their ROS 2 "
                             "types, and connected clients.")
    _client_options(listing, log_options, many=True)

    cancel = sub.add_parser("cancel", help="cancel the goals running on a served arm",
                            description="Cancel every running goal (or one, with --goal); the arm brakes.")
    cancel.add_argument("--goal", metavar="ID", help="the goal id (32 hex digits) to cancel; default every goal")
    _client_options(cancel, log_options)


def run(args: argparse.Namespace, *, print_result: Callable[[Any, Sequence[str]], None],
        views: Callable[[argparse.Namespace, Any], AbstractAsyncContextManager[None]] | None = None) -> int:
    """Run the subcommand ``args.command`` (one of ``COMMANDS``); returns the exit code."""
    from .._cli_args import launch_config
    from .errors import require_zenoh

    require_zenoh()  # MissingExtra (an ArmError): the CLI prints it on one line
    _check_options(args)
    import anyio

    if args.command == "serve":
        return anyio.run(_serve, args, launch_config(args), views)
    if args.command == "router":
        return anyio.run(_router, args)
    runner = {"call": _call, "echo": _echo, "param": _param, "list": _list, "cancel": _cancel}[args.command]
    return anyio.run(runner, args, print_result)


def _check_options(args: argparse.Namespace) -> None:
    """The endpoints and the Zenoh configuration file the options name, before any session opens."""
    from pathlib import Path

    from .._cli_args import UsageError
    from ._zenoh import endpoint_problem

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


def _warn_exposed(command: str, listen: Sequence[str]) -> None:
    from ._zenoh import is_loopback_endpoint

    for ep in listen:
        if not is_loopback_endpoint(ep):
            print(f"arm-async {command}: warning: listening on {ep}: beyond this machine, anyone who reaches this "
                  "port can drive the arm; configure TLS and a password with --zenoh-config", file=sys.stderr)


async def _until_signal(command: str, what: str) -> None:
    """Wait for Ctrl-C (SIGINT) or SIGTERM; say so on stderr."""
    import signal

    import anyio

    with anyio.open_signal_receiver(signal.SIGINT, signal.SIGTERM) as signals:
        async for signum in signals:
            print(f"arm-async {command}: {signal.Signals(signum).name}: stopping ({what})", file=sys.stderr,
                  flush=True)
            return


async def _serve(
    args: argparse.Namespace, cfg: Any,
    views: Callable[[argparse.Namespace, Any], AbstractAsyncContextManager[None]] | None = None,
) -> int:
    import warnings

    from .._cli_args import camera_of, realtime_of
    from ..arm import open_arm
    from ._zenoh import InsecureListenWarning
    from .server import serve

    listen = args.listen or ([] if args.connect else [DEFAULT_ENDPOINT])
    camera = camera_of(args, cfg, default=True)
    realtime = realtime_of(args, cfg, default=True)
    _warn_exposed("serve", listen)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InsecureListenWarning)  # said above, on one line
        async with (
            open_arm(cfg.scene, joints=cfg.joints, realtime=realtime, camera=camera or False,
                     params=cfg.params, start=cfg.start, keep_out=cfg.keep_out) as arm,  # rule 8
            serve(arm, prefix=args.prefix, listen=listen, connect=args.connect or (),
                  zenoh_config=args.zenoh_config) as server,
            views(args, arm) if views is not None else nullcontext(),
        ):
            joints = ", ".join(arm.joint_names)
            cam = "off" if camera is None else f"{camera.width}x{camera.height} @ {camera.rate:g} Hz"
            where = [f"on {', '.join(listen)}"] if listen else []
            if args.connect:
                where.append(f"through the router at {', '.join(args.connect)}")
            print(f"serving {server.prefix} ({cfg.scene}: {joints}; camera {cam}; "
                  f"{'realtime' if realtime else 'fast'}) {' and '.join(where)}", flush=True)
            await _until_signal("serve", "goals canceled, the arm brakes")
    return 0


async def _router(args: argparse.Namespace, print_result: Any = None) -> int:
    """``arm-async router``: eclipse-zenoh's own router, in this process, until interrupted."""
    import warnings

    from .._cli_args import UsageError
    from ._zenoh import InsecureListenWarning, open_router

    listen = args.listen or [DEFAULT_ENDPOINT]
    _warn_exposed("router", listen)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InsecureListenWarning)
        router = open_router(listen, args.zenoh_config, lambda why: UsageError(
            f"cannot listen on {', '.join(listen)}: {why} (is another router or arm-async serve running there? "
            "pick another endpoint with --listen)"))
    from ._zenoh import close_session

    try:
        print(f"Zenoh router listening on {', '.join(listen)}; servers join it with arm-async serve --connect "
              f"{listen[0]}", flush=True)
        await _until_signal("router", "the arms served through it are no longer reachable through it")
    finally:
        close_session(router)
    return 0


def _connect(args: argparse.Namespace) -> Any:
    from .client import connect

    return connect(args.connect, prefix=args.prefix, zenoh_config=args.zenoh_config)


def _bar(fraction: float, width: int = 30) -> str:
    filled = round(max(0.0, min(fraction, 1.0)) * width)
    return "[" + "#" * filled + " " * (width - filled) + "]"


async def _call(args: argparse.Namespace, print_result: Callable[[Any, Sequence[str]], None]) -> int:
    """Send the goal, show its progress (on a terminal), print the result. Ctrl-C (or SIGTERM)
    cancels the goal: the arm brakes, and the result says where it stopped."""
    import signal

    import anyio

    handle: Any = None
    interrupted = ""
    with anyio.open_signal_receiver(signal.SIGINT, signal.SIGTERM) as signals:
        async with _connect(args) as arm, anyio.create_task_group() as tg:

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


def _numbers(values: Sequence[float], fmt: str = ".6g") -> str:
    return "[" + ", ".join(format(v, fmt) for v in values) + "]"


async def _echo(args: argparse.Namespace, print_result: Any) -> int:
    async with _connect(args) as arm:
        if args.topic == "joint_states":
            async with arm.joint_states(queue_size=100) as states:
                async for s in states:
                    print(f"stamp: {s.stamp:.3f}\nname: [{', '.join(s.name)}]\nposition: {_numbers(s.position)}\n"
                          f"velocity: {_numbers(s.velocity)}\neffort: {_numbers(s.effort)}\n---", flush=True)
                    if args.once:
                        break
        elif args.topic == "feedback":
            async with arm.action_feedback(queue_size=100) as feedback:
                async for goal_id, fb in feedback:
                    print(f"goal_id: {goal_id}\nstamp: {fb.stamp:.3f}\nstatus: {fb.status.name}\n"
                          f"progress: {fb.progress:.4f}\ntime_remaining: {fb.time_remaining:.3f}\n"
                          f"tracking_error: {fb.tracking_error:.6f}\nposition: {_numbers(fb.position)}\n"
                          f"desired: {_numbers(fb.desired)}\n---", flush=True)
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


def _show(value: Any) -> str:
    return f"{value:.6g}" if isinstance(value, float) else _numbers(value)


async def _param(args: argparse.Namespace, print_result: Any) -> int:
    from ..errors import ParameterError

    if args.verb == "list" and (args.name or args.value):
        extra = " ".join([args.name or "", *(f"{v:g}" for v in args.value)]).strip()
        raise ParameterError(f"param list takes no argument, got {extra!r} (`arm-async param get NAME` reads one)")
    async with _connect(args) as arm:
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


def _matches(prefix: str, wanted: str | None) -> bool:
    """``--prefix`` of ``list``: the prefix itself, or one under it (``lab`` matches ``lab/arm1``)."""
    if not wanted:
        return True
    wanted = wanted.strip("/")
    return prefix == wanted or prefix.startswith(wanted + "/")


async def _list(args: argparse.Namespace, print_result: Any) -> int:
    """Every arm served at the endpoints: one client session per endpoint (a server, or a router
    that servers joined); an arm reached through several is listed once."""
    import anyio

    from . import _zenoh
    from .errors import ConnectionLost

    endpoints = args.connect or [DEFAULT_ENDPOINT]
    found: dict[str, list[str]] = {}  # prefix -> the endpoints it was reached through
    sessions: list[tuple[str, Any]] = []
    try:
        for ep in endpoints:

            def unreachable(why: str, ep: str = ep) -> ConnectionLost:
                return ConnectionLost(f"cannot reach {ep}: {why} (is `arm-async serve` or `arm-async router` "
                                      "running there?)")

            conf = _zenoh.session_config("client", connect=[ep], user=args.zenoh_config)
            try:
                sessions.append((ep, await _zenoh.aopen_session(conf, unreachable)))
            except ConnectionLost as exc:
                if len(endpoints) == 1:
                    raise
                print(f"arm-async list: {exc}; listing the others", file=sys.stderr, flush=True)
        if not sessions:
            raise ConnectionLost(f"cannot reach any of {', '.join(endpoints)}")
        bridge = _zenoh.LoopHandoff()
        queries = [(ep, session, _zenoh.get_liveliness(session, bridge, "**/_alive/server"))
                   for ep, session in sessions]
        for ep, _, tokens in queries:
            await tokens.done.wait()
            for key in tokens.keys:
                prefix = key.rsplit("/_alive/server", 1)[0]
                if _matches(prefix, args.prefix):
                    found.setdefault(prefix, []).append(ep)
        where = ", ".join(endpoints) + (f" under {args.prefix}" if args.prefix else "")
        if not found:
            print(f"no arm is served at {where}")
            return 1
        print(f"arms served at {where}:")
        by_endpoint = dict(sessions)
        for prefix in sorted(found):
            session = by_endpoint[found[prefix][0]]
            with anyio.fail_after(10):
                await _describe(session, bridge, prefix, found[prefix] if len(endpoints) > 1 else [])
    finally:
        for _, session in sessions:
            await _zenoh.aclose_session(session)
    return 0


async def _describe(session: Any, bridge: Any, prefix: str, through: Sequence[str]) -> None:
    """Print what the arm served under ``prefix`` offers (its info queryable)."""
    from . import _zenoh, wire

    keys = wire.Keys(prefix)
    pending = _zenoh.get(session, bridge, keys.info, wire.dump({}), 5.0)
    clients = _zenoh.get_liveliness(session, bridge, keys.client_tokens)
    await pending.done.wait()
    await clients.done.wait()
    via = f" (at {', '.join(through)})" if through else ""
    if not pending.replies or not pending.replies[0][0]:
        print(f"  {prefix}{via}: no reply to {keys.info}")
        return
    info = wire.decode_info(pending.replies[0][1])
    cam = info.camera
    camera = "off" if cam is None else f"{cam['width']}x{cam['height']} rgb8 @ {cam['rate']:g} Hz"
    print(f"  {prefix}{via}: {info.scene}, joints {', '.join(info.joints)}; camera {camera}; "
          f"{'realtime' if info.realtime else 'fast'}; arm_async {info.version}, wire v{info.wire}; "
          f"{len(clients.keys)} client(s) connected")
    for name, key in info.keys.items():
        ros = wire.ROS_TYPES.get(name, "")
        print(f"    {key:<48} {ros}")
    print(f"    parameters: {', '.join(info.specs)}")


async def _cancel(args: argparse.Namespace, print_result: Any) -> int:
    from . import wire

    async with _connect(args) as arm:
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
