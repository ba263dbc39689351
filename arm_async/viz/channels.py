"""The channels the live view and the recording share: their topics and JSON schemas.

``arm_async.viz.feed`` fills them from an arm into one ``foxglove.Context``; its sinks (a
WebSocket server, an MCAP writer, or both) receive the same channels. Every message is logged with its sim time stamp as
the log time [ns of sim time], so a recording and the live view's clock (``broadcast_time``) read
in sim time.

Channels (``{camera}`` is the arm's camera name, ``rgb_camera`` on the lesson's arm):

========================================  ==========================  ===============================
topic                                     schema                      what
========================================  ==========================  ===============================
``/joint_states``                         foxglove.JointStates        measured joints at 50 Hz
``/arm_mover/reference``                  JSON                        commanded p, v, a, jerk at 50 Hz
``/tf``                                   foxglove.FrameTransforms    every body (and camera) at 50 Hz
``/scene``                                foxglove.SceneUpdate        the geometry, once per subscriber
``/{camera}/image_raw``                   foxglove.RawImage           camera frames (``image="raw"``)
``/{camera}/image_raw/compressed``        foxglove.CompressedImage    camera frames (``image="jpeg"``)
``/{camera}/camera_info``                 foxglove.CameraCalibration  with each frame
``/arm_mover/safe_move/status``           JSON                        every goal status change
``/arm_mover/safe_move/feedback``         JSON                        the active goal's feedback, 50 Hz
``/arm_mover/plans``                      JSON                        every plan the reference starts
``/arm_mover/limits``                     JSON                        the limits and zone in force
``/arm_mover/parameters``                 JSON                        the parameters, when they change
``/keep_out``                             foxglove.SceneUpdate        the keep-out boxes, per subscriber
``/safety/rule8``                         JSON                        each goal or stream rule 8 stopped
``/safety/rule8/scene``                   foxglove.SceneUpdate        that pair, highlighted for 3 s
========================================  ==========================  ===============================
"""

from __future__ import annotations

from typing import Any

__all__ = ("IMAGE_FORMATS", "JPEG_QUALITY", "SCHEMAS", "TOPICS", "image_topic", "ns")

#: Image channel formats: lossless raw RGB8, or JPEG.
IMAGE_FORMATS = ("raw", "jpeg")
#: JPEG quality of the compressed image channel (1-95).
JPEG_QUALITY = 85

TOPICS = {
    "joint_states": "/joint_states",
    "reference": "/arm_mover/reference",
    "tf": "/tf",
    "scene": "/scene",
    "status": "/arm_mover/safe_move/status",
    "feedback": "/arm_mover/safe_move/feedback",
    "plans": "/arm_mover/plans",
    "limits": "/arm_mover/limits",
    "parameters": "/arm_mover/parameters",
    "keep_out": "/keep_out",
    "rule8": "/safety/rule8",
    "rule8_scene": "/safety/rule8/scene",
}


def image_topic(camera: str, image: str) -> str:
    """The image channel's topic for ``camera`` in format ``image`` ("raw" or "jpeg")."""
    return f"/{camera}/image_raw" + ("/compressed" if image == "jpeg" else "")


def ns(stamp: float) -> int:
    """Sim time ``stamp`` [s] as a log time [ns]."""
    return round(stamp * 1e9)


def _schema(title: str, properties: dict[str, Any]) -> dict[str, Any]:
    return {"title": title, "type": "object", "properties": properties}


_NUMBERS = {"type": "array", "items": {"type": "number"}}
_NAMES = {"type": "array", "items": {"type": "string"}}
SCHEMAS: dict[str, dict[str, Any]] = {
    "reference": _schema("arm_async.Reference", {
        "stamp": {"type": "number", "description": "sim time [s]"}, "name": _NAMES,
        "position": _NUMBERS, "velocity": _NUMBERS, "acceleration": _NUMBERS, "jerk": _NUMBERS,
    }),
    "status": _schema("arm_async.GoalStatus", {
        "stamp": {"type": "number"}, "goal_id": {"type": "integer"}, "status": {"type": "string"},
        "terminal": {"type": "boolean"}, "message": {"type": "string"}, "target": _NUMBERS,
    }),
    "feedback": _schema("arm_async.Feedback", {
        "stamp": {"type": "number"}, "goal_id": {"type": "integer"}, "status": {"type": "string"},
        "position": _NUMBERS, "velocity": _NUMBERS, "desired": _NUMBERS, "tracking_error": {"type": "number"},
        "progress": {"type": "number"}, "time_remaining": {"type": "number"},
    }),
    "plans": _schema("arm_async.PlanStarted", {
        "stamp": {"type": "number"}, "cause": {"type": "string"}, "kind": {"type": "string"},
        "goal_id": {"type": ["integer", "null"]}, "speed": {"type": "number"}, "target": _NUMBERS,
        "message": {"type": "string"},
    }),
    "limits": _schema("arm_async.LimitsInForce", {
        "stamp": {"type": "number"}, "cause": {"type": "string"}, "goal_id": {"type": ["integer", "null"]},
        "max_velocity": _NUMBERS, "max_acceleration": _NUMBERS, "max_jerk": _NUMBERS,
        "zone_min": _NUMBERS, "zone_max": _NUMBERS,
    }),
    "parameters": _schema("arm_async.Parameters", {"stamp": {"type": "number"}, "values": {"type": "object"}}),
    "rule8": _schema("arm_async.Rule8Stop", {
        "stamp": {"type": "number", "description": "sim time the goal was rejected or the stream braked [s]"},
        "kind": {"type": "string", "enum": ["goal rejected", "stream brake"]},
        "goal_id": {"type": ["integer", "null"], "description": "the rejected goal's id (null: a stream brake)"},
        "first": {"type": "string", "description": "one collision geom of the pair"},
        "second": {"type": "string", "description": "the other geom, or the keep-out box"},
        "bodies": {"type": "array", "items": {"type": ["string", "null"]},
                   "description": "the pair's body frames (null: a keep-out box)"},
        "box": {"type": ["integer", "null"], "description": "the keep-out box, numbered from 1 as on /keep_out"},
        "distance": {"type": ["number", "null"],
                     "description": "their distance there [m] (negative: overlap; null: no brake could be planned)"},
        "margin": {"type": "number", "description": "collision_margin [m]"},
        "time": {"type": "number", "description": "time into the refused plan [s]"},
        "name": _NAMES, "position": {**_NUMBERS, "description": "the configuration there [rad or m]"},
        "message": {"type": "string"},
    }),
}


