"""arm_async.ros2.cdr: byte-exact payloads worked out by hand from the XCDR1 rules, round trips of
every message type, malformed payloads refused with a typed error (never an IndexError), and — in
the ``ros2_peer`` suite, where rclpy and the ros-jazzy wheels are importable — our bytes decoded by
ROS 2's own typesupport (``rclpy.serialization``) and theirs by us, compared as messages.

The expected bytes are written out field by field here (little-endian, offsets from the end of the
4-byte header ``00 01 00 00``), not produced by the encoder.
"""

from __future__ import annotations

import math
import random
import re
import struct
from typing import Any

import pytest

from arm_async.ros2 import REGISTRY, cdr
from arm_async.ros2.errors import BadEncapsulation, BadLength, BadValue, CdrError, Truncated

HDR = b"\x00\x01\x00\x00"


def u32(n: int) -> bytes:
    return n.to_bytes(4, "little")


def cstr(s: str) -> bytes:
    """A CDR string: uint32 length counting the NUL, the bytes, the NUL (no alignment after)."""
    data = s.encode() + b"\x00"
    return u32(len(data)) + data


def f64(x: float) -> bytes:
    return struct.pack("<d", x)


# -- byte-exact ----------------------------------------------------------------------------------


def test_a_header_is_its_stamp_then_its_frame_id() -> None:
    # sec int32 @0, nanosec uint32 @4, frame_id: length 3 @8, 'a' 'b' NUL @12..15
    expected = HDR + (1).to_bytes(4, "little", signed=True) + u32(2) + u32(3) + b"ab\x00"
    value = {"stamp": {"sec": 1, "nanosec": 2}, "frame_id": "ab"}
    assert cdr.encode("std_msgs/msg/Header", value) == expected
    assert cdr.decode("std_msgs/msg/Header", expected) == value


def test_a_negative_time_and_a_float64_are_little_endian_twos_complement() -> None:
    assert cdr.encode("builtin_interfaces/msg/Duration", {"sec": -1, "nanosec": 5}) == HDR + b"\xff" * 4 + u32(5)
    assert cdr.encode("std_msgs/msg/Float64", {"data": 1.5}) == HDR + bytes.fromhex("000000000000f83f")


def test_a_joint_state_pads_before_its_doubles_and_not_before_an_empty_sequence() -> None:
    body = (
        u32(0) + u32(0)                 # @0  header.stamp
        + cstr("")                      # @8  header.frame_id: length 1, NUL -> @13
        + b"\x00" * 3                   # @13 pad to 4
        + u32(1) + cstr("a")            # @16 name: count 1; @20 length 2, 'a' NUL -> @26
        + b"\x00" * 2                   # @26 pad to 4
        + u32(1) + f64(1.0)             # @28 position: count; @32 (8-aligned) 1.0 -> @40
        + u32(0)                        # @40 velocity: count 0, no double, so no padding
        + u32(0)                        # @44 effort: count 0 -> @48
    )
    value = {"name": ["a"], "position": [1.0]}
    assert cdr.encode("sensor_msgs/msg/JointState", value) == HDR + body
    out = cdr.decode("sensor_msgs/msg/JointState", HDR + body)
    assert out == {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}, "name": ["a"],
                   "position": [1.0], "velocity": [], "effort": []}


def test_an_image_is_its_header_then_raw_bytes() -> None:
    pixels = bytes(range(6))  # 2 x 1 rgb8
    body = (
        u32(7) + u32(8) + cstr("cam")    # @0 stamp; @8 frame_id length 4 'cam' NUL -> @16
        + u32(1) + u32(2)                # @16 height, @20 width
        + cstr("rgb8")                   # @24 encoding: length 5 -> @33
        + b"\x00"                        # @33 is_bigendian (uint8, no alignment)
        + b"\x00" * 2 + u32(6)           # @34 pad to 4; @36 step
        + u32(6) + pixels                # @40 data: count 6, the bytes -> @50
    )
    value = {"header": {"stamp": {"sec": 7, "nanosec": 8}, "frame_id": "cam"}, "height": 1, "width": 2,
             "encoding": "rgb8", "is_bigendian": 0, "step": 6, "data": pixels}
    assert cdr.encode("sensor_msgs/msg/Image", value) == HDR + body
    decoded = cdr.decode("sensor_msgs/msg/Image", HDR + body)
    assert decoded == value and isinstance(decoded["data"], bytes)
    assert cdr.encode("sensor_msgs/msg/Image", {**value, "data": bytearray(pixels)}) == HDR + body
    assert cdr.encode("sensor_msgs/msg/Image", {**value, "data": list(pixels)}) == HDR + body


