"""The wire (docs/wire.md) without Zenoh: each payload round-trips, each malformed one is refused with
the message that says what is wrong, and the key table is the documented one. Written for the
mutants mutmut left alive in ``arm_async/remote/wire.py`` (tests/mutation_triage.toml)."""

from __future__ import annotations

import json
import re
from types import SimpleNamespace

import numpy as np
import pytest

from arm_async import Feedback, Frame, GoalStatus, MoveResult
from arm_async.errors import GoalRejected, InvalidCommand
from arm_async.params import ParamSpec
from arm_async.remote import ProtocolError, wire

GOAL = "0123456789abcdef0123456789abcdef"
CLIENT = "fedcba9876543210fedcba9876543210"
SPECS = {
    "max_velocity": ParamSpec((1.0, 2.0), "rad/s", 0.001, 1e6, "the velocity limit", True),
    "goal_tolerance": ParamSpec(0.01, "rad", 1e-4, 1.0, "success distance"),
}


def payload(**fields: object) -> bytes:
    return json.dumps({"v": 1, **fields}).encode()


def refused(message: str):
    """``pytest.raises`` for a ProtocolError whose whole message is ``message``."""
    return pytest.raises(ProtocolError, match="^" + re.escape(message) + "$")


# -- keys ------------------------------------------------------------------------------------------


def test_the_keys_are_the_documented_table() -> None:
    keys = wire.Keys("lab/arm_1")
    assert keys.table() == {
        "info": "lab/arm_1/_info",
        "server_token": "lab/arm_1/_alive/server",
        "client_tokens": "lab/arm_1/_alive/clients/*",
        "joint_states": "lab/arm_1/joint_states",
        "image": "lab/arm_1/rgb_camera/image_raw",
        "send_goal": "lab/arm_1/safe_move/_action/send_goal",
        "cancel_goal": "lab/arm_1/safe_move/_action/cancel_goal",
        "get_result": "lab/arm_1/safe_move/_action/get_result",
        "feedback": "lab/arm_1/safe_move/_action/feedback",
        "status": "lab/arm_1/safe_move/_action/status",
        "command": "lab/arm_1/command",
        "get_parameters": "lab/arm_1/arm_mover/get_parameters",
        "set_parameters": "lab/arm_1/arm_mover/set_parameters_atomically",
        "parameter_events": "lab/arm_1/parameter_events",
        "sleep": "lab/arm_1/_sim/sleep",
    }
    assert keys.client_token(CLIENT) == f"lab/arm_1/_alive/clients/{CLIENT}"
    assert set(wire.ROS_TYPES) == set(keys.table())


@pytest.mark.parametrize("prefix", ["", "a//b", "a b", "/a", "a/", "a*", 3, None])
def test_a_bad_prefix_is_refused_with_the_rule(prefix: object) -> None:
    with pytest.raises(ValueError, match=r"^prefix must be chunks of letters, digits, '_', '\.' or '-' separated by "
                                         r"'/', e\.g\. 'simple_arm' or 'lab/arm_1', got "):
        wire.Keys(prefix)  # type: ignore[arg-type]


def test_a_good_prefix_is_kept() -> None:
    assert wire.Keys("A-z_0.9/x").prefix == "A-z_0.9/x"


# -- round trips -----------------------------------------------------------------------------------


