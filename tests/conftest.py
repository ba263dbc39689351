"""Shared test settings: hypothesis profiles sized for a shared 2-core machine."""

from __future__ import annotations

import os

# Test files import mujoco themselves, and mujoco picks its OpenGL backend when first imported:
# select headless rendering as arm_async does before it imports mujoco.
os.environ.setdefault("MUJOCO_GL", "egl")

from hypothesis import HealthCheck, settings

settings.register_profile(
    "default", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "soak", max_examples=2000, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))


import pytest


@pytest.fixture(params=["asyncio", "trio"])
def anyio_backend(request: pytest.FixtureRequest) -> str:
    """Every ``@pytest.mark.anyio`` test runs on both anyio backends."""
    return request.param


@pytest.fixture(autouse=True)
def _restore_arm_async_logging():
    """The CLI's in-process runs install console handlers; give every test a clean logger."""
    import logging

    logger = logging.getLogger("arm_async")
    handlers, propagate, level = list(logger.handlers), logger.propagate, logger.level
    yield
    for handler in list(logger.handlers):
        if handler not in handlers:
            logger.removeHandler(handler)
            handler.close()
    logger.propagate, logger.level = propagate, level


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Soak runs (``-m soak``) take as long as they take: no per-test wall-clock bound for them
    (every other test fails after ``timeout`` seconds, pyproject.toml)."""
    for item in items:
        if item.get_closest_marker("soak") is not None and item.get_closest_marker("timeout") is None:
            item.add_marker(pytest.mark.timeout(0))