def test_fixed_arrays_have_no_count_and_bounded_sequences_have_one() -> None:
    uuid = bytes(range(16))
    assert cdr.encode("unique_identifier_msgs/msg/UUID", {"uuid": uuid}) == HDR + uuid
    # GoalInfo: UUID @0..16, stamp @16..24
    assert cdr.encode("action_msgs/msg/GoalInfo", {"goal_id": {"uuid": uuid}, "stamp": {"sec": 3, "nanosec": 4}}) \
        == HDR + uuid + u32(3) + u32(4)
    # ParameterDescriptor: name @0..6, type @6, description @8..13, additional_constraints @16..21,
    # read_only @21, dynamic_typing @22, floating_point_range[<=1], integer_range[<=1]
    body = (cstr("x") + b"\x03" + b"\x00" + cstr("") + b"\x00" * 3 + cstr("") + b"\x01\x00" + b"\x00"
            + u32(1) + b"\x00" * 4 + f64(0.0) + f64(2.0) + f64(0.5)   # @24 count; @28 pad to 32; 3 doubles -> @56
            + u32(0))                                                 # @56 integer_range: count 0 (no pad: structs)
    value = {"name": "x", "type": 3, "read_only": True,
             "floating_point_range": [{"from_value": 0.0, "to_value": 2.0, "step": 0.5}]}
    payload = cdr.encode("rcl_interfaces/msg/ParameterDescriptor", value)
    assert payload == HDR + body
    decoded = cdr.decode("rcl_interfaces/msg/ParameterDescriptor", payload)
    assert decoded["floating_point_range"] == value["floating_point_range"] and decoded["integer_range"] == []
    assert decoded["read_only"] is True and decoded["dynamic_typing"] is False


def test_a_service_request_and_its_response() -> None:
    assert cdr.encode("simple_arm/srv/GoToPosition_Request", {"joint_1": 0.5, "joint_2": -1.0}) \
        == HDR + f64(0.5) + f64(-1.0)
    assert cdr.encode("simple_arm/srv/GoToPosition_Response", {"time_elapsed": {"sec": 2, "nanosec": 10}}) \
        == HDR + u32(2) + u32(10)
    # GetParameters_Request: string[] names
    assert cdr.encode("rcl_interfaces/srv/GetParameters_Request", {"names": ["ab", "c"]}) \
        == HDR + u32(2) + cstr("ab") + b"\x00" + cstr("c")


def test_a_constants_only_message_carries_rosidls_one_byte_member() -> None:
    assert [f.name for f in REGISTRY["rcl_interfaces/msg/ParameterType"].fields] == [
        "structure_needs_at_least_one_member"]
    assert cdr.encode("rcl_interfaces/msg/ParameterType", {}) == HDR + b"\x00"


# -- round trips -------------------------------------------------------------------------------


MESSAGES = [n for n in REGISTRY.names() if REGISTRY[n].role == "message"]


@pytest.mark.parametrize("name", MESSAGES)
def test_every_message_type_round_trips_its_zero_value(name: str) -> None:
    zero = cdr.default(name)
    assert cdr.decode(name, cdr.encode(name, {})) == zero
    assert cdr.decode(name, cdr.encode(name, zero)) == zero


def _goal() -> dict[str, Any]:
    point = {"positions": [0.1, 0.2], "velocities": [], "accelerations": [], "effort": [],
             "time_from_start": {"sec": 2, "nanosec": 500_000_000}}
    return {"goal_id": {"uuid": bytes(range(16))}, "goal": {
        "trajectory": {"header": {"stamp": {"sec": 1, "nanosec": 0}, "frame_id": "world"},
                       "joint_names": ["joint_1", "joint_2"], "points": [point, point]},
        "path_tolerance": [{"name": "joint_1", "position": 0.05, "velocity": 0.0, "acceleration": 0.0}],
        "component_goal_tolerance": [{"joint_name": "j", "component": 4, "position": 0.1, "velocity": 0.0,
                                      "acceleration": 0.0}],
        "goal_time_tolerance": {"sec": 0, "nanosec": 100},
    }}


