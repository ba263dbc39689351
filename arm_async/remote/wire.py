"""The wire of a served arm: key expressions and payloads, version 1 (``docs/wire.md``).

Pure functions, no Zenoh: ``encode_*`` build payloads (``bytes``), ``decode_*`` check one and return
what it holds, or raise ``ProtocolError`` saying what is wrong. Every control payload is a UTF-8 JSON
object with ``"v": 1`` and exactly the fields listed in ``docs/wire.md``; camera frames are a 36-byte
header followed by the raw RGB8 rows. Semantic checks (ranges, the number of joints, the safe zone)
are the arm's own and give its typed errors; the wire checks size, shape, types and finiteness.
"""

from __future__ import annotations

import json
import math
import re
import struct
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from trajectories.validate import number as validate_number

from ..goals import Feedback, GoalStatus, MoveResult
from ..messages import Frame, JointState
from ..params import ParamSpec, Value
from .errors import ProtocolError

__all__ = (
    "FRAME_HEADER",
    "MAX_FRAME",
    "MAX_REQUEST",
    "RGB8",
    "WIRE_VERSION",
    "Keys",
    "decode_frame",
    "encode_frame",
    "error_name",
)

#: The version of every payload below; a payload of another version is refused (``ProtocolError``).
WIRE_VERSION = 1
#: Largest control payload accepted [bytes] (goals, cancels, commands, parameters, sleeps).
MAX_REQUEST = 64 * 1024
#: Largest camera frame accepted [bytes] (a 4096x4096 RGB8 image and its header).
MAX_FRAME = 36 + 4096 * 4096 * 3
#: Camera frame header: magic ``b"AAFR"``, version u8, encoding u8 (1 = rgb8), reserved u16, height
#: u32, width u32, step u32 (bytes per row), seq u64, stamp f64 [s]; little-endian, 36 bytes.
FRAME_HEADER = struct.Struct("<4sBBHIIIQd")
FRAME_MAGIC = b"AAFR"
RGB8 = 1

_CHUNK = re.compile(r"[A-Za-z0-9_.\-]+")
_ID = re.compile(r"[0-9a-f]{32}")


@dataclass(frozen=True)
class Keys:
    """Every key expression of the arm served under ``prefix`` (chunks of letters, digits, ``_.-``
    separated by ``/``, e.g. ``simple_arm`` or ``lab/ur5e``)."""

    prefix: str

    def __post_init__(self) -> None:
        p = self.prefix
        if not isinstance(p, str) or not p or not all(_CHUNK.fullmatch(c) for c in p.split("/")):
            raise ValueError(
                f"prefix must be chunks of letters, digits, '_', '.' or '-' separated by '/', e.g. 'simple_arm' "
                f"or 'lab/arm_1', got {p!r}"
            )

    def _k(self, rest: str) -> str:
        return f"{self.prefix}/{rest}"

    info = property(lambda self: self._k("_info"), doc="queryable: what the server offers")
    server_token = property(lambda self: self._k("_alive/server"), doc="liveliness token of the server")
    client_tokens = property(lambda self: self._k("_alive/clients/*"), doc="liveliness tokens of the clients")
    joint_states = property(lambda self: self._k("joint_states"), doc="publisher: sensor_msgs/JointState")
    image = property(lambda self: self._k("rgb_camera/image_raw"), doc="publisher: sensor_msgs/Image")
    send_goal = property(lambda self: self._k("safe_move/_action/send_goal"), doc="queryable")
    cancel_goal = property(lambda self: self._k("safe_move/_action/cancel_goal"), doc="queryable")
    get_result = property(lambda self: self._k("safe_move/_action/get_result"), doc="queryable")
    feedback = property(lambda self: self._k("safe_move/_action/feedback"), doc="publisher")
    status = property(lambda self: self._k("safe_move/_action/status"), doc="publisher")
    command = property(lambda self: self._k("command"), doc="queryable: std_msgs/Float64MultiArray")
    get_parameters = property(lambda self: self._k("arm_mover/get_parameters"), doc="queryable")
    set_parameters = property(lambda self: self._k("arm_mover/set_parameters_atomically"), doc="queryable")
    parameter_events = property(lambda self: self._k("parameter_events"), doc="publisher")
    sleep = property(lambda self: self._k("_sim/sleep"), doc="queryable: wait for sim time")

    def client_token(self, client: str) -> str:
        """The liveliness token of the client ``client`` (32 hex digits)."""
        return self._k(f"_alive/clients/{client}")

    def table(self) -> dict[str, str]:
        """Every key expression by name (what ``arm-async list`` shows)."""
        names = ("info", "server_token", "client_tokens", "joint_states", "image", "send_goal", "cancel_goal",
                 "get_result", "feedback", "status", "command", "get_parameters", "set_parameters",
                 "parameter_events", "sleep")
        return {name: getattr(self, name) for name in names}


