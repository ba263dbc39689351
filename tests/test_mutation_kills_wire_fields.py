"""The wire (docs/wire.md), field by field: each decoder refuses a bad value of each field with a
message that names that field and the payload (so a peer can tell what it sent wrong), and accepts
each size bound itself. Written for the mutants of ``arm_async/remote/wire.py`` that the first
mutmut run left alive (the field names and bounds of frames, joint states, cancel replies,
results and feedback).
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from arm_async import Feedback, Frame, GoalStatus, JointState, MoveResult
from arm_async.remote import ProtocolError, wire

GOAL = "0123456789abcdef0123456789abcdef"


def refused(pattern: str):
    return pytest.raises(ProtocolError, match=pattern)


def body(payload: bytes) -> dict:
    return json.loads(payload)


def again(obj: dict) -> bytes:
    return json.dumps(obj).encode()


# -- frames ----------------------------------------------------------------------------------------


def frame_of(h: int, w: int) -> bytes:
    return wire.FRAME_HEADER.pack(wire.FRAME_MAGIC, 1, 1, 0, h, w, w * 3, 7, 2.5) + bytes(h * w * 3)


@pytest.mark.parametrize("h, w", [(1, 1), (4096, 1), (1, 4096)])
def test_a_frame_of_1_to_4096_rows_and_columns_is_read(h: int, w: int) -> None:
    f = wire.decode_frame(frame_of(h, w))
    assert f.image.shape == (h, w, 3) and (f.seq, f.stamp) == (7, 2.5)
    assert not f.image.flags.writeable
    with pytest.raises(ValueError):
        f.image[0, 0, 0] = 1


@pytest.mark.parametrize("h, w", [(0, 1), (1, 0), (4097, 1), (1, 4097)])
def test_a_frame_outside_1_to_4096_is_refused(h: int, w: int) -> None:
    with refused(rf"^frame: encoding 1, {w}x{h}, step {w * 3} is not an RGB8 image$"):
        wire.decode_frame(frame_of(h, w))


def test_the_largest_frame_4096_by_4096_is_read() -> None:
    """``MAX_FRAME`` is the size of a 4096 x 4096 RGB8 frame with its header: that frame is read."""
    f = wire.decode_frame(frame_of(4096, 4096))
    assert f.image.shape == (4096, 4096, 3) and len(frame_of(4096, 4096)) == wire.MAX_FRAME


def test_a_frame_decoded_from_a_writable_buffer_is_read_only_all_the_same() -> None:
    """The image is a view of the payload: from a bytearray too, nobody may write through it."""
    f = wire.decode_frame(bytearray(frame_of(2, 3)))
    assert not f.image.flags.writeable
    with pytest.raises(ValueError):
        f.image[0, 0, 0] = 1


def test_a_frame_round_trips_into_a_reused_buffer() -> None:
    image = np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3)
    buffer = bytearray(36 + 18)
    out = wire.encode_frame(Frame(1.5, 9, image), buffer)
    assert out is buffer
    f = wire.decode_frame(bytes(out))
    assert (f.image == image).all() and (f.stamp, f.seq) == (1.5, 9)


# -- joint states ----------------------------------------------------------------------------------


def joint_state(n: int = 2, **changes: object) -> bytes:
    s = JointState(1.0, tuple(f"j{i}" for i in range(n)), (0.0,) * n, (0.0,) * n, (0.0,) * n)
    return again({**body(wire.encode_joint_state(s)), **changes})


def test_a_joint_state_of_1_to_64_joints_with_names_up_to_256_characters_is_read() -> None:
    assert len(wire.decode_joint_state(joint_state(64)).name) == 64
    assert wire.decode_joint_state(joint_state(1)).name == ("j0",)
    long = "x" * 256
    assert wire.decode_joint_state(joint_state(1, name=[long])).name == (long,)


@pytest.mark.parametrize("names", [[], [f"j{i}" for i in range(65)], "j0", None])
def test_a_joint_state_with_0_or_more_than_64_names_is_refused(names: object) -> None:
    n = len(names) if isinstance(names, list) else 1
    bad = again({**body(joint_state(max(n, 1))), "name": names})
    with refused(r"^joint state name must be a list of 1 to 64 joint names$"):
        wire.decode_joint_state(bad)


@pytest.mark.parametrize("field, value, pattern", [
    ("stamp", "x", r"^stamp must be a number, got 'x'$"),
    ("name", ["x" * 257, "b"], r"^name must be a string of at most 256 characters"),
    ("position", [0.0], r"^position must have 2 values, got 1$"),
    ("velocity", [0.0, "v"], r"^velocity\[1\] must be a number, got 'v'$"),
    ("velocity", [0.0, 0.0, 0.0], r"^velocity must have 2 values, got 3$"),
    ("velocity", [0.0], r"^velocity must have 2 values, got 1$"),
    ("effort", [0.0, 0.0, 0.0], r"^effort must have 2 values, got 3$"),
])
def test_a_joint_state_names_its_bad_field(field: str, value: object, pattern: str) -> None:
    with refused(pattern):
        wire.decode_joint_state(joint_state(2, **{field: value}))


def test_a_joint_state_payload_is_named() -> None:
    obj = body(joint_state())
    del obj["effort"]
    with refused(r"^joint state: missing field\(s\) effort$"):
        wire.decode_joint_state(again(obj))


# -- cancel replies --------------------------------------------------------------------------------


def test_a_cancel_reply_of_as_many_goals_as_fit_in_64_kib_is_read_and_a_non_list_refused() -> None:
    # 4096 ids would take 143 KB: past load's 64 KiB limit before the list bound is reached
    ids = [f"{i:032x}" for i in range(1800)]
    assert wire.decode_cancel_reply(wire.encode_cancel_reply(1, ids, 2.0)) == (1, ids, 2.0)
    with refused(r"^goals_canceling must be a list of goal ids$"):
        wire.decode_cancel_reply(again({**body(wire.encode_cancel_reply(1, [], 2.0)), "goals_canceling": GOAL}))


@pytest.mark.parametrize("field, value, pattern", [
    ("goals_canceling", ["nope"], r"^goal_id must be 32 lowercase hex digits \(a UUID\), got 'nope'$"),
    ("stamp", None, r"^stamp must be a number, got None$"),
    ("return_code", 4, r"^return_code must be an integer in \[0, 3\], got 4$"),
])
def test_a_cancel_reply_names_its_bad_field(field: str, value: object, pattern: str) -> None:
    good = body(wire.encode_cancel_reply(0, [GOAL], 1.0))
    with refused(pattern):
        wire.decode_cancel_reply(again({**good, field: value}))
    del good["stamp"]
    with refused(r"^cancel_goal reply: missing field\(s\) stamp$"):
        wire.decode_cancel_reply(again(good))


# -- results ---------------------------------------------------------------------------------------

RESULT = MoveResult(3, GoalStatus.SUCCEEDED, (1.0, 2.0), (1.0, 1.5), (False, True), (1.0, 1.5), 2.0, 1.9, "ok", 1.25)


def result(**changes: object) -> bytes:
    obj = body(wire.encode_result(GOAL, RESULT))
    obj["result"] = {**obj["result"], **changes}
    return again(obj)


@pytest.mark.parametrize("field, value, pattern", [
    ("goal_id", "x", r"^result goal_id must be an integer"),
    ("requested", [1.0], r"^requested must have 2 values, got 1$"),
    ("target", [1.0], r"^target must have 2 values, got 1$"),
    ("target", [1.0, "t"], r"^target\[1\] must be a number, got 't'$"),
    ("clamped", [False, 1], r"^clamped must be true or false, got 1$"),
    ("position", [1.0, 2.0, 3.0], r"^position must have 2 values, got 3$"),
    ("time_elapsed", "x", r"^time_elapsed must be a number, got 'x'$"),
    ("planned_duration", None, r"^planned_duration must be a number, got None$"),
    ("message", "m" * 4097, r"^message must be a string of at most 4096 characters"),
    ("lesson_time_elapsed", "x", r"^lesson_time_elapsed must be a number, got 'x'$"),
    ("status", 3, r"^status must be one of "),
])
def test_a_result_names_its_bad_field(field: str, value: object, pattern: str) -> None:
    with refused(pattern):
        wire.decode_result(result(**{field: value}), 2)


def test_a_result_payload_and_goal_id_are_named() -> None:
    assert wire.decode_result(result(), 2) == (GOAL, RESULT)
    obj = body(result())
    obj["goal_id"] = "x"
    with refused(r"^goal_id must be 32 lowercase hex digits"):
        wire.decode_result(again(obj), 2)
    del obj["result"]
    with refused(r"^get_result reply: missing field\(s\) result$"):
        wire.decode_result(again(obj), 2)
    for status in GoalStatus:
        if status.terminal:
            assert wire.decode_result(result(status=status.name), 2)[1].status is status
        else:
            with refused(rf"^a result's status must be terminal, got {status.name}$"):
                wire.decode_result(result(status=status.name), 2)


# -- feedback --------------------------------------------------------------------------------------

FEEDBACK = Feedback(1.0, GoalStatus.EXECUTING, (0.5, 0.25), (0.1, 0.2), (0.5, 0.3), 0.05, 0.5, 1.0)


def feedback(**changes: object) -> bytes:
    obj = body(wire.encode_feedback(GOAL, FEEDBACK))
    obj["feedback"] = {**obj["feedback"], **changes}
    return again(obj)


@pytest.mark.parametrize("field, value, pattern", [
    ("stamp", "x", r"^stamp must be a number, got 'x'$"),
    ("status", "NOPE", r"^status must be one of .*, got 'NOPE'$"),
    ("position", "p", r"^position must be a list of numbers, got str$"),
    ("position", [0.0] * 65, r"^position must have at most 64 values, got 65$"),
    ("velocity", [0.0], r"^velocity must have 2 values, got 1$"),
    ("desired", [0.0, None], r"^desired\[1\] must be a number, got None$"),
    ("desired", [0.0, 0.0, 0.0], r"^desired must have 2 values, got 3$"),
    ("tracking_error", "e", r"^tracking_error must be a number, got 'e'$"),
    ("progress", None, r"^progress must be a number, got None$"),
    ("time_remaining", [], r"^time_remaining must be a number, got \[\]$"),
])
def test_feedback_names_its_bad_field(field: str, value: object, pattern: str) -> None:
    with refused(pattern):
        wire.decode_feedback(feedback(**{field: value}))


def test_a_feedback_payload_and_goal_id_are_named() -> None:
    assert wire.decode_feedback(feedback()) == (GOAL, FEEDBACK)
    assert wire.decode_feedback(feedback(position=[0.0] * 64, velocity=[0.0] * 64, desired=[0.0] * 64))
    obj = body(feedback())
    obj["goal_id"] = 3
    with refused(r"^goal_id must be 32 lowercase hex digits \(a UUID\), got 3$"):
        wire.decode_feedback(again(obj))
    del obj["feedback"]
    with refused(re.escape("feedback: missing field(s) feedback") + "$"):
        wire.decode_feedback(again(obj))


# -- status and goals ------------------------------------------------------------------------------

CLIENT = "fedcba9876543210fedcba9876543210"


def status(**changes: object) -> bytes:
    info = wire.GoalInfo(GOAL, 4, GoalStatus.EXECUTING, 1.5, CLIENT)
    obj = body(wire.encode_status([info], 2.0))
    obj["goals"][0] = {**obj["goals"][0], **changes}
    return again(obj)


@pytest.mark.parametrize("field, value, pattern", [
    ("goal_id", "g", r"^goal_id must be 32 lowercase hex digits \(a UUID\), got 'g'$"),
    ("id", "i", r"^id must be an integer"),
    ("status", "NOPE", r"^status must be one of .*, got 'NOPE'$"),
    ("accepted_at", "a", r"^accepted_at must be a number, got 'a'$"),
    ("client", "c", r"^client must be 32 lowercase hex digits \(a UUID\), got 'c'$"),
])
def test_a_status_names_its_bad_field(field: str, value: object, pattern: str) -> None:
    assert wire.decode_status(status()) == (2.0, [wire.GoalInfo(GOAL, 4, GoalStatus.EXECUTING, 1.5, CLIENT)])
    with refused(pattern):
        wire.decode_status(status(**{field: value}))


def test_a_status_payload_and_its_stamp_are_named() -> None:
    obj = body(status())
    obj["stamp"] = "s"
    with refused(r"^stamp must be a number, got 's'$"):
        wire.decode_status(again(obj))
    with refused(r"^status: \d+ bytes is more than the 65536-byte limit$"):
        wire.decode_status(again({**obj, "goals": [obj["goals"][0]] * 1000}))


def test_a_goal_names_a_bad_speed() -> None:
    good = {"v": 1, "goal_id": GOAL, "target": [0.1, 0.2]}
    assert wire.decode_goal(again({**good, "speed": 0.5})).speed == 0.5
    with refused(r"^speed must be a number, got 'fast'$"):
        wire.decode_goal(again({**good, "speed": "fast"}))


# -- sleep and stamps ------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["seconds", "until"])
def test_a_sleep_names_its_bad_value(kind: str) -> None:
    assert wire.decode_sleep(again({"v": 1, kind: 0.5})) == (kind, 0.5)
    with refused(rf"^{kind} must be a number, got 'x'$"):
        wire.decode_sleep(again({"v": 1, kind: "x"}))


def test_a_stamp_reply_names_its_bad_stamp_and_what_it_replies_to() -> None:
    assert wire.decode_stamp(wire.encode_stamp(1.5), "sleep reply") == 1.5
    with refused(r"^stamp must be a number, got 'x'$"):
        wire.decode_stamp(again({"v": 1, "stamp": "x"}), "sleep reply")
    with refused(r"^command reply: missing field\(s\) stamp$"):
        wire.decode_stamp(again({"v": 1}), "command reply")


def test_a_cancel_reply_and_a_status_take_4096_entries_and_refuse_4097() -> None:
    """The list bound is checked before any entry: 4096 entries reach the entries' own check (here
    each is refused for what it is), 4097 are refused as a list (small entries fit in 64 KiB)."""
    cancel = {"return_code": 0, "stamp": 0.0}
    with refused(r"^goal_id must be 32 lowercase hex digits \(a UUID\), got 0$"):
        wire.decode_cancel_reply(again({"v": 1, **cancel, "goals_canceling": [0] * 4096}))
    with refused(r"^goals_canceling must be a list of goal ids$"):
        wire.decode_cancel_reply(again({"v": 1, **cancel, "goals_canceling": [0] * 4097}))
    with refused(r"^each goal of a status must have goal_id, id, status, accepted_at, client$"):
        wire.decode_status(again({"v": 1, "stamp": 0.0, "goals": [0] * 4096}))
    with refused(r"^goals must be a list$"):
        wire.decode_status(again({"v": 1, "stamp": 0.0, "goals": [0] * 4097}))