EXAMPLES: list[tuple[str, dict[str, Any]]] = [
    ("sensor_msgs/msg/JointState", {"header": {"stamp": {"sec": 5, "nanosec": 6}, "frame_id": ""},
                                    "name": ["joint_1", "joint_2"], "position": [0.5, -math.pi],
                                    "velocity": [0.0, 1e-9], "effort": [math.inf, -0.0]}),
    ("sensor_msgs/msg/CameraInfo", {"height": 480, "width": 640, "distortion_model": "plumb_bob",
                                    "d": [0.0] * 5, "k": [float(i) for i in range(9)], "r": [1.0] * 9,
                                    "p": [2.0] * 12, "roi": {"do_rectify": True, "width": 3}}),
    ("rosgraph_msgs/msg/Clock", {"clock": {"sec": 12, "nanosec": 999_999_999}}),
    ("rcl_interfaces/msg/ParameterEvent", {"node": "/arm_mover", "changed_parameters": [
        {"name": "max_joint_1_angle", "value": {"type": 3, "double_value": 1.5}},
        {"name": "flags", "value": {"type": 6, "bool_array_value": [True, False, True]}},
        {"name": "blob", "value": {"type": 5, "byte_array_value": b"\x00\xff"}},
        {"name": "ints", "value": {"type": 7, "integer_array_value": [-(2**63), 2**63 - 1]}},
        {"name": "names", "value": {"type": 9, "string_array_value": ["é", ""]}}]}),
    ("rcl_interfaces/srv/ListParameters_Response", {"result": {"names": ["a", "b"], "prefixes": []}}),
    ("rcl_interfaces/srv/ListParameters_Request", {"prefixes": [], "depth": 2**64 - 1}),
    ("action_msgs/msg/GoalStatusArray", {"status_list": [
        {"goal_info": {"goal_id": {"uuid": b"\x01" * 16}, "stamp": {"sec": 1, "nanosec": 2}}, "status": 4}]}),
    ("action_msgs/srv/CancelGoal_Response", {"return_code": -1, "goals_canceling": []}),
    ("control_msgs/action/FollowJointTrajectory_SendGoal_Request", _goal()),
    ("control_msgs/action/FollowJointTrajectory_GetResult_Response",
     {"status": 4, "result": {"error_code": -5, "error_string": "joint_2 off by 0.2 rad"}}),
    ("control_msgs/action/FollowJointTrajectory_FeedbackMessage", {"goal_id": {"uuid": bytes(16)}, "feedback": {
        "joint_names": ["joint_1"], "desired": {"positions": [1.0]}, "actual": {"positions": [0.9]}}}),
    ("simple_arm/srv/GoToPosition_Event", {"info": {"event_type": 1, "client_gid": bytes(range(16)),
                                                    "sequence_number": 3},
                                           "request": [{"joint_1": 1.0, "joint_2": 2.0}], "response": []}),
]


def _filled(name: str, value: dict[str, Any]) -> dict[str, Any]:
    """``value`` with every absent field at its zero (what decoding gives back)."""
    out = cdr.default(name)
    for f in REGISTRY[name].fields:
        if f.name in value:
            v = value[f.name]
            if f.type.nested and f.type.kind == "single":
                v = _filled(f.type.base, v)
            elif f.type.nested:
                v = [_filled(f.type.base, x) for x in v]
            out[f.name] = v
    return out


@pytest.mark.parametrize(("name", "value"), EXAMPLES, ids=[n for n, _ in EXAMPLES])
def test_filled_messages_round_trip(name: str, value: dict[str, Any]) -> None:
    assert cdr.decode(name, cdr.encode(name, value)) == _filled(name, value)


# -- refused -------------------------------------------------------------------------------------


@pytest.mark.parametrize(("name", "value"), EXAMPLES[:6], ids=[n for n, _ in EXAMPLES[:6]])
def test_every_cut_of_a_payload_is_refused_as_truncated_or_a_bad_length(name: str, value: dict[str, Any]) -> None:
    payload = cdr.encode(name, value)
    for end in range(len(payload)):
        if end >= len(payload) - cdr.MAX_PADDING and payload[end:] == bytes(len(payload) - end):
            continue  # cutting only trailing pad bytes is tolerated
        with pytest.raises(CdrError):
            cdr.decode(name, payload[:end])


def test_random_corruptions_decode_or_raise_a_cdr_error_never_anything_else() -> None:
    rng = random.Random(2016)
    for name, value in EXAMPLES:
        payload = bytearray(cdr.encode(name, value))
        for _ in range(300):
            bad = bytearray(payload)
            for _ in range(rng.randint(1, 4)):
                bad[rng.randrange(len(bad))] = rng.randrange(256)
            try:
                cdr.decode(name, bytes(bad))
            except CdrError:
                pass