#: The ROS 2 interface each key of ``Keys.table()`` corresponds to (what a rmw_zenoh adapter would map).
ROS_TYPES: Mapping[str, str] = {
    "info": "(arm_async: the server's description)",
    "server_token": "(liveliness: the server is alive)",
    "client_tokens": "(liveliness: a client is alive)",
    "joint_states": "topic sensor_msgs/msg/JointState",
    "image": "topic sensor_msgs/msg/Image (rgb8)",
    "send_goal": "action control_msgs/action/FollowJointTrajectory: send_goal",
    "cancel_goal": "action: cancel_goal (action_msgs/srv/CancelGoal)",
    "get_result": "action: get_result",
    "feedback": "action: feedback",
    "status": "action: status (action_msgs/msg/GoalStatusArray)",
    "command": "topic std_msgs/msg/Float64MultiArray (forward_command_controller)",
    "get_parameters": "service rcl_interfaces/srv/GetParameters",
    "set_parameters": "service rcl_interfaces/srv/SetParametersAtomically",
    "parameter_events": "topic rcl_interfaces/msg/ParameterEvent",
    "sleep": "(arm_async: wait for sim time; ROS: /clock, rosgraph_msgs/msg/Clock)",
}


# -- JSON envelope -------------------------------------------------------------------------------


def _refuse_constant(name: str) -> None:
    raise ProtocolError(f"{name} is not a JSON number: every number must be finite")


def dump(obj: Mapping[str, Any]) -> bytes:
    """A payload: ``obj`` with ``"v"`` as compact UTF-8 JSON (NaN and infinities refused)."""
    try:
        return json.dumps({"v": WIRE_VERSION, **obj}, separators=(",", ":"), allow_nan=False).encode()
    except ValueError as exc:
        raise ProtocolError(f"cannot encode a non-finite number: {exc}") from None


def load(payload: bytes, what: str, required: tuple[str, ...] = (), optional: tuple[str, ...] = (),
         limit: int = MAX_REQUEST) -> dict[str, Any]:
    """The JSON object of ``payload`` (a ``what``), after checking size, version and field names."""
    if len(payload) > limit:
        raise ProtocolError(f"{what}: {len(payload)} bytes is more than the {limit}-byte limit")
    try:
        text = payload.decode("utf-8")
    except UnicodeDecodeError:
        raise ProtocolError(f"{what}: the payload is not UTF-8 JSON") from None
    try:
        obj = json.loads(text, parse_constant=_refuse_constant)
    except ProtocolError as exc:
        raise ProtocolError(f"{what}: {exc}") from None
    except (ValueError, RecursionError) as exc:
        raise ProtocolError(f"{what}: not valid JSON ({str(exc)[:80]})") from None
    if not isinstance(obj, dict):
        raise ProtocolError(f"{what}: must be a JSON object, got {type(obj).__name__}")
    version = obj.pop("v", None)
    if type(version) is not int or version != WIRE_VERSION:
        raise ProtocolError(f"{what}: wire version {version!r} is not spoken here (this side speaks v{WIRE_VERSION})")
    missing = [k for k in required if k not in obj]
    if missing:
        raise ProtocolError(f"{what}: missing field(s) {', '.join(missing)}")
    unknown = [k for k in obj if k not in required and k not in optional]
    if unknown:
        fields = ", ".join(("v", *required, *optional))
        raise ProtocolError(f"{what}: unknown field(s) {', '.join(map(repr, unknown))}; the fields are {fields}")
    return obj


