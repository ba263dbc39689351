"""Across processes: a served arm publishes and renders only for subscribers that exist.

The server runs in its own process (``remote_server_child.py``: realtime, a 10 Hz camera) and
answers each question with its arm's time, the arm's own count of rendered images and the
server's publication counts. This process subscribes with a bare Zenoh session, so each topic has
exactly the subscribers the test declares; ``arm-async echo --once`` is the user's own way in.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from remote_helpers import child, endpoint, zenoh

from arm_async.remote import _zenoh, wire

SERVER = str(Path(__file__).with_name("remote_server_child.py"))
ARM_ASYNC = str(Path(sys.executable).with_name("arm-async"))
PERIOD = 0.1  # the child's camera period [s of sim time]
KEYS = wire.Keys("simple_arm")


def ask(proc: subprocess.Popen[str]) -> dict[str, Any]:
    assert proc.stdin is not None and proc.stdout is not None
    proc.stdin.write("?\n")
    proc.stdin.flush()
    line = proc.stdout.readline()
    assert line, proc.stderr.read() if proc.stderr else "the server exited"
    return json.loads(line)


def wait_for(predicate: Callable[[], bool], within: float = 10.0) -> None:
    deadline = time.monotonic() + within
    while not predicate():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.02)


@pytest.fixture
def server() -> Iterator[tuple[subprocess.Popen[str], str]]:
    ep = endpoint()
    with child(SERVER, ep) as proc:
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == "ready", proc.stderr.read() if proc.stderr else ""
        yield proc, ep


@pytest.fixture
def session(server: tuple[subprocess.Popen[str], str]) -> Iterator[Any]:
    s = zenoh.open(_zenoh.session_config("client", connect=[server[1]]))
    try:
        yield s
    finally:
        s.close()


def settled_count(proc: subprocess.Popen[str], key: str, after: float) -> tuple[int, dict[str, Any]]:
    """How much ``key`` grew over ``after`` s of wall time that began at this question."""
    first = ask(proc)
    time.sleep(after)
    last = ask(proc)
    return last[key] - first[key], last


def test_the_camera_renders_only_while_a_remote_process_reads_its_frames(server, session) -> None:
    proc, ep = server
    time.sleep(0.5)
    before = ask(proc)
    assert before["time"] >= 0.4  # five camera periods ran by
    assert before["frames_rendered"] == 0 and before["frames"] == 0  # nobody reads frames: nothing is drawn
    assert before["joint_states"] == 0  # nor published

    frames: list[bytes] = []
    sub = session.declare_subscriber(KEYS.image, lambda sample: frames.append(sample.payload.to_bytes()))
    wait_for(lambda: len(frames) >= 5)
    reading = ask(proc)
    assert reading["frames_rendered"] >= 5 and reading["frames"] >= 5
    assert [wire.decode_frame(f).image.shape for f in frames[:5]] == [(48, 64, 3)] * 5
    assert reading["joint_states"] == 0  # only frames have a subscriber
    sub.undeclare()
    left = ask(proc)  # the subscriber has left
    time.sleep(6 * PERIOD)
    later = ask(proc)
    assert later["time"] - left["time"] >= 5 * PERIOD  # a camera still on would have drawn 5 more
    # Within one camera period of leaving: at most the image being drawn as it left and the one
    # handed to the renderer at the first camera tick after, which delivers the image that tells
    # the server nobody reads any more.
    assert later["frames_rendered"] - left["frames_rendered"] <= 2
    grew, _ = settled_count(proc, "frames_rendered", 3 * PERIOD)
    assert grew == 0  # and it stays stopped

    # The user's way: one frame, and the camera stops again once the process has gone.
    out = subprocess.run([ARM_ASYNC, "echo", "rgb_camera/image_raw", "--once", "--connect", ep],
                         capture_output=True, text=True, timeout=60, check=False)
    assert out.returncode == 0 and "Traceback" not in out.stderr, out.stderr
    after_echo = ask(proc)
    assert after_echo["frames_rendered"] > later["frames_rendered"]  # it rendered for echo
    time.sleep(2 * PERIOD)
    grew, _ = settled_count(proc, "frames_rendered", 5 * PERIOD)
    assert grew == 0
    # ``list`` names the frames' key of an arm with a camera (and only then: see test_remote_cli)
    out = subprocess.run([ARM_ASYNC, "list", "--connect", ep], capture_output=True, text=True, timeout=60, check=False)
    assert out.returncode == 0 and "rgb_camera/image_raw" in out.stdout, out.stdout + out.stderr


def test_joint_states_and_feedback_are_published_only_to_subscribers(server, session) -> None:
    proc, _ = server
    time.sleep(0.3)
    assert ask(proc)["joint_states"] == 0
    states: list[bytes] = []
    sub = session.declare_subscriber(KEYS.joint_states, lambda sample: states.append(sample.payload.to_bytes()))
    wait_for(lambda: len(states) >= 5)
    assert ask(proc)["joint_states"] >= 5
    assert wire.decode_joint_state(states[0]).position is not None
    sub.undeclare()
    time.sleep(0.1)
    grew, _ = settled_count(proc, "joint_states", 0.3)  # 15 states at 50 Hz had they been published
    assert grew == 0

    # A goal sent over the wire with nobody subscribed to feedback: it runs, no feedback goes out.
    goal = uuid.uuid4().hex
    replies = list(session.get(KEYS.send_goal, payload=wire.encode_goal(goal, None, (0.3, 0.3), True, 1.0)))
    assert replies and replies[0].ok is not None, "the goal was not accepted"
    results = list(session.get(KEYS.get_result, payload=wire.encode_goal_ref(goal), timeout=30.0))
    _, result = wire.decode_result(results[0].ok.payload.to_bytes(), 2)
    assert result.status.name == "SUCCEEDED"
    assert ask(proc)["feedback"] == 0
