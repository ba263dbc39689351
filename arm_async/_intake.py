"""What ``Arm.command`` and ``Arm.start_move`` do in the caller's task, before the stepping task.

The inputs are checked (``arm_async._inputs``, the same words as ``RemoteArm``'s); a target by
joint name is completed from the reference's current target; a command too far to reach within
the longest plan at the live ``max_velocity`` is refused; a goal's target is clamped into the safe
zone (or refused with ``clamp=False``), logged as the lesson's node logs it and queued with the
parameters live at the call. Nothing here waits but ``Intake.decided``, ``start_move``'s waiting half.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping

from trajectories import MAX_DURATION

from ._core import Core, GoalRequest
from ._inputs import goal_options, targets
from .errors import GoalRejected, InvalidCommand
from .events import GoalRequested
from .goals import GoalHandle

__all__ = ("Intake",)

log = logging.getLogger("arm_async.arm_mover")


class Intake:
    """The synchronous half of one ``Arm``'s commands and goals (see the module docstring)."""

    __slots__ = ("_core",)

    def __init__(self, core: Core) -> None:
        self._core = core

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The arm's joints, in order."""
        return self._core.scene.joints

    def _targets(self, values: tuple[object, ...], what: str, error: type[ValueError]) -> tuple[float, ...]:
        """Joint targets from N positional values, one sequence of N, or a mapping by name (the
        joints it does not name keep the reference's current target)."""
        checked = targets(values, self.joint_names, what, error)
        if isinstance(checked, tuple):
            return checked
        current = list(self._core.envelope.plan.target)
        for name, x in checked.items():
            current[self.joint_names.index(name)] = x
        return tuple(current)

    def command(self, target: tuple[float | Mapping[str, float], ...]) -> None:
        """Check the target of ``Arm.command`` and queue it (``InvalidCommand`` when it is bad)."""
        core = self._core
        core.check_open()
        q = self._targets(target, "command", InvalidCommand)
        reference = core.envelope.state.position
        limits = core.params.snapshot().limits
        for name, x, p, vmax in zip(self.joint_names, q, reference, limits.max_velocity, strict=True):
            least = abs(x - p) / vmax
            if least > 0.99 * MAX_DURATION:
                raise InvalidCommand(
                    f"command {name} = {x:g} rad is {abs(x - p):g} rad from the reference: at max_velocity "
                    f"{vmax:g} rad/s that takes {least:.4g} s, longer than the longest plan ({MAX_DURATION:g} s)"
                )
        core.requests.submit_command(q)

    def move(self, target: tuple[float | Mapping[str, float], ...], clamp: object, speed: object) -> GoalRequest:
        """``start_move``'s synchronous half: validate, clamp, snapshot the parameters and queue the
        goal (``GoalRejected`` when it is bad)."""
        core = self._core
        core.check_open()
        requested = self._targets(target, "start_move", GoalRejected)
        clamp, speed = goal_options(clamp, speed, GoalRejected)
        params = core.params.snapshot()
        goal_id = core.requests.next_goal_id()
        core.observers.notify_request(GoalRequested(goal_id, requested, clamp, speed, params, core.time))
        stamp = {"sim_time": core.time}
        if log.isEnabledFor(logging.INFO):  # (the lesson's line; formatted only when it is logged)
            listed = ", ".join(f"j{i + 1}:{x}" for i, x in enumerate(requested))
            log.info("GoToPositionRequest Received - %s", listed, extra=stamp)
        zone = params.zone
        goal, clamped = zone.clamp(requested)
        for j, was in enumerate(clamped):
            if not was:
                continue
            lo, hi = zone.lower[j], zone.upper[j]
            if not clamp:
                raise GoalRejected(
                    f"{self.joint_names[j]} target {requested[j]:g} rad is outside the safe zone "
                    f"[{lo:g}, {hi:g}] rad (clamp=False)"
                )
            log.warning("j%d is out of bounds, valid range (%g,%g), clamping to: %g", j + 1, lo, hi, goal[j],
                        extra=stamp)
        request = GoalRequest(goal_id, requested, goal, clamped, speed, params)
        core.requests.submit_goal(request)
        return request

    @staticmethod
    async def decided(request: GoalRequest) -> GoalHandle:
        """``start_move``'s waiting half: the handle once the stepping task accepted the goal (a
        cancellation meanwhile withdraws the goal, or cancels it once accepted)."""
        try:
            await request.decided.wait()
        except BaseException:
            request.withdrawn = True
            if request.handle is not None:  # accepted while this task was being cancelled
                request.handle.cancel()
            raise
        if request.error is not None:
            raise request.error
        assert request.handle is not None
        return request.handle