def number(what: str, value: object) -> float:
    """A JSON number, finite (an int, a float; not a bool): ``trajectories.validate.number``, the
    one rule that checks every number, unbounded, raising ``ProtocolError``."""
    return validate_number(what, value, error=ProtocolError)


def numbers(what: str, value: object, n: int | None = None, limit: int = 64) -> tuple[float, ...]:
    """A JSON list of at most ``limit`` finite numbers (exactly ``n`` when given)."""
    if not isinstance(value, list):
        raise ProtocolError(f"{what} must be a list of numbers, got {type(value).__name__}")
    if len(value) > limit or (n is not None and len(value) != n):
        expected = f"{n}" if n is not None else f"at most {limit}"
        raise ProtocolError(f"{what} must have {expected} values, got {len(value)}")
    return tuple(number(f"{what}[{i}]", x) for i, x in enumerate(value))


def text(what: str, value: object, limit: int = 4096) -> str:
    """A JSON string of at most ``limit`` characters."""
    if not isinstance(value, str) or len(value) > limit:
        raise ProtocolError(f"{what} must be a string of at most {limit} characters, got {value!r:.60}")
    return value


def ident(what: str, value: object) -> str:
    """A goal or client id: 32 lowercase hex digits (a UUID, as ROS 2's ``unique_identifier_msgs/UUID``)."""
    if not isinstance(value, str) or not _ID.fullmatch(value):
        raise ProtocolError(f"{what} must be 32 lowercase hex digits (a UUID), got {value!r:.60}")
    return value


def flag(what: str, value: object) -> bool:
    if not isinstance(value, bool):
        raise ProtocolError(f"{what} must be true or false, got {value!r}")
    return value


def _status(what: str, value: object) -> GoalStatus:
    try:
        return GoalStatus[value]  # type: ignore[misc]
    except (KeyError, TypeError):
        raise ProtocolError(f"{what} must be one of {', '.join(s.name for s in GoalStatus)}, "
                            f"got {value!r:.40}") from None


def _target(value: object) -> tuple[float, ...] | dict[str, float]:
    """A goal's or command's target: a list (joint order) or an object by joint name."""
    if isinstance(value, dict):
        if len(value) > 64:
            raise ProtocolError(f"target names {len(value)} joints, more than 64")
        return {text("target joint name", k, 256): number(f"target[{k!r}]", x) for k, x in value.items()}
    return numbers("target", value)


# -- errors --------------------------------------------------------------------------------------

#: The error names an error reply may carry, and the class each stands for on the client.
ERRORS = (
    "GoalRejected", "InvalidCommand", "ParameterError", "ArmClosed", "SimulationError", "ProtocolError",
    "UnknownGoal", "Busy", "ArmError", "ValueError",
)


def error_name(exc: BaseException) -> str:
    """The name an error reply carries for ``exc`` (its class, or its nearest listed base)."""
    for cls in type(exc).__mro__:
        if cls.__name__ in ERRORS and cls.__module__.startswith(("arm_async", "trajectories", "builtins")):
            return cls.__name__
    return "ArmError"


def encode_error(name: str, message: str) -> bytes:
    return dump({"error": name, "message": message[:4096]})


