"""The wire: every payload round-trips, frames are one copy, and a table of malformed payloads sent
straight through Zenoh each gets its error reply and disturbs nothing."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from remote_helpers import served, zenoh  # noqa: F401 - skips without eclipse-zenoh

from arm_async import Feedback, Frame, GoalStatus, JointState, MoveResult
from arm_async.remote import ProtocolError, wire
from arm_async.remote._zenoh import LoopHandoff, get, open_session, session_config

pytestmark = pytest.mark.anyio

GOAL = "0123456789abcdef0123456789abcdef"


def test_payloads_round_trip() -> None:
    s = JointState(1.25, ("a", "b"), (0.1, -0.2), (0.0, 1e-7), (3.0, -4.5))
    assert wire.decode_joint_state(wire.encode_joint_state(s)) == s
    fb = Feedback(0.5, GoalStatus.CANCELING, (1.0, 2.0), (0.1, 0.2), (1.01, 2.02), 0.02, 0.4, 0.75)
    assert wire.decode_feedback(wire.encode_feedback(GOAL, fb)) == (GOAL, fb)
    r = MoveResult(3, GoalStatus.PREEMPTED, (1.0, 2.0), (1.0, 1.57), (False, True), (0.5, 0.6), 0.8, 2.2,
                   "preempted by goal #4", None)
    assert wire.decode_result(wire.encode_result(GOAL, r), 2) == (GOAL, r)
    assert wire.decode_goal(wire.encode_goal(GOAL, None, {"joint_2": 0.5}, False, 0.5)) == wire.SendGoal(
        GOAL, None, {"joint_2": 0.5}, False, 0.5)
    assert wire.decode_parameters(wire.encode_parameters({"x": 1.0, "v": (1.0, 2.0)}, 7, 0.1)) == (
        {"x": 1.0, "v": (1.0, 2.0)}, 7, 0.1)
    info = [wire.GoalInfo(GOAL, 3, GoalStatus.EXECUTING, 0.5, None)]
    assert wire.decode_status(wire.encode_status(info, 1.0)) == (1.0, info)
    assert json.loads(wire.encode_stamp(2.5)) == {"v": 1, "stamp": 2.5}


def test_a_frame_is_a_36_byte_header_and_the_raw_rows_read_without_a_copy() -> None:
    image = np.arange(4 * 5 * 3, dtype=np.uint8).reshape(4, 5, 3)
    payload = bytes(wire.encode_frame(Frame(1.5, 45, image)))
    assert wire.FRAME_HEADER.size == 36 and len(payload) == 36 + image.nbytes
    assert payload[:4] == b"AAFR" and payload[36:] == image.tobytes()
    frame = wire.decode_frame(payload)
    assert (frame.stamp, frame.seq, frame.width, frame.height) == (1.5, 45, 5, 4)
    assert np.array_equal(frame.image, image) and not frame.image.flags.writeable
    assert frame.image.base is not None  # a view of the payload, not a copy
    buffer = wire.encode_frame(Frame(1.5, 45, image))
    assert wire.encode_frame(Frame(2.0, 46, image), buffer) is buffer  # the sender reuses its buffer
    for bad, why in [(payload[:-1], "bytes for a 5x4"), (b"XXXX" + payload[4:], "magic"),
                     (payload[:4] + b"\x02" + payload[5:], "version 2"), (payload[:20], "not a frame")]:
        with pytest.raises(ProtocolError, match=why):
            wire.decode_frame(bad)


def test_a_server_of_another_wire_version_is_refused_naming_both() -> None:
    other = json.dumps({"v": 2, "wire": 2, "arm_async": "9.0"}).encode()
    with pytest.raises(ProtocolError, match="speaks wire v2 .*this client v1"):
        wire.decode_info(other)


def _goal(**fields) -> bytes:
    return json.dumps({"v": 1, "goal_id": GOAL, "target": [0.1, 0.1], **fields}).encode()


#: (key name, payload, error name, message pattern): none of them may change anything.
MALFORMED = [
    ("send_goal", b"", "ProtocolError", "not valid JSON"),
    ("send_goal", b"\xff\xfe{}", "ProtocolError", "not UTF-8"),
    ("send_goal", b" " * (wire.MAX_REQUEST + 1), "ProtocolError", "65537 bytes is more than"),
    ("send_goal", b"[1, 2]", "ProtocolError", "must be a JSON object, got list"),
    ("send_goal", b"[" * 60000, "ProtocolError", "not valid JSON"),
    ("send_goal", json.dumps({"goal_id": GOAL, "target": [0, 0]}).encode(), "ProtocolError", "wire version None"),
    ("send_goal", _goal(v=2), "ProtocolError", "wire version 2"),
    ("send_goal", _goal(v=True), "ProtocolError", "wire version True"),
    ("send_goal", _goal(extra=1), "ProtocolError", "unknown field"),
    ("send_goal", b'{"v":1,"goal_id":"' + GOAL.encode() + b'"}', "ProtocolError", "missing field.*target"),
    ("send_goal", b'{"v":1,"goal_id":"' + GOAL.encode() + b'","target":[NaN,0]}', "ProtocolError", "not a JSON number"),
    ("send_goal", b'{"v":1,"goal_id":"' + GOAL.encode() + b'","target":[1e999,0]}', "ProtocolError", "finite"),
    ("send_goal", _goal(target=[10**400, 0]), "ProtocolError", "integer of 401 digits"),
    ("send_goal", _goal(target=["1.0", 0]), "ProtocolError", "must be a number"),
    ("send_goal", _goal(target=[True, 0]), "ProtocolError", "must be a number"),
    ("send_goal", _goal(target=[0.1] * 65), "ProtocolError", "at most 64"),
    ("send_goal", _goal(target="up"), "ProtocolError", "list of numbers"),
    ("send_goal", _goal(goal_id="xyz"), "ProtocolError", "32 lowercase hex"),
    ("send_goal", _goal(speed="fast"), "ProtocolError", "speed must be a number"),
    ("send_goal", _goal(clamp="yes"), "ProtocolError", "clamp must be true or false"),
    ("send_goal", _goal(client="me"), "ProtocolError", "client must be 32"),
    ("send_goal", _goal(target=[0.1, 0.1, 0.1]), "GoalRejected", "takes 2 joint angles"),
    ("send_goal", _goal(target=[2000.0, 0]), "GoalRejected", r"joint_1 must be finite and in \[-1000, 1000\]"),
    ("send_goal", _goal(target={"elbow": 1}), "GoalRejected", "unknown joint 'elbow'"),
    ("send_goal", _goal(speed=0), "GoalRejected", r"speed must be finite and in \(0, 1\]"),
    ("send_goal", _goal(speed=1.5), "GoalRejected", "speed must be"),
    ("cancel_goal", b'{"v":1,"goal_id":"nothex"}', "ProtocolError", "32 lowercase hex"),
    ("cancel_goal", b'{"v":1}', "ProtocolError", "missing field"),
    ("get_result", b'{"v":1,"goal_id":"' + GOAL.encode() + b'"}', "UnknownGoal", "no goal"),
    ("command", b'{"v":1,"target":[NaN,0]}', "ProtocolError", "not a JSON number"),
    ("command", b'{"v":1,"target":[1,2,3]}', "InvalidCommand", "takes 2 joint angles"),
    ("command", b'{"v":1,"target":[5000,0]}', "InvalidCommand", "must be finite and in"),
    ("command", b'{"v":1,"target":{"joint_9":1}}', "InvalidCommand", "unknown joint"),
    ("set_parameters", b'{"v":1,"values":{"max_velocity":7}}', "ParameterError", r"max_velocity must be .*\[0.01, 1\]"),
    ("set_parameters", b'{"v":1,"values":{"nope":1}}', "ParameterError", "unknown parameter 'nope'"),
    ("set_parameters", b'{"v":1,"values":{"max_velocity":[1,1,1]}}', "ParameterError", "list of 2"),
    ("set_parameters", b'{"v":1,"values":{"min_joint_1_angle":3,"max_joint_1_angle":1}}', "ParameterError",
     "must be <="),
    ("set_parameters", b'{"v":1,"values":[1]}', "ProtocolError", "object of parameters"),
    ("set_parameters", b'{"v":1,"values":{"max_jerk":"high"}}', "ProtocolError", "must be a number"),
    ("get_parameters", b'{"v":1,"all":true}', "ProtocolError", "unknown field"),
    ("sleep", b'{"v":1,"seconds":-1}', "ValueError", "seconds must be finite and in"),
    ("sleep", b'{"v":1,"seconds":1,"until":2}', "ProtocolError", "exactly one"),
]


@pytest.mark.parametrize("anyio_backend", ["asyncio", "trio"])
async def test_malformed_payloads_get_an_error_reply_and_disturb_nothing() -> None:
    async with served() as (arm, server):
        handle = await arm.start_move(1.0, 1.0)
        planned = handle.planned_duration
        params = dict(arm.params)
        session = open_session(session_config("client", connect=[server.endpoints[0]]), RuntimeError)
        try:
            bridge = LoopHandoff()
            for name, payload, error, pattern in MALFORMED:
                pending = get(session, bridge, getattr(server.keys, name), payload, 5.0)
                await pending.done.wait()
                assert len(pending.replies) == 1, (name, payload[:60])
                ok, data = pending.replies[0]
                assert not ok, (name, payload[:60], data)
                got, message = wire.decode_error(data)
                assert got == error, (name, payload[:60], got, message)
                assert re.search(pattern, message), (pattern, message)
            pending = get(session, bridge, server.keys.prefix + "/**", b"", 5.0)  # a glob reaches every queryable
            await pending.done.wait()
            assert len(pending.replies) == 8 and sum(ok for ok, _ in pending.replies) == 1  # only _info says yes
            assert {wire.decode_error(data)[0] for ok, data in pending.replies if not ok} == {"ProtocolError"}
            assert handle.status is GoalStatus.EXECUTING  # nothing preempted or canceled it
            pending = get(session, bridge, server.keys.info, b"", 5.0)  # still serving
            await pending.done.wait()
            assert wire.decode_info(pending.replies[0][1]).joints == arm.joint_names
        finally:
            session.close()
        result = await handle.wait()
        assert result.status is GoalStatus.SUCCEEDED and result.planned_duration == planned
        assert dict(arm.params) == params
        assert server.statistics().bad_requests == sum(1 for row in MALFORMED if row[2] == "ProtocolError") + 7


@pytest.mark.parametrize("anyio_backend", ["asyncio", "trio"])
async def test_requests_apply_in_the_order_they_were_sent() -> None:
    """A goal, then at once a tighter zone, from one session: the goal obeys the zone it was sent under."""
    async with served() as (_arm, server):
        session = open_session(session_config("client", connect=[server.endpoints[0]]), RuntimeError)
        try:
            bridge = LoopHandoff()
            answered: list[str] = []
            goal = get(session, bridge, server.keys.send_goal, _goal(target=[1.0, 1.0]), 5.0,
                       lambda _: answered.append("goal"))
            zone = get(session, bridge, server.keys.set_parameters, b'{"v":1,"values":{"max_joint_1_angle":0.5}}', 5.0,
                       lambda _: answered.append("zone"))
            await goal.done.wait()
            await zone.done.wait()
            # One at a time, in arrival order: the zone change waited for the goal's acceptance (the next
            # tick boundary) although it needs no tick itself.
            assert answered == ["goal", "zone"]
            accepted = wire.decode_accepted(goal.replies[0][1], 2)
            assert accepted.target == (1.0, 1.0) and accepted.params["max_joint_1_angle"] == pytest.approx(6.2832, 1e-4)
            assert wire.decode_parameters(zone.replies[0][1])[0]["max_joint_1_angle"] == 0.5
        finally:
            session.close()
