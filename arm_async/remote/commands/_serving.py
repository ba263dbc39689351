"""``serve`` (an arm served until interrupted) and ``router`` (a Zenoh router that several servers
join, so that clients reach them all at one endpoint): both warn on stderr when they listen beyond
loopback, and stop on Ctrl-C (SIGINT) or SIGTERM.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from contextlib import AbstractAsyncContextManager, nullcontext
from typing import Any

from ._parsers import DEFAULT_ENDPOINT

__all__ = ("run_router", "run_serve")


def _warn_exposed(command: str, listen: Sequence[str]) -> None:
    from .._zenoh import is_loopback_endpoint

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


async def run_serve(
    args: argparse.Namespace, cfg: Any,
    views: Callable[[argparse.Namespace, Any], AbstractAsyncContextManager[None]] | None = None,
) -> int:
    """``arm-async serve``: open the config's arm and serve it (with its views) until interrupted."""
    import warnings

    from ..._cli_args import camera_of, realtime_of
    from ...arm import open_arm
    from .._zenoh import InsecureListenWarning
    from ..server import serve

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


async def run_router(args: argparse.Namespace, print_result: Any = None) -> int:
    """``arm-async router``: eclipse-zenoh's own router, in this process, until interrupted; its
    session opened and closed off the event loop's thread."""
    from ..._cli_args import UsageError
    from .._zenoh import aclose_session, aopen_session, session_config

    listen = args.listen or [DEFAULT_ENDPOINT]
    _warn_exposed("router", listen)  # (the command's own warning: the library's is not repeated)
    conf = session_config("router", listen=listen, user=args.zenoh_config)
    router = await aopen_session(conf, lambda why: UsageError(
        f"cannot listen on {', '.join(listen)}: {why} (is another router or arm-async serve running there? "
        "pick another endpoint with --listen)"))
    try:
        print(f"Zenoh router listening on {', '.join(listen)}; servers join it with arm-async serve --connect "
              f"{listen[0]}", flush=True)
        await _until_signal("router", "the arms served through it are no longer reachable through it")
    finally:
        await aclose_session(router)  # (off the loop's thread, bounded: CLOSE_WAIT)
    return 0