def decode_error(payload: bytes) -> tuple[str, str]:
    """(name, message) of an error reply; a reply that is not ours is a ``ProtocolError`` by name."""
    try:
        obj = load(payload, "error reply", ("error", "message"))
        return text("error", obj["error"], 64), text("message", obj["message"])
    except ProtocolError:
        shown = payload[:200].decode("utf-8", "replace")
        return "ProtocolError", f"the server replied with an error that is not arm_async's: {shown!r}"


# -- joint states, frames ------------------------------------------------------------------------


def encode_joint_state(s: JointState) -> bytes:
    return dump({"stamp": s.stamp, "name": list(s.name), "position": list(s.position),
                 "velocity": list(s.velocity), "effort": list(s.effort)})


def decode_joint_state(payload: bytes) -> JointState:
    obj = load(payload, "joint state", ("stamp", "name", "position", "velocity", "effort"))
    names = obj["name"]
    if not isinstance(names, list) or not names or len(names) > 64:
        raise ProtocolError("joint state name must be a list of 1 to 64 joint names")
    n = len(names)
    return JointState(
        stamp=number("stamp", obj["stamp"]),
        name=tuple(text("name", x, 256) for x in names),
        position=numbers("position", obj["position"], n),
        velocity=numbers("velocity", obj["velocity"], n),
        effort=numbers("effort", obj["effort"], n),
    )


def encode_frame(frame: Frame, buffer: bytearray | None = None) -> bytearray:
    """``frame`` as header + raw rows, written into ``buffer`` (reused when its size fits: one memcpy
    of the image, no per-pixel work in Python)."""
    image = frame.image
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
        raise ProtocolError(f"a frame must be an RGB8 array (h, w, 3) of uint8, got {image.dtype} {image.shape}")
    h, w = int(image.shape[0]), int(image.shape[1])
    size = FRAME_HEADER.size + h * w * 3
    if buffer is None or len(buffer) != size:
        buffer = bytearray(size)
    FRAME_HEADER.pack_into(buffer, 0, FRAME_MAGIC, WIRE_VERSION, RGB8, 0, h, w, w * 3, frame.seq, frame.stamp)
    memoryview(buffer)[FRAME_HEADER.size:] = np.ascontiguousarray(image).reshape(-1).data
    return buffer


def decode_frame(payload: bytes) -> Frame:
    """The ``Frame`` of ``payload``; its image is a read-only view of ``payload`` (no copy)."""
    if len(payload) < FRAME_HEADER.size or len(payload) > MAX_FRAME:
        raise ProtocolError(f"frame: {len(payload)} bytes is not a frame (header {FRAME_HEADER.size} bytes, "
                            f"at most {MAX_FRAME})")
    magic, version, encoding, _, h, w, step, seq, stamp = FRAME_HEADER.unpack_from(payload)
    if magic != FRAME_MAGIC:
        raise ProtocolError(f"frame: bad magic {magic!r} (expected {FRAME_MAGIC!r})")
    if version != WIRE_VERSION:
        raise ProtocolError(f"frame: wire version {version} is not spoken here (this side speaks v{WIRE_VERSION})")
    if encoding != RGB8 or step != w * 3 or not (1 <= h <= 4096 and 1 <= w <= 4096):
        raise ProtocolError(f"frame: encoding {encoding}, {w}x{h}, step {step} is not an RGB8 image")
    if len(payload) != FRAME_HEADER.size + h * step:
        raise ProtocolError(f"frame: {len(payload)} bytes for a {w}x{h} RGB8 image (expected "
                            f"{FRAME_HEADER.size + h * step})")
    if not math.isfinite(stamp):
        raise ProtocolError("frame: the stamp is not finite")
    image = np.frombuffer(payload, np.uint8, count=h * step, offset=FRAME_HEADER.size).reshape(h, w, 3)
    if image.flags.writeable:
        image.setflags(write=False)
    return Frame(stamp=stamp, seq=seq, image=image)


