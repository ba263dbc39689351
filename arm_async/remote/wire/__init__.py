"""The wire of a served arm: key expressions and payloads, version 1 (``docs/wire.md``).

Pure functions, no Zenoh: ``encode_*`` build payloads (``bytes``), ``decode_*`` check one and return
what it holds, or raise ``ProtocolError`` saying what is wrong. Every control payload is a UTF-8 JSON
object with ``"v": 1`` and exactly the fields listed in ``docs/wire.md``; camera frames are a 36-byte
header followed by the raw RGB8 rows. Semantic checks (ranges, the number of joints, the safe zone)
are the arm's own and give its typed errors; the wire checks size, shape, types and finiteness.

The codec (``codec``: the JSON envelope, the field checks, the error replies) is apart from the payload
schemas made of it: ``keys`` (the key expressions), ``sensors`` (joint states, camera frames),
``action`` (the safe_move action), ``requests`` (commands, sleeps), ``params`` (parameter values and
specs), ``info`` (the server's description). Every name is importable from here, ``wire.<name>``.
"""

from __future__ import annotations

from .action import (
    CANCEL_OK,
    CANCEL_REJECTED,
    CANCEL_TERMINATED,
    CANCEL_UNKNOWN_GOAL,
    Accepted,
    GoalInfo,
    SendGoal,
    decode_accepted,
    decode_cancel_reply,
    decode_feedback,
    decode_goal,
    decode_goal_ref,
    decode_result,
    decode_status,
    encode_accepted,
    encode_cancel_reply,
    encode_feedback,
    encode_goal,
    encode_goal_ref,
    encode_result,
    encode_status,
)
from .codec import (
    ERRORS,
    MAX_REQUEST,
    WIRE_VERSION,
    decode_empty,
    decode_error,
    dump,
    encode_error,
    error_name,
    flag,
    ident,
    integer,
    load,
    number,
    numbers,
    target,
    text,
)
from .info import Info, decode_info, encode_info
from .keys import ROS_TYPES, Keys
from .params import (
    decode_parameters,
    decode_set_parameters,
    decode_specs,
    decode_values,
    encode_parameters,
    encode_set_parameters,
    encode_specs,
    encode_values,
)
from .requests import decode_command, decode_sleep, decode_stamp, encode_command, encode_sleep, encode_stamp
from .sensors import (
    FRAME_HEADER,
    FRAME_MAGIC,
    MAX_FRAME,
    RGB8,
    decode_frame,
    decode_joint_state,
    encode_frame,
    encode_joint_state,
)

__all__ = (
    "CANCEL_OK",
    "CANCEL_REJECTED",
    "CANCEL_TERMINATED",
    "CANCEL_UNKNOWN_GOAL",
    "ERRORS",
    "FRAME_HEADER",
    "FRAME_MAGIC",
    "MAX_FRAME",
    "MAX_REQUEST",
    "RGB8",
    "ROS_TYPES",
    "WIRE_VERSION",
    "Accepted",
    "GoalInfo",
    "Info",
    "Keys",
    "SendGoal",
    "decode_accepted",
    "decode_cancel_reply",
    "decode_command",
    "decode_empty",
    "decode_error",
    "decode_feedback",
    "decode_frame",
    "decode_goal",
    "decode_goal_ref",
    "decode_info",
    "decode_joint_state",
    "decode_parameters",
    "decode_result",
    "decode_set_parameters",
    "decode_sleep",
    "decode_specs",
    "decode_stamp",
    "decode_status",
    "decode_values",
    "dump",
    "encode_accepted",
    "encode_cancel_reply",
    "encode_command",
    "encode_error",
    "encode_feedback",
    "encode_frame",
    "encode_goal",
    "encode_goal_ref",
    "encode_info",
    "encode_joint_state",
    "encode_parameters",
    "encode_result",
    "encode_set_parameters",
    "encode_sleep",
    "encode_specs",
    "encode_stamp",
    "encode_status",
    "encode_values",
    "error_name",
    "flag",
    "ident",
    "integer",
    "load",
    "number",
    "numbers",
    "target",
    "text",
)
