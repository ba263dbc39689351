"""The motion's channels of a ``ChannelFeed``: the reference, the plans, the limits and zone in
force, goal status and feedback, from the stepping task's events (and each stop of Safety rule 8,
handed to ``_rule8_feed``).

The stepping task runs only the observer (``Tap``): it appends the public events and, every 20th
tick, the reference to bounded queues. ``MotionFeed`` drains them on the event loop, in the feed's
task, into messages. The limits and the zone in force (``/arm_mover/limits``) are the ones the
stepping task's ``PlanStarted`` events carry: the motion envelope decides them once, nothing here
again.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from ..events import Cause, GoalChanged, GoalRejection, PlanStarted
from ..goals import GoalStatus
from .channels import ns

if TYPE_CHECKING:
    from trajectories import JointLimits, SafeZone, State

    from ..events import TooClose
    from ..goals import Feedback
    from ..interface import LocalArmLike
    from ..params import ParamSet
    from ..topics import Subscription

__all__ = ("MotionFeed", "Tap")


class Tap:
    """The feed's observer: the stepping task calls it; it only appends to bounded queues."""

    def __init__(self, arm: LocalArmLike, every: int) -> None:
        self._arm = arm
        self._every = every
        self.events: deque[tuple[ParamSet, int] | PlanStarted | GoalChanged | GoalRejection] = deque(maxlen=100_000)
        self.samples: deque[tuple[int, tuple[list[float], list[float], list[float]], list[float] | None]] = deque(
            maxlen=100_000
        )
        self.feedback: list[tuple[int, Subscription[Feedback]]] = []
        self._last: tuple[list[float], list[float], list[float]] | None = None

    def on_attach(self, tick: int, reference: State, params: ParamSet) -> None:
        self.events.append((params, tick))

    def on_event(self, event: PlanStarted | GoalChanged) -> None:
        self.events.append(event)
        if isinstance(event, GoalChanged) and event.status is GoalStatus.EXECUTING:
            handle = self._arm.active_goal  # the goal being accepted right now
            if handle is not None and handle.id == event.goal_id:
                self.feedback.append((handle.id, handle.feedback(queue_size=256)))

    def on_rejection(self, event: GoalRejection) -> None:
        self.events.append(event)

    def on_tick(self, tick: int, reference: tuple[list[float], list[float], list[float]], position: list[float],
                velocity: list[float], effort: list[float]) -> None:
        if tick % self._every == 0:
            last = self._last
            self.samples.append((tick, reference, None if last is None else last[2]))
        self._last = reference


def limits_json(limits: JointLimits) -> dict[str, list[float]]:
    """The kinematic limits as the limits channel carries them."""
    return {"max_velocity": list(limits.max_velocity), "max_acceleration": list(limits.max_acceleration),
            "max_jerk": list(limits.max_jerk)}


class MotionFeed:
    """Logs what the ``Tap`` gathered: the reference, plans, limits, goal status and feedback."""

    def __init__(self, arm: LocalArmLike, log: Callable[[str, Any, int], None],
                 rule8: Callable[[str, float, int | None, TooClose, str], None] = lambda *stop: None) -> None:
        self.joints = arm.joint_names
        self.dt = arm.dt
        self._log = log
        """The feed's: log a message on the channel of a key, at a log time [ns of sim time]."""
        self._rule8 = rule8
        """Told each goal or stream Safety rule 8 stopped: (kind, sim time [s], goal id, the pair, message)."""
        self.tap = Tap(arm, round(0.02 / arm.dt))
        """The observer to attach to the arm."""
        self._targets: dict[int, list[float]] = {}

    def drain_tap(self) -> None:
        """Log the events and the reference samples the tap has queued."""
        tap, dt = self.tap, self.dt
        while tap.events:
            event = tap.events.popleft()
            if isinstance(event, PlanStarted):
                self._on_plan(event)
            elif isinstance(event, GoalChanged):
                self._on_goal(event)
            elif isinstance(event, GoalRejection):
                if event.too_close is not None:
                    self._rule8("goal rejected", event.tick * dt, event.goal_id, event.too_close, event.message)
            else:  # attached: the parameters' limits and zone
                params, tick = event
                self._log_limits(tick * dt, "attach", None, params.limits, params.zone)
        names = list(self.joints)
        while tap.samples:
            tick, (p, v, a), previous = tap.samples.popleft()
            jerk = [0.0] * len(a) if previous is None else [(x - y) / dt for x, y in zip(a, previous, strict=True)]
            t = tick * dt
            self._log("reference", {"stamp": t, "name": names, "position": list(p), "velocity": list(v),
                                    "acceleration": list(a), "jerk": jerk}, ns(t))

    def _on_plan(self, event: PlanStarted) -> None:
        t = event.tick * self.dt
        self._log("plans", {"stamp": t, "cause": event.cause.value, "kind": event.kind.name.lower(),
                            "goal_id": event.goal_id, "speed": event.speed, "target": list(event.target),
                            "message": event.message}, ns(t))
        if event.goal_id is not None and event.cause is Cause.GOAL:
            self._targets[event.goal_id] = list(event.target)
        if event.cause is not Cause.BRAKE:  # a brake keeps the limits and the zone in force
            self._log_limits(t, event.cause.value, event.goal_id, event.limits, event.zone)
        elif event.too_close is not None:
            self._rule8("stream brake", t, event.goal_id, event.too_close, event.message)

    def _log_limits(self, t: float, cause: str, goal_id: int | None, limits: JointLimits, zone: SafeZone) -> None:
        self._log("limits", {"stamp": t, "cause": cause, "goal_id": goal_id, **limits_json(limits),
                             "zone_min": list(zone.lower), "zone_max": list(zone.upper)}, ns(t))

    def _on_goal(self, event: GoalChanged) -> None:
        t = event.tick * self.dt
        message = {"stamp": t, "goal_id": event.goal_id, "status": event.status.name,
                   "terminal": event.status.terminal, "message": event.message}
        target = self._targets.get(event.goal_id)
        if target is not None:
            message["target"] = target
        if event.status.terminal:
            self._targets.pop(event.goal_id, None)
        self._log("status", message, ns(t))

    def drain_feedback(self) -> None:
        """Log the feedback queued for each goal; forget the goals that ended."""
        subs = self.tap.feedback
        for goal_id, sub in list(subs):
            while (fb := sub.receive_nowait()) is not None:
                self._log("feedback", {
                    "stamp": fb.stamp, "goal_id": goal_id, "status": fb.status.name, "position": list(fb.position),
                    "velocity": list(fb.velocity), "desired": list(fb.desired), "tracking_error": fb.tracking_error,
                    "progress": fb.progress, "time_remaining": fb.time_remaining}, ns(fb.stamp))
            if sub.closed:
                subs.remove((goal_id, sub))
