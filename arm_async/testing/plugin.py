"""pytest plugin (entry point ``pytest11``): fixtures for testing code that drives an arm.

* ``arm``: a fresh, fast, deterministic simulated arm (camera off) with a ``SafetyMonitor``.
* ``arm_factory``: ``async with arm_factory(scene=..., params=..., start=...) as arm`` for others.

Use them from ``@pytest.mark.anyio`` tests (anyio's own plugin, on asyncio or trio) or from
``@pytest.mark.asyncio`` tests (pytest-asyncio). pytest loads this module in every session on a
machine where arm_async is installed, so it imports nothing but pytest: no MuJoCo, no arm_async
core, no pytest-asyncio, and it leaves ``MUJOCO_GL`` alone. The arm itself is imported when a test
first asks for one, and the pytest-asyncio variant of ``arm`` is registered at configure time only
when pytest-asyncio is active.
"""

from __future__ import annotations

from collections.abc import AsyncIterator, Callable
from contextlib import AbstractAsyncContextManager
from typing import TYPE_CHECKING, Any

import pytest

if TYPE_CHECKING:
    from ..arm import Arm

#: The backend-specific fixtures behind ``arm``.
ANYIO_ARM = "_arm_async_anyio_arm"
ASYNCIO_ARM = "_arm_async_asyncio_arm"


def pytest_configure(config: pytest.Config) -> None:
    if config.pluginmanager.has_plugin("asyncio"):  # pytest-asyncio is installed and not disabled
        from . import _asyncio_fixtures

        config.pluginmanager.register(_asyncio_fixtures, "arm_async.testing._asyncio_fixtures")


@pytest.fixture
def arm(request: pytest.FixtureRequest) -> Arm:
    """A fast simulated simple_arm at home, camera off, safety monitor on (``arm.monitor``).

    A failure of the stepping task (e.g. a ``SafetyViolation``) makes the test's next arm call
    raise ``ArmClosed`` naming it, and is raised again at teardown.
    """
    if "anyio_backend" in request.fixturenames:  # an anyio test: anyio runs the async fixture
        anyio_arm: Arm = request.getfixturevalue(ANYIO_ARM)
        return anyio_arm
    if request.node.get_closest_marker("asyncio") is not None:
        if not request.config.pluginmanager.has_plugin("asyncio"):
            pytest.fail("the arm fixture: @pytest.mark.asyncio needs pytest-asyncio, which is not active",
                        pytrace=False)
        asyncio_arm: Arm = request.getfixturevalue(ASYNCIO_ARM)
        return asyncio_arm
    pytest.fail("the arm fixture needs an async test marked @pytest.mark.anyio (anyio's plugin) or "
                "@pytest.mark.asyncio (pytest-asyncio)", pytrace=False)


@pytest.fixture
def arm_factory() -> Callable[..., AbstractAsyncContextManager[Arm]]:
    """``arm_factory(**open_arm_kwargs)``: an async context manager giving a monitored arm.

    A plain function: the arm opens and closes in the test's own task, on whatever event loop runs
    the test.
    """

    def factory(**kwargs: Any) -> AbstractAsyncContextManager[Arm]:
        from . import sim_arm

        return sim_arm(**kwargs)

    return factory


@pytest.fixture
async def _arm_async_anyio_arm() -> AsyncIterator[Arm]:
    """``arm`` for anyio tests: anyio's plugin sets up and tears down in the same task."""
    from . import sim_arm

    async with sim_arm() as a:
        yield a
