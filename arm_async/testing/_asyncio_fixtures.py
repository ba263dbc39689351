"""The pytest-asyncio variant of the ``arm`` fixture.

Imported, and registered as a plugin, by ``arm_async.testing.plugin`` only when pytest-asyncio is
active: this module is the only one of arm_async that imports pytest_asyncio.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from typing import TYPE_CHECKING, Any

import pytest_asyncio

from . import sim_arm

if TYPE_CHECKING:
    from ..arm import Arm


async def _hold_arm(ready: asyncio.Future[Arm], stop: asyncio.Event) -> None:
    async with sim_arm() as a:
        ready.set_result(a)
        await stop.wait()


@pytest_asyncio.fixture
async def _arm_async_asyncio_arm() -> AsyncIterator[Arm]:
    """``arm`` for pytest-asyncio tests.

    pytest-asyncio sets a fixture up and tears it down in different tasks, and a task group must be
    left in the task that entered it, so the arm lives in a task of its own for the whole test (its
    physics starts with the fixture, so a few batches may have run, deterministically, before the
    test body).
    """
    loop = asyncio.get_running_loop()
    ready: asyncio.Future[Arm] = loop.create_future()
    stop = asyncio.Event()
    holder = asyncio.create_task(_hold_arm(ready, stop))
    either: set[asyncio.Future[Any]] = {holder, ready}  # a Task[None] and a Future[Arm]
    done, _ = await asyncio.wait(either, return_when=asyncio.FIRST_COMPLETED)
    if holder in done:
        holder.result()  # raised while opening the arm
    try:
        yield ready.result()
    finally:
        stop.set()
        await holder