def test_every_payload_round_trips() -> None:
    assert wire.decode_command(wire.encode_command((1.0, -2.0))) == (1.0, -2.0)
    assert wire.decode_command(wire.encode_command({"j": 0.5})) == {"j": 0.5}
    assert wire.decode_sleep(wire.encode_sleep(seconds=1.5)) == ("seconds", 1.5)
    assert wire.decode_sleep(wire.encode_sleep(until=3.0)) == ("until", 3.0)
    assert wire.decode_stamp(wire.encode_stamp(2.5), "reply") == 2.5
    assert wire.decode_set_parameters(wire.encode_set_parameters({"a": 1.0, "b": (1.0, 2.0)})) == {
        "a": 1.0, "b": (1.0, 2.0)}
    assert wire.decode_goal_ref(wire.encode_goal_ref(GOAL), "get_result") == GOAL
    assert wire.decode_goal_ref(wire.encode_goal_ref(None), "cancel_goal", allow_all=True) is None
    assert wire.decode_cancel_reply(wire.encode_cancel_reply(3, [GOAL], 1.5)) == (3, [GOAL], 1.5)
    assert wire.decode_error(wire.encode_error("Busy", "x" * 5000)) == ("Busy", "x" * 4096)
    assert wire.decode_empty(b'{"v":1}', "get_parameters") is None
    assert wire.decode_goal(wire.encode_goal(GOAL, CLIENT, (0.5, 0.25), True, 1.0)) == wire.SendGoal(
        GOAL, CLIENT, (0.5, 0.25), True, 1.0)
    defaults = wire.decode_goal(payload(goal_id=GOAL, target=[0.5]))
    assert (defaults.client, defaults.clamp, defaults.speed) == (None, True, 1.0)
    assert json.loads(wire.dump({"a": 1})) == {"v": 1, "a": 1} and b" " not in wire.dump({"a": [1, 2]})


def test_an_accepted_goal_round_trips() -> None:
    handle = SimpleNamespace(id=7, requested=(3.0, 0.1), target=(1.5, 0.1), clamped=(True, False), speed=0.5,
                             params=SimpleNamespace(values={"max_velocity": (1.0, 2.0), "goal_tolerance": 0.01}),
                             accepted_at=1.25, planned_duration=2.5)
    accepted = wire.decode_accepted(wire.encode_accepted(GOAL, handle, 1.5), 2)
    assert accepted == wire.Accepted(GOAL, 7, (3.0, 0.1), (1.5, 0.1), (True, False), 0.5,
                                     {"max_velocity": (1.0, 2.0), "goal_tolerance": 0.01}, 1.25, 2.5, 1.5)
    with refused("clamped must be a list of 3 booleans"):
        wire.decode_accepted(wire.encode_accepted(GOAL, handle, 1.5), 3)


def test_a_result_with_and_without_a_lesson_time_round_trips() -> None:
    for lesson in (None, 1.75):
        r = MoveResult(3, GoalStatus.SUCCEEDED, (1.0, 2.0), (1.0, 1.5), (False, True), (1.0, 1.5), 2.0, 1.9, "ok",
                       lesson)
        assert wire.decode_result(wire.encode_result(GOAL, r), 2) == (GOAL, r)


def test_the_info_round_trips() -> None:
    info = wire.Info(1, "0.1.0", "lab/arm", "simple_arm", ("a", "b"), (0.0, 0.5), 0.001, True,
                     {"width": 640, "height": 480}, SPECS, {"info": "lab/arm/_info"}, 2.0)
    assert wire.decode_info(wire.encode_info(info)) == info
    off = wire.Info(1, "0.1.0", "p", "s", ("a",), (0.0,), 0.002, False, None, SPECS, {}, 0.0)
    assert wire.decode_info(wire.encode_info(off)) == off


def test_a_status_round_trips_with_and_without_a_client() -> None:
    goals = [wire.GoalInfo(GOAL, 1, GoalStatus.EXECUTING, 0.5, CLIENT), wire.GoalInfo(GOAL, 2, GoalStatus.ABORTED,
                                                                                    0.75, None)]
    assert wire.decode_status(wire.encode_status(goals, 3.0)) == (3.0, goals)


def test_feedback_round_trips() -> None:
    fb = Feedback(0.5, GoalStatus.EXECUTING, (1.0,), (0.1,), (1.01,), 0.02, 0.4, 0.75)
    assert wire.decode_feedback(wire.encode_feedback(GOAL, fb)) == (GOAL, fb)


def test_error_names() -> None:
    class Mine(ValueError):
        pass

    class Busy(Exception):  # a listed name, but not arm_async's
        pass

    assert wire.error_name(GoalRejected("x")) == "GoalRejected"
    assert wire.error_name(InvalidCommand("x")) == "InvalidCommand"
    assert wire.error_name(Mine("x")) == "ValueError"
    assert wire.error_name(Busy()) == "ArmError"
    assert wire.error_name(RuntimeError()) == "ArmError"
    assert wire.error_name(ProtocolError("x")) == "ProtocolError"