@pytest.mark.parametrize(("payload", "error", "match"), [
    (b"", BadEncapsulation, "4-byte encapsulation header"),
    (b"\x00\x01\x00", BadEncapsulation, "4-byte encapsulation header"),
    (b"\x00\x00\x00\x00" + f64(1.0), BadEncapsulation, "big-endian"),
    (b"\x00\x07\x00\x00" + f64(1.0), BadEncapsulation, "XCDR2"),
    (b"\x00\x01\x01\x00" + f64(1.0), BadEncapsulation, "options"),
    (HDR + f64(1.0)[:7], Truncated, "data: the payload ends at byte 11"),
    (HDR + f64(1.0) + b"\x00" * 4, BadLength, "4 bytes left over"),
])
def test_a_bad_header_a_cut_and_leftover_bytes_are_refused(payload: bytes, error: type[CdrError], match: str) -> None:
    with pytest.raises(error, match=match):
        cdr.decode("std_msgs/msg/Float64", payload)


def test_trailing_padding_up_to_3_bytes_is_read() -> None:
    assert cdr.decode("std_msgs/msg/Float64", HDR + f64(2.0) + b"\x00" * 3) == {"data": 2.0}


@pytest.mark.parametrize(("name", "body", "error", "match"), [
    ("std_msgs/msg/Header", u32(0) + u32(0) + u32(3) + b"abc", BadLength, "does not end with its NUL"),
    ("std_msgs/msg/Header", u32(0) + u32(0) + u32(1000) + b"ab\x00", BadLength, "string of 1000 bytes"),
    ("std_msgs/msg/Header", u32(0) + u32(0) + u32(3) + b"\xff\xfe\x00", BadValue, "not UTF-8"),
    ("sensor_msgs/msg/JointState", bytes(12) + b"\x00" * 4 + u32(2**32 - 1), BadLength, "cannot fit"),
    ("sensor_msgs/msg/RegionOfInterest", bytes(16) + b"\x02", BadValue, "bool byte must be 0 or 1"),
    # type @0, bool_value @1, integer_value @8, double_value @16, string_value @24..29, byte_array_value @32,
    # bool_array_value: count 2 @36, bytes @40
    ("rcl_interfaces/msg/ParameterValue", bytes(24) + cstr("") + bytes(3) + u32(0) + u32(2) + b"\x00\x05",
     BadValue, r"bool_array_value\[1\]"),
    ("simple_arm/srv/GoToPosition_Event", bytes(40) + u32(2), BadLength, "over the bound of 1"),
])
def test_impossible_lengths_and_values_are_refused_naming_the_field(name: str, body: bytes, error: type[CdrError],
                                                                     match: str) -> None:
    with pytest.raises(error, match=match):
        cdr.decode(name, HDR + body)


@pytest.mark.parametrize(("name", "value", "error", "match"), [
    ("std_msgs/msg/Float64", {"data": 1.0, "extra": 2}, BadValue, "unknown field"),
    ("std_msgs/msg/Float64", {"data": "1"}, BadValue, "must be a number"),
    ("std_msgs/msg/Float64", {"data": True}, BadValue, "must be a number"),
    ("builtin_interfaces/msg/Time", {"sec": 2**31}, BadValue, "int32"),
    ("builtin_interfaces/msg/Time", {"nanosec": -1}, BadValue, "uint32"),
    ("builtin_interfaces/msg/Time", {"sec": 1.0}, BadValue, "int32"),
    ("std_msgs/msg/Header", {"frame_id": "a\x00b"}, BadValue, "NUL"),
    ("std_msgs/msg/Header", {"frame_id": "\ud800"}, BadValue, "UTF-8"),
    ("std_msgs/msg/Header", {"stamp": 5}, BadValue, "stamp: a message must be a mapping"),
    ("sensor_msgs/msg/JointState", {"name": "joint_1"}, BadValue, "must be a list"),
    ("sensor_msgs/msg/JointState", {"position": [1.0, "x"]}, BadValue, r"position\[1\]"),
    ("sensor_msgs/msg/CameraInfo", {"k": [0.0] * 8}, BadLength, "has 9 elements, got 8"),
    ("unique_identifier_msgs/msg/UUID", {"uuid": bytes(15)}, BadLength, "has 16 elements"),
    ("rcl_interfaces/msg/ParameterDescriptor", {"integer_range": [{}, {}]}, BadLength, "over the bound of 1"),
    ("sensor_msgs/msg/RegionOfInterest", {"do_rectify": 2}, BadValue, "bool"),
    ("std_msgs/msg/Float64", {"data": 10**400}, BadValue, "data"),
])
def test_values_that_do_not_fit_are_refused_naming_the_field(name: str, value: dict[str, Any], error: type[CdrError],
                                                              match: str) -> None:
    with pytest.raises(error, match=match):
        cdr.encode(name, value)


