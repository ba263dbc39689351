"""The live view's services as the app sees them: their names, their JSON schemas, and a
``MoveResult`` as safe_move answers it."""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..goals import MoveResult

__all__ = ("SERVICES", "json_schema", "result_json", "service_list")

SERVICES = {"safe_move": "/arm_mover/safe_move", "cancel": "/arm_mover/cancel"}


def json_schema(title: str, properties: dict[str, Any], description: str) -> Any:
    """A JSON-schema ``MessageSchema`` of an object with ``properties``."""
    from foxglove import Schema
    from foxglove.websocket import MessageSchema

    data = json.dumps({"title": title, "type": "object", "description": description, "properties": properties})
    return MessageSchema(encoding="json", schema=Schema(name=title, encoding="jsonschema", data=data.encode()))


def result_json(result: MoveResult) -> dict[str, Any]:
    """A ``MoveResult`` as the safe_move service answers it."""
    return {
        "goal_id": result.goal_id, "status": result.status.name, "succeeded": result.succeeded,
        "time_elapsed": result.time_elapsed, "lesson_time_elapsed": result.lesson_time_elapsed,
        "requested": list(result.requested), "target": list(result.target), "clamped": list(result.clamped),
        "position": list(result.position), "planned_duration": result.planned_duration, "message": result.message,
    }


def service_list(joints: Sequence[str], safe_move: Callable[[Any], bytes], cancel: Callable[[Any], bytes]) -> list[Any]:
    """The SDK's ``Service``s safe_move and cancel of an arm with ``joints``, answered by the handlers."""
    from foxglove.websocket import Service, ServiceSchema

    angle = {"type": "number", "description": "target angle [rad or m]"}
    move_request = json_schema("arm_async.SafeMoveRequest", {
        **{name: angle for name in joints},
        "target": {"type": "array", "items": {"type": "number"}, "description": "every joint's target, in order"},
        "speed": {"type": "number", "description": "fraction (0, 1] of the kinematic limits", "default": 1.0},
        "clamp": {"type": "boolean", "description": "clamp an out-of-zone target (false: reject it)", "default": True},
        "wait": {"type": "boolean", "description": "answer when the goal ends (false: once accepted)", "default": True},
    }, "the lesson's GoToPosition: joint names (the others keep their target) or target")
    move_response = json_schema("arm_async.MoveResult", {
        "goal_id": {"type": "integer"}, "status": {"type": "string"}, "time_elapsed": {"type": "number"},
        "position": {"type": "array", "items": {"type": "number"}}, "message": {"type": "string"},
    }, "how the goal ended (arm_async.MoveResult)")
    cancel_request = json_schema("arm_async.CancelRequest", {"goal_id": {"type": "integer"}},
                                 "cancel the active goal, or goal goal_id")
    cancel_response = json_schema("arm_async.CancelResponse", {
        "canceled": {"type": "boolean"}, "goal_id": {"type": ["integer", "null"]},
        "status": {"type": ["string", "null"]},
    }, "whether this call requested the cancel")
    return [
        Service(SERVICES["safe_move"], schema=ServiceSchema(name="arm_async.SafeMove", request=move_request,
                                                             response=move_response), handler=safe_move),
        Service(SERVICES["cancel"], schema=ServiceSchema(name="arm_async.Cancel", request=cancel_request,
                                                          response=cancel_response), handler=cancel),
    ]
