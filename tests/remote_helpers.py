"""Helpers of the remote tests: free ports, a served arm with a client, subprocesses that clean up."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
from collections.abc import AsyncIterator, Iterator
from contextlib import asynccontextmanager, contextmanager
from typing import Any

import pytest

zenoh = pytest.importorskip("zenoh", reason="the remote tests need eclipse-zenoh (pip install -e '.[test]')")

from arm_async.remote import ServeError, connect, serve
from arm_async.testing import sim_arm


def free_port() -> int:
    """A TCP port nobody listens on now (the OS picks it)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def endpoint(proto: str = "tcp") -> str:
    return f"{proto}/127.0.0.1:{free_port()}"


@asynccontextmanager
async def served(*, camera: bool = False, realtime: bool = True, prefix: str = "simple_arm",
                 zenoh_config: Any = None, **open_kwargs: Any) -> AsyncIterator[Any]:
    """A monitored arm (realtime by default) served on a free port: yields (arm, server)."""
    async with sim_arm(camera=camera, realtime=realtime, **open_kwargs) as arm:
        for attempt in range(5):
            ep = endpoint()
            try:
                async with serve(arm, prefix=prefix, listen=ep, zenoh_config=zenoh_config) as server:
                    yield arm, server
                return
            except ServeError:
                if attempt == 4:
                    raise


@asynccontextmanager
async def remote(**kwargs: Any) -> AsyncIterator[Any]:
    """A ``RemoteArm`` on a freshly served arm; ``remote.served`` is the arm in the server."""
    async with served(**kwargs) as (arm, server), connect(server.endpoints[0], prefix=server.prefix) as client:
        client.served = arm  # type: ignore[attr-defined]
        client.server = server  # type: ignore[attr-defined]
        yield client


@contextmanager
def child(*args: str, env: dict[str, str] | None = None) -> Iterator[subprocess.Popen[str]]:
    """``python args...`` in its own process group; killed (with its children) at the end."""
    proc = subprocess.Popen([sys.executable, *args], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            start_new_session=True, env={**os.environ, **(env or {})})
    try:
        yield proc
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        for stream in (proc.stdin, proc.stdout, proc.stderr):
            if stream is not None:
                stream.close()