# -- the safe_move action ------------------------------------------------------------------------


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
        target=_target(obj["target"]),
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
        goal_id=ident("goal_id", obj["goal_id"]), id=_int("id", obj["id"]),
        requested=numbers("requested", obj["requested"], n), target=numbers("target", obj["target"], n),
        clamped=tuple(flag("clamped", c) for c in clamped), speed=number("speed", obj["speed"]),
        params=decode_values(obj["params"]), accepted_at=number("accepted_at", obj["accepted_at"]),
        planned_duration=number("planned_duration", obj["planned_duration"]), stamp=number("stamp", obj["stamp"]),
    )


def _int(what: str, value: object, low: int = 0, high: int = 2**63) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ProtocolError(f"{what} must be an integer in [{low}, {high}], got {value!r:.40}")
    return value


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
    return (_int("return_code", obj["return_code"], 0, 3), [ident("goal_id", g) for g in ids],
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
        goal_id=_int("result goal_id", r["goal_id"]), status=status,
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
        out.append(GoalInfo(ident("goal_id", g["goal_id"]), _int("id", g["id"]), _status("status", g["status"]),
                            number("accepted_at", g["accepted_at"]),
                            None if client is None else ident("client", client)))
    return number("stamp", obj["stamp"]), out


# -- commands, sleeps ----------------------------------------------------------------------------


def encode_command(target: tuple[float, ...] | Mapping[str, float]) -> bytes:
    return dump({"target": dict(target) if isinstance(target, Mapping) else list(target)})


def decode_command(payload: bytes) -> tuple[float, ...] | dict[str, float]:
    return _target(load(payload, "command", ("target",))["target"])


def encode_sleep(seconds: float | None = None, until: float | None = None) -> bytes:
    return dump({"seconds": seconds} if until is None else {"until": until})


def decode_sleep(payload: bytes) -> tuple[str, float]:
    """("seconds" or "until", value [s])."""
    obj = load(payload, "sleep", (), ("seconds", "until"))
    if len(obj) != 1:
        raise ProtocolError("sleep needs exactly one of seconds, until")
    (kind, value), = obj.items()
    return kind, number(kind, value)


def encode_stamp(stamp: float) -> bytes:
    return dump({"stamp": stamp})


def decode_stamp(payload: bytes, what: str) -> float:
    return number("stamp", load(payload, what, ("stamp",))["stamp"])


# -- parameters ----------------------------------------------------------------------------------


def encode_values(values: Mapping[str, Value]) -> dict[str, Any]:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}


def decode_values(obj: object) -> dict[str, Value]:
    """Parameter values: numbers, or lists of numbers for per-joint parameters."""
    if not isinstance(obj, dict) or len(obj) > 1024:
        raise ProtocolError("values must be an object of parameters")
    out: dict[str, Value] = {}
    for k, v in obj.items():
        name = text("parameter name", k, 256)
        out[name] = numbers(name, v) if isinstance(v, list) else number(name, v)
    return out


def encode_set_parameters(values: Mapping[str, Value]) -> bytes:
    return dump({"values": encode_values(values)})


def decode_set_parameters(payload: bytes) -> dict[str, Value]:
    return decode_values(load(payload, "set_parameters_atomically", ("values",))["values"])


def encode_parameters(values: Mapping[str, Value], revision: int, stamp: float) -> bytes:
    """The reply of get/set_parameters, and a parameter event."""
    return dump({"values": encode_values(values), "revision": revision, "stamp": stamp})


def decode_parameters(payload: bytes, what: str = "parameters") -> tuple[dict[str, Value], int, float]:
    obj = load(payload, what, ("values", "revision", "stamp"))
    return decode_values(obj["values"]), _int("revision", obj["revision"]), number("stamp", obj["stamp"])


def decode_empty(payload: bytes, what: str) -> None:
    """A request without fields (``{"v": 1}``)."""
    load(payload, what)


# -- what the server offers ----------------------------------------------------------------------