def test_an_error_reply_that_is_not_ours_is_a_protocol_error_showing_it() -> None:
    assert wire.decode_error(b"oops \xff") == (
        "ProtocolError", "the server replied with an error that is not arm_async's: 'oops \ufffd'")
    assert wire.decode_error(payload(error="x" * 65, message="m"))[0] == "ProtocolError"
    assert wire.decode_error(payload(error="x" * 64, message="m")) == ("x" * 64, "m")


# -- refusals: each names what is wrong ----------------------------------------------------------


def test_the_envelope_refusals() -> None:
    with refused("thing: 11 bytes is more than the 10-byte limit"):
        wire.load(b"{" + b" " * 10, "thing", limit=10)
    assert wire.load(b'{"v":1}' + b" " * 3, "thing", limit=10) == {}  # at the limit: accepted
    with refused("thing: the payload is not UTF-8 JSON"):
        wire.load(b"\xff", "thing")
    with refused("thing: NaN is not a JSON number: every number must be finite"):
        wire.load(b'{"v":1,"x":NaN}', "thing", ("x",))
    with refused("thing: must be a JSON object, got list"):
        wire.load(b"[]", "thing")
    with refused("thing: wire version 2 is not spoken here (this side speaks v1)"):
        wire.load(b'{"v":2}', "thing")
    with refused("thing: wire version 1.0 is not spoken here (this side speaks v1)"):
        wire.load(b'{"v":1.0}', "thing")
    with refused("thing: missing field(s) a, b"):
        wire.load(b'{"v":1}', "thing", ("a", "b"), ("c",))
    with refused("thing: unknown field(s) 'd', 'e'; the fields are v, a, c"):
        wire.load(b'{"v":1,"a":1,"d":1,"e":1}', "thing", ("a",), ("c",))
    assert wire.load(b'{"v":1,"a":1,"c":2}', "thing", ("a",), ("c",)) == {"a": 1, "c": 2}
    with pytest.raises(ProtocolError, match=r"^thing: not valid JSON \(Expecting value: line 1 column 1"):
        wire.load(b"", "thing")
    with pytest.raises(ProtocolError, match=r"^cannot encode a non-finite number: Out of range float"):
        wire.dump({"x": float("nan")})


def test_the_value_refusals() -> None:
    with refused("x must be a number, got True"):
        wire.number("x", True)
    with refused("x must be a number, got '1'"):
        wire.number("x", "1")
    with refused("x must be finite, got an integer of 401 digits"):
        wire.number("x", 10**400)
    with refused("x must be finite, got inf"):
        wire.number("x", float("inf"))
    assert wire.number("x", 3) == 3.0 and type(wire.number("x", 3)) is float
    with refused("x must be a list of numbers, got tuple"):
        wire.numbers("x", (1.0,))
    with refused("x must have 2 values, got 1"):
        wire.numbers("x", [1.0], 2)
    with refused("x must have at most 3 values, got 4"):
        wire.numbers("x", [1.0] * 4, limit=3)
    assert wire.numbers("x", [1.0] * 3, limit=3) == (1.0, 1.0, 1.0)
    with refused("x[1] must be a number, got None"):
        wire.numbers("x", [1.0, None])
    with refused("x must be a string of at most 3 characters, got 'abcd'"):
        wire.text("x", "abcd", 3)
    assert wire.text("x", "abc", 3) == "abc"
    with refused("x must be a string of at most 4096 characters, got 5"):
        wire.text("x", 5)
    with refused("x must be 32 lowercase hex digits (a UUID), got '" + GOAL.upper() + "'"):
        wire.ident("x", GOAL.upper())
    with refused("x must be 32 lowercase hex digits (a UUID), got None"):
        wire.ident("x", None)
    with refused("x must be true or false, got 1"):
        wire.flag("x", 1)
    assert wire.flag("x", False) is False


