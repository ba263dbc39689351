"""``list``: every arm served at the endpoints (servers, or Zenoh routers they joined), and for each
its joints, camera, key expressions with their ROS 2 types, and connected clients.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

from ._parsers import DEFAULT_ENDPOINT

__all__ = ("run_list",)


def _matches(prefix: str, wanted: str | None) -> bool:
    """``--prefix`` of ``list``: the prefix itself, or one under it (``lab`` matches ``lab/arm1``)."""
    if not wanted:
        return True
    wanted = wanted.strip("/")
    return prefix == wanted or prefix.startswith(wanted + "/")


async def run_list(args: argparse.Namespace, print_result: Any) -> int:
    """Every arm served at the endpoints: one client session per endpoint (a server, or a router
    that servers joined); an arm reached through several is listed once."""
    import anyio

    from .. import _zenoh
    from ..errors import ConnectionLost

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
    from .. import _zenoh, wire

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