def encode_specs(specs: Mapping[str, ParamSpec]) -> dict[str, Any]:
    return {k: {"default": list(s.default) if isinstance(s.default, tuple) else s.default, "unit": s.unit,
                "low": s.low, "high": s.high, "doc": s.doc, "per_joint": s.per_joint, "source": s.source,
                "highs": None if s.highs is None else list(s.highs)} for k, s in specs.items()}


def decode_specs(obj: object) -> dict[str, ParamSpec]:
    if not isinstance(obj, dict) or not obj or len(obj) > 1024:
        raise ProtocolError("params must be an object of parameter specs")
    out = {}
    for k, s in obj.items():
        required = {"default", "unit", "low", "high", "doc", "per_joint"}
        if not isinstance(s, dict) or not required <= set(s) <= required | {"source", "highs"}:
            raise ProtocolError(f"the spec of {k!r} must have default, unit, low, high, doc, per_joint "
                                "(and may have source, highs)")
        default, highs = s["default"], s.get("highs")
        out[text("parameter name", k, 256)] = ParamSpec(
            numbers("default", default) if isinstance(default, list) else number("default", default),
            text("unit", s["unit"], 64), number("low", s["low"]), number("high", s["high"]), text("doc", s["doc"]),
            flag("per_joint", s["per_joint"]), text("source", s.get("source", ""), 1024),
            None if highs is None else numbers("highs", highs),
        )
    return out


@dataclass(frozen=True)
class Info:
    """The reply of ``_info``: the served arm, as a client needs to know it."""

    wire: int
    version: str
    prefix: str
    scene: str
    joints: tuple[str, ...]
    home: tuple[float, ...]
    dt: float
    realtime: bool
    camera: dict[str, Any] | None
    specs: dict[str, ParamSpec]
    keys: dict[str, str]
    stamp: float


def encode_info(info: Info) -> bytes:
    body = {"wire": info.wire, "arm_async": info.version, "prefix": info.prefix, "scene": info.scene,
            "joints": list(info.joints), "home": list(info.home), "dt": info.dt, "realtime": info.realtime,
            "camera": info.camera, "params": encode_specs(info.specs), "keys": info.keys, "stamp": info.stamp}
    return dump(body)


def decode_info(payload: bytes) -> Info:
    """The server's info; a server speaking another wire version is refused with both versions named."""
    try:
        raw = json.loads(payload.decode("utf-8")) if len(payload) <= MAX_REQUEST else None
    except (UnicodeDecodeError, ValueError, RecursionError):
        raw = None
    if isinstance(raw, dict) and raw.get("wire") not in (None, WIRE_VERSION):
        raise ProtocolError(f"the server speaks wire v{raw.get('wire')} (arm_async {raw.get('arm_async')}), this "
                            f"client v{WIRE_VERSION}: install the same arm_async version on both sides")
    fields = ("wire", "arm_async", "prefix", "scene", "joints", "home", "dt", "realtime", "camera", "params", "keys",
              "stamp")
    obj = load(payload, "info", fields)
    joints = obj["joints"]
    if not isinstance(joints, list) or not 1 <= len(joints) <= 64:
        raise ProtocolError("joints must be a list of 1 to 64 names")
    camera = obj["camera"]
    if camera is not None and not isinstance(camera, dict):
        raise ProtocolError("camera must be an object or null")
    keys = obj["keys"]
    if not isinstance(keys, dict):
        raise ProtocolError("keys must be an object")
    return Info(
        wire=_int("wire", obj["wire"]), version=text("arm_async", obj["arm_async"], 64),
        prefix=text("prefix", obj["prefix"], 256), scene=text("scene", obj["scene"]),
        joints=tuple(text("joint", j, 256) for j in joints), home=numbers("home", obj["home"], len(joints)),
        dt=number("dt", obj["dt"]), realtime=flag("realtime", obj["realtime"]), camera=camera,
        specs=decode_specs(obj["params"]), keys={text("key", k, 64): text("key", v, 512) for k, v in keys.items()},
        stamp=number("stamp", obj["stamp"]),
    )
