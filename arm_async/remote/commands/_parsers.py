"""The parsers of the remote tools (``add_commands``: argparse only, no Zenoh, no MuJoCo), the
options every client tool shares (``--connect``, ``--prefix``, ``--zenoh-config``) and the client
they name (``connect_to``).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

__all__ = ("COMMANDS", "DEFAULT_ENDPOINT", "TOPICS", "add_commands", "client_options", "connect_to")

COMMANDS = ("serve", "router", "call", "echo", "param", "list", "cancel")
DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
TOPICS = ("joint_states", "feedback", "rgb_camera/image_raw")


def client_options(p: argparse.ArgumentParser, log_options: Callable[[argparse.ArgumentParser], None], *,
                   many: bool = False) -> None:
    """Add ``--connect`` (repeatable when ``many``), ``--prefix``, ``--zenoh-config``, the log options."""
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
    client_options(call, log_options)

    echo = sub.add_parser("echo", help="print a served arm's topic (rostopic echo)",
                          description="Print each message of a topic; camera frames as a one-line summary.")
    echo.add_argument("topic", choices=TOPICS, help="the topic")
    echo.add_argument("--once", action="store_true", help="print one message and exit")
    client_options(echo, log_options)

    param = sub.add_parser("param", help="list, get or set a served arm's parameters (rosparam)",
                           description="rosparam for a served arm: list, get NAME, set NAME VALUE [VALUE ...] "
                           "(one value, or one per joint for max_velocity, max_acceleration, max_jerk).")
    param.add_argument("verb", choices=("list", "get", "set"))
    param.add_argument("name", nargs="?", help="the parameter (get, set)")
    param.add_argument("value", nargs="*", type=float, help="the value(s) (set)")
    client_options(param, log_options)

    listing = sub.add_parser("list", help="what a server offers: its arms, joints, topics, action, parameters",
                             description="List every arm served at the endpoints (servers, or Zenoh routers "
                             "they joined), and for each its joints, camera, key expressions with their ROS 2 "
                             "types, and connected clients.")
    client_options(listing, log_options, many=True)

    cancel = sub.add_parser("cancel", help="cancel the goals running on a served arm",
                            description="Cancel every running goal (or one, with --goal); the arm brakes.")
    cancel.add_argument("--goal", metavar="ID", help="the goal id (32 hex digits) to cancel; default every goal")
    client_options(cancel, log_options)


def connect_to(args: argparse.Namespace) -> Any:
    """The ``RemoteArm`` (to enter) that the client options of ``args`` name."""
    from ..client import connect

    return connect(args.connect, prefix=args.prefix, zenoh_config=args.zenoh_config)
