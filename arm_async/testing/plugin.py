"""pytest plugin (entry point ``pytest11``): fixtures for testing code that drives an arm.

* ``arm``: a fresh, fast, deterministic simulated arm (camera off) with a ``SafetyMonitor``.
* ``arm_factory``: ``async with arm_factory(scene=..., params=..., start=...) as arm`` for others.

Both are pytest-asyncio fixtures; use them from ``@pytest.mark.asyncio`` tests (strict mode).
"""

from __future__ import annotations

from collections.abc import AsyncIterator, Callable
from contextlib import AbstractAsyncContextManager
from typing import Any

import pytest_asyncio

from ..arm import Arm
from . import sim_arm


@pytest_asyncio.fixture
async def arm() -> AsyncIterator[Arm]:
    """A fast simulated simple_arm at home, camera off, safety monitor on."""
    async with sim_arm() as a:
        yield a


@pytest_asyncio.fixture
async def arm_factory() -> Callable[..., AbstractAsyncContextManager[Arm]]:
    """``arm_factory(**open_arm_kwargs)``: an async context manager giving a monitored arm."""

    def factory(**kwargs: Any) -> AbstractAsyncContextManager[Arm]:
        return sim_arm(**kwargs)

    return factory
