"""The payloads of the ``safe_move`` action, as ROS 2 actions have them: the goal (``send_goal``) and
its acceptance, the cancel and its reply, the result (``get_result``), the feedback and the statuses.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ...goals import Feedback, GoalStatus, MoveResult
from ...params import Value
from ..errors import ProtocolError
from .codec import dump, flag, ident, integer, load, number, numbers, target, text
from .params import decode_values, encode_values

__all__ = (
    "CANCEL_OK",
    "CANCEL_REJECTED",
    "CANCEL_TERMINATED",
    "CANCEL_UNKNOWN_GOAL",
    "Accepted",
    "GoalInfo",
    "SendGoal",
    "decode_accepted",
    "decode_cancel_reply",
    "decode_feedback",
    "decode_goal",
    "decode_goal_ref",
    "decode_result",
    "decode_status",
    "encode_accepted",
    "encode_cancel_reply",
    "encode_feedback",
    "encode_goal",
    "encode_goal_ref",
    "encode_result",
    "encode_status",
)


def _status(what: str, value: object) -> GoalStatus:
    try:
        return GoalStatus[value]  # type: ignore[misc]
    except (KeyError, TypeError):
        raise ProtocolError(f"{what} must be one of {', '.join(s.name for s in GoalStatus)}, "
                            f"got {value!r:.40}") from None


@dataclass(frozen=True)
class SendGoal:
    """A ``send_goal`` request as decoded from the wire: the client's goal id, its owner, the target
    and the options (the stepping task's own request is ``arm_async._core.GoalRequest``)."""

    goal_id: str
    client: str | None
    target: tuple[float, ...] | dict[str, float]
    clamp: bool
    speed: float


def encode_goal(goal_id: str, client: str | None, target: tuple[float, ...] | Mapping[str, float],
                clamp: bool, speed: float) -> bytes:
    wire_target: Any = dict(target) if isinstance(target, Mapping) else list(target)
    return dump({"goal_id": goal_id, "client": client, "target": wire_target, "clamp": clamp, "speed": speed})


def decode_goal(payload: bytes) -> SendGoal:
    obj = load(payload, "send_goal", ("goal_id", "target"), ("client", "clamp", "speed"))
    client = obj.get("client")
    return SendGoal(
        goal_id=ident("goal_id", obj["goal_id"]),
        client=None if client is None else ident("client", client),
        target=target(obj["target"]),
        clamp=flag("clamp", obj.get("clamp", True)),
        speed=number("speed", obj.get("speed", 1.0)),
    )


def encode_accepted(goal_id: str, handle: Any, stamp: float) -> bytes:
    return dump({
        "goal_id": goal_id, "id": handle.id, "requested": list(handle.requested), "target": list(handle.target),
        "clamped": list(handle.clamped), "speed": handle.speed, "params": encode_values(handle.params.values),
        "accepted_at": handle.accepted_at, "planned_duration": handle.planned_duration, "stamp": stamp,
    })


@dataclass(frozen=True)
class Accepted:
    """A ``send_goal`` reply: the goal as the arm accepted it."""

    goal_id: str
    id: int
    requested: tuple[float, ...]
    target: tuple[float, ...]
    clamped: tuple[bool, ...]
    speed: float
    params: dict[str, Value]
    accepted_at: float
    planned_duration: float
    stamp: float


def decode_accepted(payload: bytes, n: int) -> Accepted:
    fields = ("goal_id", "id", "requested", "target", "clamped", "speed", "params", "accepted_at",
              "planned_duration", "stamp")
    obj = load(payload, "send_goal reply", fields)
    clamped = obj["clamped"]
    if not isinstance(clamped, list) or len(clamped) != n:
        raise ProtocolError(f"clamped must be a list of {n} booleans")
    return Accepted(
        goal_id=ident("goal_id", obj["goal_id"]), id=integer("id", obj["id"]),
        requested=numbers("requested", obj["requested"], n), target=numbers("target", obj["target"], n),
        clamped=tuple(flag("clamped", c) for c in clamped), speed=number("speed", obj["speed"]),
        params=decode_values(obj["params"]), accepted_at=number("accepted_at", obj["accepted_at"]),
        planned_duration=number("planned_duration", obj["planned_duration"]), stamp=number("stamp", obj["stamp"]),
    )


def encode_goal_ref(goal_id: str | None) -> bytes:
    """A ``cancel_goal`` (None: every goal) or ``get_result`` request."""
    return dump({"goal_id": goal_id})


def decode_goal_ref(payload: bytes, what: str, allow_all: bool = False) -> str | None:
    obj = load(payload, what, ("goal_id",))
    if obj["goal_id"] is None and allow_all:
        return None
    return ident("goal_id", obj["goal_id"])


#: ROS 2's ``action_msgs/srv/CancelGoal`` return codes.
CANCEL_OK, CANCEL_REJECTED, CANCEL_UNKNOWN_GOAL, CANCEL_TERMINATED = 0, 1, 2, 3


def encode_cancel_reply(code: int, canceling: list[str], stamp: float) -> bytes:
    return dump({"return_code": code, "goals_canceling": canceling, "stamp": stamp})


def decode_cancel_reply(payload: bytes) -> tuple[int, list[str], float]:
    obj = load(payload, "cancel_goal reply", ("return_code", "goals_canceling", "stamp"))
    ids = obj["goals_canceling"]
    if not isinstance(ids, list) or len(ids) > 4096:
        raise ProtocolError("goals_canceling must be a list of goal ids")
    return (integer("return_code", obj["return_code"], 0, 3), [ident("goal_id", g) for g in ids],
            number("stamp", obj["stamp"]))


def encode_result(goal_id: str, r: MoveResult) -> bytes:
    return dump({"goal_id": goal_id, "result": {
        "goal_id": r.goal_id, "status": r.status.name, "requested": list(r.requested), "target": list(r.target),
        "clamped": list(r.clamped), "position": list(r.position), "time_elapsed": r.time_elapsed,
        "planned_duration": r.planned_duration, "message": r.message, "lesson_time_elapsed": r.lesson_time_elapsed,
    }})


def decode_result(payload: bytes, n: int) -> tuple[str, MoveResult]:
    obj = load(payload, "get_result reply", ("goal_id", "result"))
    r = obj["result"]
    if not isinstance(r, dict):
        raise ProtocolError("result must be an object")
    keys = ("goal_id", "status", "requested", "target", "clamped", "position", "time_elapsed", "planned_duration",
            "message", "lesson_time_elapsed")
    if set(r) != set(keys):
        raise ProtocolError(f"result must have exactly the fields {', '.join(keys)}")
    status = _status("status", r["status"])
    if not status.terminal:
        raise ProtocolError(f"a result's status must be terminal, got {status.name}")
    clamped = r["clamped"]
    if not isinstance(clamped, list) or len(clamped) != n:
        raise ProtocolError(f"clamped must be a list of {n} booleans")
    lesson = r["lesson_time_elapsed"]
    return ident("goal_id", obj["goal_id"]), MoveResult(
        goal_id=integer("result goal_id", r["goal_id"]), status=status,
        requested=numbers("requested", r["requested"], n), target=numbers("target", r["target"], n),
        clamped=tuple(flag("clamped", c) for c in clamped), position=numbers("position", r["position"], n),
        time_elapsed=number("time_elapsed", r["time_elapsed"]),
        planned_duration=number("planned_duration", r["planned_duration"]), message=text("message", r["message"]),
        lesson_time_elapsed=None if lesson is None else number("lesson_time_elapsed", lesson),
    )


def encode_feedback(goal_id: str, fb: Feedback) -> bytes:
    return dump({"goal_id": goal_id, "feedback": {
        "stamp": fb.stamp, "status": fb.status.name, "position": list(fb.position), "velocity": list(fb.velocity),
        "desired": list(fb.desired), "tracking_error": fb.tracking_error, "progress": fb.progress,
        "time_remaining": fb.time_remaining,
    }})


def decode_feedback(payload: bytes) -> tuple[str, Feedback]:
    obj = load(payload, "feedback", ("goal_id", "feedback"))
    f = obj["feedback"]
    keys = ("stamp", "status", "position", "velocity", "desired", "tracking_error", "progress", "time_remaining")
    if not isinstance(f, dict) or set(f) != set(keys):
        raise ProtocolError(f"feedback must be an object with exactly the fields {', '.join(keys)}")
    position = numbers("position", f["position"])
    n = len(position)
    return ident("goal_id", obj["goal_id"]), Feedback(
        stamp=number("stamp", f["stamp"]), status=_status("status", f["status"]), position=position,
        velocity=numbers("velocity", f["velocity"], n), desired=numbers("desired", f["desired"], n),
        tracking_error=number("tracking_error", f["tracking_error"]), progress=number("progress", f["progress"]),
        time_remaining=number("time_remaining", f["time_remaining"]),
    )


@dataclass(frozen=True)
class GoalInfo:
    """One goal of a status message (ROS 2's ``action_msgs/msg/GoalStatus``)."""

    goal_id: str
    id: int
    status: GoalStatus
    accepted_at: float
    client: str | None


def encode_status(goals: list[GoalInfo], stamp: float) -> bytes:
    return dump({"stamp": stamp, "goals": [
        {"goal_id": g.goal_id, "id": g.id, "status": g.status.name, "accepted_at": g.accepted_at, "client": g.client}
        for g in goals]})


def decode_status(payload: bytes) -> tuple[float, list[GoalInfo]]:
    obj = load(payload, "status", ("stamp", "goals"))
    goals = obj["goals"]
    if not isinstance(goals, list) or len(goals) > 4096:
        raise ProtocolError("goals must be a list")
    out = []
    for g in goals:
        if not isinstance(g, dict) or set(g) != {"goal_id", "id", "status", "accepted_at", "client"}:
            raise ProtocolError("each goal of a status must have goal_id, id, status, accepted_at, client")
        client = g["client"]
        out.append(GoalInfo(ident("goal_id", g["goal_id"]), integer("id", g["id"]), _status("status", g["status"]),
                            number("accepted_at", g["accepted_at"]),
                            None if client is None else ident("client", client)))
    return number("stamp", obj["stamp"]), out