def test_the_message_refusals() -> None:
    with refused("target names 65 joints, more than 64"):
        wire.decode_command(payload(target={f"j{i}": 0.0 for i in range(65)}))
    assert len(wire.decode_command(payload(target={f"j{i}": 0.0 for i in range(64)}))) == 64
    with refused("target['j'] must be a number, got 'x'"):
        wire.decode_command(payload(target={"j": "x"}))
    with refused("target joint name must be a string of at most 256 characters, got '" + "j" * 59):
        wire.decode_command(payload(target={"j" * 257: 0.0}))
    with refused("goal_id must be 32 lowercase hex digits (a UUID), got None"):
        wire.decode_goal_ref(payload(goal_id=None), "get_result")
    with refused("client must be 32 lowercase hex digits (a UUID), got 'me'"):
        wire.decode_goal(payload(goal_id=GOAL, target=[0.0], client="me"))
    with refused("goals_canceling must be a list of goal ids"):
        wire.decode_cancel_reply(payload(return_code=0, goals_canceling="all", stamp=0.0))
    with refused("return_code must be an integer in [0, 3], got 4"):
        wire.decode_cancel_reply(payload(return_code=4, goals_canceling=[], stamp=0.0))
    with refused("revision must be an integer in [0, 9223372036854775808], got -1"):
        wire.decode_parameters(payload(values={}, revision=-1, stamp=0.0))
    with refused("revision must be an integer in [0, 9223372036854775808], got True"):
        wire.decode_parameters(payload(values={}, revision=True, stamp=0.0))
    with refused("values must be an object of parameters"):
        wire.decode_set_parameters(payload(values=[1]))
    with refused("sleep needs exactly one of seconds, until"):
        wire.decode_sleep(payload(seconds=1, until=2))
    with refused("sleep needs exactly one of seconds, until"):
        wire.decode_sleep(payload())
    with refused("joint state name must be a list of 1 to 64 joint names"):
        wire.decode_joint_state(payload(stamp=0, name=[], position=[], velocity=[], effort=[]))
    with refused("joint state name must be a list of 1 to 64 joint names"):
        wire.decode_joint_state(payload(stamp=0, name=["a"] * 65, position=[0] * 65, velocity=[0] * 65,
                                        effort=[0] * 65))
    with refused("effort must have 1 values, got 2"):
        wire.decode_joint_state(payload(stamp=0, name=["a"], position=[0], velocity=[0], effort=[0, 0]))


def _result(**changes: object) -> dict[str, object]:
    r = {"goal_id": 1, "status": "SUCCEEDED", "requested": [0.0], "target": [0.0], "clamped": [False],
         "position": [0.0], "time_elapsed": 1.0, "planned_duration": 1.0, "message": "", "lesson_time_elapsed": None}
    return {**r, **changes}


def test_the_result_status_and_feedback_refusals() -> None:
    with refused("result must be an object"):
        wire.decode_result(payload(goal_id=GOAL, result=[]), 1)
    with refused("result must have exactly the fields goal_id, status, requested, target, clamped, position, "
                 "time_elapsed, planned_duration, message, lesson_time_elapsed"):
        wire.decode_result(payload(goal_id=GOAL, result={**_result(), "extra": 1}), 1)
    with refused("a result's status must be terminal, got EXECUTING"):
        wire.decode_result(payload(goal_id=GOAL, result=_result(status="EXECUTING")), 1)
    with refused("status must be one of " + ", ".join(s.name for s in GoalStatus) + ", got 'DONE'"):
        wire.decode_result(payload(goal_id=GOAL, result=_result(status="DONE")), 1)
    with refused("clamped must be a list of 2 booleans"):
        wire.decode_result(payload(goal_id=GOAL, result=_result()), 2)
    with refused("feedback must be an object with exactly the fields stamp, status, position, velocity, desired, "
                 "tracking_error, progress, time_remaining"):
        wire.decode_feedback(payload(goal_id=GOAL, feedback={}))
    with refused("goals must be a list"):
        wire.decode_status(payload(stamp=0.0, goals={}))
    with refused("each goal of a status must have goal_id, id, status, accepted_at, client"):
        wire.decode_status(payload(stamp=0.0, goals=[{"goal_id": GOAL}]))


def _info(**changes: object) -> bytes:
    body = json.loads(wire.encode_info(wire.Info(1, "0.1.0", "p", "s", ("a",), (0.0,), 0.001, False, None, SPECS,
                                                 {}, 0.0)))
    return json.dumps({**body, **changes}).encode()