def test_a_service_or_action_description_is_not_a_message() -> None:
    with pytest.raises(CdrError, match="not a message"):
        cdr.encode("simple_arm/srv/GoToPosition", {})
    with pytest.raises(CdrError, match="not a message"):
        cdr.decode("control_msgs/action/FollowJointTrajectory", HDR)


# -- against ROS 2's own typesupport (pytest -m ros2_peer, in a venv with the ros-jazzy wheels) ------


def _rclpy_class(name: str) -> Any:
    import importlib

    package, kind, base = name.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), base)


def _as_dict(msg: Any) -> Any:
    """A rclpy message as our values: dicts, lists, bytes for uint8/byte/char sequences."""
    import array

    if hasattr(msg, "get_fields_and_field_types"):
        fields = msg.get_fields_and_field_types()
        if not fields:  # rclpy hides rosidl's member of an empty struct
            return {"structure_needs_at_least_one_member": 0}
        out = {}
        for field, ftype in fields.items():
            v = getattr(msg, field)
            base = re.match(r"(?:sequence<)?([A-Za-z0-9_/]+)", ftype).group(1)  # type: ignore[union-attr]
            if base in ("uint8", "octet", "char", "byte") and ("sequence" in ftype or "[" in ftype):
                out[field] = b"".join(v) if base == "octet" else bytes(bytearray(v))  # octets: bytes of length 1
            elif ftype.startswith("sequence") or "[" in ftype:
                out[field] = [_as_dict(x) for x in v]
            else:
                out[field] = _as_dict(v)
        return out
    if isinstance(msg, array.array):
        return list(msg)
    if type(msg).__module__ == "numpy":
        return msg.tolist()
    if isinstance(msg, bytes) and len(msg) == 1:  # a rclpy `byte` scalar
        return msg[0]
    return msg


def _from_dict(name: str, value: dict[str, Any]) -> Any:
    """The rclpy message of our ``value`` (every field given: ``_filled``)."""
    cls = _rclpy_class(name)
    msg = cls()
    for f in REGISTRY[name].fields:
        if f.name == "structure_needs_at_least_one_member":
            continue
        v = value[f.name]
        if f.type.nested and f.type.kind == "single":
            v = _from_dict(f.type.base, v)
        elif f.type.nested:
            v = [_from_dict(f.type.base, x) for x in v]
        elif f.type.base in ("byte",) and f.type.kind != "single":
            v = [bytes([b]) for b in v]
        elif f.type.base in ("uint8", "char") and f.type.kind != "single":
            v = list(v)
        setattr(msg, f.name, v)
    return msg


PEER = [(n, v) for n, v in EXAMPLES if not n.startswith(("control_msgs/", "simple_arm/"))] + [
    (n, {}) for n in MESSAGES if not n.startswith(("control_msgs/", "simple_arm/"))]


#: a module of the ros-jazzy wheels (rosidl) still imports sre_parse and sre_constants.
PEER_WARNINGS = "ignore:module 'sre_(parse|constants)' is deprecated:DeprecationWarning"


@pytest.mark.ros2_peer
@pytest.mark.filterwarnings(PEER_WARNINGS)
@pytest.mark.parametrize(("name", "value"), PEER, ids=[n for n, _ in PEER])
def test_rclpy_decodes_our_bytes_and_we_decode_its(name: str, value: dict[str, Any]) -> None:
    serialization = pytest.importorskip("rclpy.serialization")
    ours = _filled(name, value)
    theirs = serialization.deserialize_message(cdr.encode(name, value), _rclpy_class(name))
    assert _as_dict(theirs) == ours
    # rclpy's buffer is Fast-CDR's size estimate, its slack at the end: exact=False
    assert cdr.decode(name, serialization.serialize_message(_from_dict(name, ours)), exact=False) == ours
