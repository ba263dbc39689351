"""The lesson's nodes as plain coroutines: start them in your own task group, beside your code.

``simple_mover`` streams a sine to both joints; ``look_away`` watches the camera and, when the arm
is still and the image is uniform (the sky), moves the arm to look at something nicer.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence

import anyio

from .arm import Arm
from .errors import ArmError, MoveError, RenderError
from .goals import MoveResult
from .messages import JointState

__all__ = ("STILL_THRESHOLD", "STILL_VELOCITY", "look_away", "simple_mover")

#: The lesson's ``coord_equal`` tolerance: a joint that moved more than this since the last joint
#: state taken while moving is moving [rad].
STILL_THRESHOLD = 0.0005
#: A joint measured faster than this is moving [rad/s]. The lesson had no such rule; without it a
#: jerk-limited start looks still for its first ~70 ms (it moves less than ``STILL_THRESHOLD``).
STILL_VELOCITY = 1e-3


async def simple_mover(
    arm: Arm, *, rate: float = 10.0, frequency: float = 0.1, amplitude: float = math.pi / 2
) -> None:
    """Command ``home + sin(2π·frequency·t)·amplitude`` [rad] to every joint at ``rate`` [Hz] of
    sim time (on simple_arm, whose home is 0, exactly the lesson's sine on both joints).

    ``t`` counts from the call. Runs until cancelled (the lesson's ``while not rospy.is_shutdown()``).
    """
    for name, value in (("rate", rate), ("frequency", frequency), ("amplitude", amplitude)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ValueError(f"simple_mover {name} must be a finite number, got {value!r}")
    if rate <= 0:
        raise ValueError(f"simple_mover rate must be > 0 Hz, got {rate!r}")
    log = logging.getLogger("arm_async.simple_mover")
    home = arm.home
    start = arm.time
    k = 0
    while True:
        elapsed = arm.time - start
        offset = math.sin(2 * math.pi * frequency * elapsed) * amplitude
        arm.command(*(h + offset for h in home))
        log.debug("command home%+.4f rad on every joint", offset, extra={"sim_time": arm.time})
        k += 1
        await arm.wait_until(start + k / rate)


def _moved(state: JointState, last_moving: JointState) -> bool:
    """Whether the arm moves: a joint moved more than ``STILL_THRESHOLD`` since ``last_moving``
    (the lesson's rule), or is measured faster than ``STILL_VELOCITY``."""
    return any(abs(x - y) > STILL_THRESHOLD for x, y in zip(state.position, last_moving.position, strict=True)) or any(
        abs(v) > STILL_VELOCITY for v in state.velocity
    )


async def look_away(
    arm: Arm,
    *,
    target: Sequence[float] | None = None,
    tolerance: int = 0,
    max_moves: int | None = None,
    on_result: Callable[[MoveResult], object] | None = None,
) -> list[MoveResult]:
    """Look away from a uniform image (the sky) by calling ``safe_move(*target)``.

    A node of the lesson's: it watches the camera (``RenderError`` on an arm without one) and its
    default target is the lesson's (1.57, 1.57), so on another arm give ``target`` (one value per
    joint).

    Waits first for a joint state and a frame (the lesson's ``wait_for_message`` start-up fix).
    As in the lesson, the watcher starts as "not moving", and the arm is moving while a joint
    state differs by more than ``STILL_THRESHOLD`` from the last joint state taken while moving;
    unlike the lesson, a joint measured faster than ``STILL_VELOCITY`` also counts as moving, so
    a slow jerk-limited start is not mistaken for stillness, and while any goal is active
    (``arm.active_goal``, whoever sent it) the arm is moving: look_away never preempts a goal, and
    after one ends it waits for a joint state that is still by the rule. When the arm is still and a frame is
    uniform (``Frame.is_uniform``: every byte equal to the first, within ``tolerance``), one goal
    is sent and awaited: frames arriving meanwhile are dropped, never queued into a burst of goals.
    A failed or preempted move is logged and watching goes on. Runs until cancelled, or returns
    the results after ``max_moves`` moves.
    """
    log = logging.getLogger("arm_async.look_away")
    if arm.camera is None:
        raise RenderError("look_away watches the camera, and this arm has none: open it with a camera")
    if target is None:
        if len(arm.joint_names) != 2:
            raise ValueError(f"look_away needs target=(...), one angle per joint of {', '.join(arm.joint_names)}")
        target = (1.57, 1.57)
    results: list[MoveResult] = []
    async with arm.joint_states(queue_size=1) as states, arm.frames(queue_size=1) as frames:
        last_moving = await states.receive()
        await frames.receive()  # the first frame may predate the first state: judge a fresh one
        moving = False
        seen_after = arm.time
        busy_at = -math.inf  # sim time [s] a goal was last seen active

        async def watch_states() -> None:
            nonlocal last_moving, moving, busy_at
            async for state in states:
                # While any goal is active (whoever sent it) the arm counts as moving, whatever
                # the joints say (a jerk-limited start has not moved yet): after it ends, only a
                # joint state taken later, and still by the rule, says still.
                if arm.active_goal is not None:
                    busy_at = arm.time
                moving = state.stamp <= busy_at or _moved(state, last_moving)
                if moving:
                    last_moving = state

        async with anyio.create_task_group() as tg:
            tg.start_soon(watch_states)
            async for frame in frames:
                if arm.active_goal is not None:  # somebody's goal: never preempt it
                    busy_at, moving = arm.time, True
                    continue
                if frame.stamp <= seen_after or moving or not frame.is_uniform(tolerance):
                    continue
                try:
                    result = await arm.safe_move(*target)
                except MoveError as exc:
                    result = exc.result
                    log.warning("safe_move %s: %s", result.status.name, result.message,
                                extra={"sim_time": arm.time})
                except ArmError as exc:
                    log.warning("safe_move call failed: %s", exc, extra={"sim_time": arm.time})
                    break
                else:
                    log.warning(
                        "Camera detecting uniform image. Elapsed time to look at something nicer: %.3f s",
                        result.time_elapsed,
                        extra={"sim_time": arm.time},
                    )
                results.append(result)
                if on_result is not None:
                    on_result(result)
                seen_after = arm.time  # frames rendered during the move are stale
                if max_moves is not None and len(results) >= max_moves:
                    break
            tg.cancel_scope.cancel()
    return results
