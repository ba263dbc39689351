"""arm_async's test harness: deterministic simulated arms, a safety monitor, and helpers.

Fast mode (``realtime=False``) is deterministic, so tests of robot behaviour run in milliseconds
of wall time and give exact, repeatable results. The pytest plugin (registered automatically
when arm_async is installed) provides the fixtures ``arm`` and ``arm_factory``. The safety monitor
and the arm are imported on first use, so loading the plugin imports neither MuJoCo nor arm_async's
core.
"""

from __future__ import annotations

from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..arm import Arm
    from ..messages import JointState
    from .monitor import SafetyMonitor, SafetyViolation

__all__ = ("ConditionTimeout", "SafetyMonitor", "SafetyViolation", "run_for", "sim_arm", "wait_for")


class ConditionTimeout(AssertionError):
    """A condition did not hold within its sim-time bound."""


@asynccontextmanager
async def sim_arm(*, monitor: bool = True, camera: bool = False, **kwargs: Any) -> AsyncIterator[Arm]:
    """A fast, deterministic arm for a test, with a ``SafetyMonitor`` attached (``arm.monitor``).

    Keyword arguments go to ``open_arm`` (scene, params, start, camera, realtime).
    """
    from ..arm import open_arm
    from .monitor import SafetyMonitor

    async with open_arm(camera=camera, **kwargs) as arm:
        arm.monitor = SafetyMonitor.attach(arm) if monitor else None  # type: ignore[attr-defined]
        yield arm


async def run_for(arm: Arm, seconds: float) -> None:
    """Let ``seconds`` [s] of sim time pass."""
    await arm.sleep(seconds)


async def wait_for(
    arm: Arm, condition: Callable[[JointState], bool], *, within: float, what: str = "condition"
) -> JointState:
    """Wait until ``condition(joint_state)`` holds, for at most ``within`` sim seconds.

    Checks each joint state (50 Hz). Raises ``ConditionTimeout`` naming ``what``, the bound and the
    last joint state when it does not hold in time.
    """
    deadline = arm.time + within
    if condition(arm.joint_state):
        return arm.joint_state
    async with arm.joint_states(queue_size=1) as states:
        async for state in states:
            if condition(state):
                return state
            if state.stamp >= deadline:
                raise ConditionTimeout(
                    f"{what} did not hold within {within:g} s of sim time "
                    f"(last joint state at t={state.stamp:.3f} s: position={state.position})"
                )
    raise ConditionTimeout(f"{what}: the arm closed before it held")


def __getattr__(name: str) -> Any:
    if name in ("SafetyMonitor", "SafetyViolation"):
        from . import monitor

        value = getattr(monitor, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