def test_the_info_refusals() -> None:
    with refused("the server speaks wire v2 (arm_async 9.0), this client v1: install the same arm_async "
                 "version on both sides"):
        wire.decode_info(_info(wire=2, arm_async="9.0"))
    with refused("info: wire version 2 is not spoken here (this side speaks v1)"):
        wire.decode_info(_info(v=2))  # a version-1 info that a v2 envelope carries
    with refused("joints must be a list of 1 to 64 names"):
        wire.decode_info(_info(joints=[], home=[]))
    with refused("camera must be an object or null"):
        wire.decode_info(_info(camera=[640, 480]))
    with refused("keys must be an object"):
        wire.decode_info(_info(keys=[]))
    with refused("params must be an object of parameter specs"):
        wire.decode_info(_info(params={}))
    spec = "the spec of 'x' must have default, unit, low, high, doc, per_joint (and may have source, highs)"
    with refused(spec):
        wire.decode_info(_info(params={"x": {"default": 1}}))
    with refused(spec):  # a key beyond the optional source and highs
        wire.decode_info(_info(params={"x": {"default": 1, "unit": "s", "low": 0, "high": 2, "doc": "d",
                                              "per_joint": False, "extra": 1}}))
    with refused("info: not valid JSON (Expecting value: line 1 column 1 (char 0))"):
        wire.decode_info(b"")


def test_frame_refusals() -> None:
    image = np.zeros((2, 3, 3), np.uint8)
    good = bytes(wire.encode_frame(Frame(1.0, 5, image)))
    header = list(wire.FRAME_HEADER.unpack_from(good))

    def frame(**fields: object) -> bytes:
        names = ("magic", "version", "encoding", "reserved", "h", "w", "step", "seq", "stamp")
        values = [fields.get(n, v) for n, v in zip(names, header, strict=True)]
        return wire.FRAME_HEADER.pack(*values) + good[36:]

    with refused("frame: encoding 2, 3x2, step 9 is not an RGB8 image"):
        wire.decode_frame(frame(encoding=2))
    with refused("frame: encoding 1, 3x2, step 10 is not an RGB8 image"):
        wire.decode_frame(frame(step=10))
    with refused("frame: encoding 1, 3x0, step 9 is not an RGB8 image"):
        wire.decode_frame(frame(h=0))
    with refused("frame: encoding 1, 4097x2, step 12291 is not an RGB8 image"):
        wire.decode_frame(frame(w=4097, step=4097 * 3))
    with refused("frame: the stamp is not finite"):
        wire.decode_frame(frame(stamp=float("nan")))
    with refused("frame: 54 bytes for a 3x2 RGB8 image (expected 54)".replace("54 bytes", "55 bytes")):
        wire.decode_frame(good + b"\0")
    with refused("frame: wire version 2 is not spoken here (this side speaks v1)"):
        wire.decode_frame(frame(version=2))
    with refused("frame: bad magic b'XXXX' (expected b'AAFR')"):
        wire.decode_frame(frame(magic=b"XXXX"))
    with refused(f"frame: 35 bytes is not a frame (header 36 bytes, at most {wire.MAX_FRAME})"):
        wire.decode_frame(good[:35])
    with refused("a frame must be an RGB8 array (h, w, 3) of uint8, got float64 (2, 3, 3)"):
        wire.encode_frame(Frame(1.0, 5, np.zeros((2, 3, 3))))
    with refused("a frame must be an RGB8 array (h, w, 3) of uint8, got uint8 (2, 3, 4)"):
        wire.encode_frame(Frame(1.0, 5, np.zeros((2, 3, 4), np.uint8)))
    with refused("a frame must be an RGB8 array (h, w, 3) of uint8, got uint8 (2, 9)"):
        wire.encode_frame(Frame(1.0, 5, np.zeros((2, 9), np.uint8)))
    decoded = wire.decode_frame(good)
    assert (decoded.stamp, decoded.seq, decoded.image.shape) == (1.0, 5, (2, 3, 3))
    assert wire.FRAME_HEADER.unpack_from(good)[:7] == (b"AAFR", 1, 1, 0, 2, 3, 9)
    small = bytearray(10)
    assert len(wire.encode_frame(Frame(1.0, 5, image), small)) == 36 + 18  # a buffer of another size: a new one
