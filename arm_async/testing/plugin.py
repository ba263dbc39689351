"""pytest plugin (entry point ``pytest11``): fixtures for testing code that drives an arm.

* ``arm``: a fresh, fast, deterministic simulated arm (camera off) with a ``SafetyMonitor``.
* ``arm_factory``: ``async with arm_factory(scene=..., params=..., start=...) as arm`` for others.

Both are pytest-asyncio fixtures; use them from ``@pytest.mark.asyncio`` tests (strict mode).
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator, Callable
from contextlib import AbstractAsyncContextManager
from typing import Any

import pytest_asyncio

from ..arm import Arm
from . import sim_arm


async def _hold_arm(ready: asyncio.Future[Arm], stop: asyncio.Event) -> None:
    async with sim_arm() as a:
        ready.set_result(a)
        await stop.wait()


@pytest_asyncio.fixture
async def arm() -> AsyncIterator[Arm]:
    """A fast simulated simple_arm at home, camera off, safety monitor on.

    pytest-asyncio sets a fixture up and tears it down in different tasks, and a task group must be
    left in the task that entered it, so the arm lives in a task of its own for the whole test (its
    physics starts with the fixture, so a few batches may have run, deterministically, before the
    test body). A failure of the stepping task (e.g. a SafetyViolation) makes the test's next arm
    call raise ``ArmClosed`` naming it, and is raised again at teardown.
    """
    loop = asyncio.get_running_loop()
    ready: asyncio.Future[Arm] = loop.create_future()
    stop = asyncio.Event()
    holder = asyncio.create_task(_hold_arm(ready, stop))
    done, _ = await asyncio.wait({holder, ready}, return_when=asyncio.FIRST_COMPLETED)
    if holder in done:
        holder.result()  # raised while opening the arm
    try:
        yield ready.result()
    finally:
        stop.set()
        await holder


@pytest_asyncio.fixture
async def arm_factory() -> Callable[..., AbstractAsyncContextManager[Arm]]:
    """``arm_factory(**open_arm_kwargs)``: an async context manager giving a monitored arm."""

    def factory(**kwargs: Any) -> AbstractAsyncContextManager[Arm]:
        return sim_arm(**kwargs)

    return factory
