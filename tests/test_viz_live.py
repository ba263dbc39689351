"""The live view, driven as the Foxglove app drives it: a WebSocket client of the Foxglove protocol."""

from __future__ import annotations

import asyncio
import io
import json
import struct
import subprocess
import sys
import threading

import numpy as np
import pytest

pytest.importorskip("foxglove", reason="the viz extra (foxglove-sdk) is not installed")
pytest.importorskip("websockets", reason="the viz extra (websockets) is not installed")
pytest.importorskip("mcap_protobuf", reason="the viz extra (mcap-protobuf-support) is not installed")

import anyio
from PIL import Image

from arm_async import open_arm
from arm_async.viz import foxglove
from arm_async.viz.wsclient import Client, connect, op_is

PARAMS = {"max_joint_1_angle": 1.57, "max_joint_2_angle": 1.57}


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"  # the websockets client runs on asyncio; the trio test below runs it on a thread


def payload(m: dict) -> dict:
    """A service response's JSON payload, or the failure's message."""
    if m["op"] == "serviceCallFailure":
        return {"failure": m["message"]}
    return json.loads(m["payload"])


async def open_client(ws, control: bool = True) -> Client:
    client = Client(ws)
    info = await client.expect(op_is("serverInfo"))
    assert {"parameters", "time"} <= set(info["capabilities"])
    if control:
        assert "services" in info["capabilities"]
        await client.expect(op_is("advertiseServices"))
    return client


@pytest.mark.anyio
async def test_subscribe_call_safe_move_and_set_a_parameter() -> None:
    async with open_arm(camera=True, params=PARAMS) as arm, foxglove(arm, port=0, control=True) as live:
        assert live.url.startswith("ws://127.0.0.1:") and live.port > 0
        async with connect(live.url) as ws:
            client = await open_client(ws)
            await client.subscribe("/joint_states", "/rgb_camera/image_raw/compressed", "/scene", "/tf",
                                   "/arm_mover/safe_move/status", "/arm_mover/safe_move/feedback")
            state_msg = await client.expect(lambda m: m.get("topic") == "/joint_states", 10)
            state = client.decoder("/joint_states")(state_msg["payload"])
            assert [j.name for j in state.joints] == ["joint_1", "joint_2"]
            assert state_msg["logTime"] == round((state.timestamp.seconds + state.timestamp.nanos * 1e-9) * 1e9)
            image_msg = await client.expect(lambda m: m.get("topic") == "/rgb_camera/image_raw/compressed", 10)
            image = client.decoder("/rgb_camera/image_raw/compressed")(image_msg["payload"])  # JPEG by default
            assert image.format == "jpeg" and image.frame_id == "rgb_camera_optical"
            pixels = np.asarray(Image.open(io.BytesIO(image.data)).convert("RGB"))
            sky = arm.joint_state  # still at rest, looking at the sky
            assert pixels.shape == (480, 640, 3) and np.ptp(pixels) <= 2 and sky.position == (0.0, 0.0)
            scene = client.decoder("/scene")((await client.expect(lambda m: m.get("topic") == "/scene", 10))["payload"])
            assert {e.frame_id for e in scene.entities} >= {"base_link", "link_1", "link_2"}
            tf = client.decoder("/tf")((await client.expect(lambda m: m.get("topic") == "/tf", 10))["payload"])
            assert {t.child_frame_id for t in tf.transforms} >= {"link_1", "link_2", "rgb_camera_optical"}
            time_msg = await client.expect(op_is("time"), 10)
            assert time_msg["timestamp"] > 0  # the app's clock is sim time

            # safe_move as the lesson calls it: joint names; the answer comes when the goal ends
            reply = payload(await client.call("/arm_mover/safe_move", {"joint_1": 1.0, "joint_2": 2.0}, 1))
            assert reply["status"] == "SUCCEEDED" and reply["target"] == [1.0, 1.57]  # clamped as the lesson
            assert reply["clamped"] == [False, True]
            assert arm.joint_state.position == pytest.approx((1.0, 1.57), abs=0.01)  # it ran
            status = [client.decoder("/arm_mover/safe_move/status")(m["payload"]) for m in client.backlog
                      if m.get("topic") == "/arm_mover/safe_move/status"]
            status += [client.decoder("/arm_mover/safe_move/status")(
                (await client.expect(lambda m: m.get("topic") == "/arm_mover/safe_move/status", 10))["payload"])]
            assert {s["status"] for s in status} & {"EXECUTING", "SUCCEEDED"}
            fb = await client.expect(lambda m: m.get("topic") == "/arm_mover/safe_move/feedback", 10)
            assert json.loads(fb["payload"])["goal_id"] == reply["goal_id"]

            # a parameter, set with the same validation: the reply and the arm agree
            await client.send({"op": "setParameters", "id": "s1",
                               "parameters": [{"name": "max_velocity", "value": 0.5, "type": "float64"}]})
            values = await client.expect(op_is("parameterValues", id="s1"))
            assert values["parameters"] == [{"name": "max_velocity", "type": "float64", "value": 0.5}]
            await wait_until(lambda: arm.params["max_velocity"] == 0.5)
            await client.send({"op": "getParameters", "id": "g1", "parameterNames": []})
            values = await client.expect(op_is("parameterValues", id="g1"))
            listed = {p["name"]: p["value"] for p in values["parameters"]}
            assert listed == {k: list(v) if isinstance(v, tuple) else v for k, v in arm.params.items()}
            # the slower limit applies to the next goal sent from the app
            reply = payload(await client.call("/arm_mover/safe_move", {"target": [0.0, 1.57]}, 2))
            assert reply["status"] == "SUCCEEDED" and reply["planned_duration"] > 2.0  # 1 rad at 0.5 rad/s


async def wait_until(condition, seconds: float = 5.0) -> None:
    with anyio.fail_after(seconds):
        while not condition():  # noqa: ASYNC110 (a helper that polls any condition)
            await anyio.sleep(0.01)


@pytest.mark.anyio
async def test_cancel_from_the_app_stops_a_goal_sent_by_code() -> None:
    async with (
        open_arm(camera=False, realtime=True, params=PARAMS) as arm,
        foxglove(arm, port=0, control=True) as live,
        connect(live.url) as ws,
    ):
        client = await open_client(ws)
        handle = await arm.start_move(1.57, 1.57)  # not the app's goal
        await arm.sleep(0.3)
        reply = payload(await client.call("/arm_mover/cancel", {}, 1))
        assert reply == {"canceled": True, "goal_id": handle.id, "status": "CANCELING", "message": "cancel requested"}
        result = await handle.wait()
        assert result.status.name == "CANCELED" and result.position[0] < 1.0
        again = payload(await client.call("/arm_mover/cancel", {"goal_id": handle.id}, 2))
        assert again["canceled"] is False  # harmless after the end, as GoalHandle.cancel
        # a goal sent with wait false answers at acceptance, and can be canceled by id
        sent = payload(await client.call("/arm_mover/safe_move", {"target": [0.0, 0.0], "wait": False}, 3))
        assert sent["status"] == "EXECUTING"
        reply = payload(await client.call("/arm_mover/cancel", {"goal_id": sent["goal_id"]}, 4))
        assert reply["canceled"] is True


MALFORMED_FRAMES = [
    "{not json",
    json.dumps({"x": 1}),
    json.dumps({"op": "frobnicate"}),
    json.dumps({"op": "subscribe", "subscriptions": "x"}),
    json.dumps({"op": "subscribe", "subscriptions": [{"id": 99, "channelId": 123456}]}),
    b"\x7f\x00\x01",
    b"\x02\x01\x00",  # a truncated service call
    b"",
    json.dumps({"op": "setParameters", "id": "null", "parameters": [{"name": "max_jerk", "value": None}]}),
]
BAD_MOVES = [
    b"not json",
    b"[1.0, 2.0]",
    json.dumps({"joint_1": "far"}).encode(),
    b'{"joint_1": NaN}',
    json.dumps({"joint_1": 1e300}).encode(),
    json.dumps({"joint_1": True}).encode(),
    json.dumps({"joint_3": 1.0}).encode(),
    json.dumps({"target": [1.0]}).encode(),
    json.dumps({"target": "1.0, 1.0"}).encode(),
    json.dumps({"target": [1.0, 1.0], "joint_1": 1.0}).encode(),
    json.dumps({"target": [1.0, 1.0], "speed": -1}).encode(),
    json.dumps({"target": [1.0, 1.0], "clamp": "yes"}).encode(),
    json.dumps({"target": [1.0, 1.0], "wait": 0}).encode(),
    json.dumps({"target": [1.0, 1.0], "wait": "no"}).encode(),
    json.dumps({"joint_1": 1.57, "jiont_2": 1.57}).encode(),  # a misspelt joint: not half a move
    json.dumps({"speed": 0.5}).encode(),  # no joint at all
    json.dumps({}).encode(),
]
BAD_PARAMETERS = [
    [{"name": "max_velocity", "value": 5.0}],  # out of range
    [{"name": "max_velocity", "value": "fast"}],
    [{"name": "max_velocity", "value": [0.5, 0.5, 0.5]}],  # three joints on a two-joint arm
    [{"name": "warp_speed", "value": 1.0}],
    [{"name": "min_joint_1_angle", "value": 1.6}],  # above max_joint_1_angle
    [{"name": "max_jerk", "value": 5.0}, {"name": "max_velocity", "value": 7.0}],  # all or nothing
]


@pytest.mark.anyio
async def test_malformed_messages_are_refused_and_change_nothing() -> None:
    async with open_arm(camera=False, params=PARAMS) as arm, foxglove(arm, port=0, control=True) as live:
        await arm.sleep(0.1)
        before_params = dict(arm.params)
        before = arm.joint_state.position
        async with connect(live.url) as ws:
            client = await open_client(ws)
            await client.subscribe("/arm_mover/safe_move/status")
            for frame in MALFORMED_FRAMES:
                await client.send(frame)
            sid = client.services["/arm_mover/safe_move"]["id"]
            await ws.send(struct.pack("<BIII", 2, sid, 77, 4) + b"json")  # no payload at all
            for k, request in enumerate(BAD_MOVES, start=100):
                reply = await client.call("/arm_mover/safe_move", request, k)
                assert reply["op"] == "serviceCallFailure", (request, reply)
                assert reply["message"], request
            unknown = await client.call("/arm_mover/safe_move", b"{}", 200)
            assert "say where to" in unknown["message"]  # the message says what to send
            bad = await client.call("/arm_mover/cancel", {"goal_id": "all"}, 201)
            assert bad["op"] == "serviceCallFailure"
            for k, parameters in enumerate(BAD_PARAMETERS):
                await client.send({"op": "setParameters", "id": f"bad{k}", "parameters": parameters})
                values = await client.expect(op_is("parameterValues", id=f"bad{k}"))
                for p in values["parameters"]:  # the reply says the old value
                    assert p["value"] == (list(before_params[p["name"]]) if isinstance(before_params[p["name"]], tuple)
                                          else before_params[p["name"]])
                warning = await client.expect(
                    lambda m: m.get("op") == "status" and m.get("id") == "arm_async/parameters")
                assert "nothing changed" in warning["message"]
            # the connection still works, and the arm is as it was
            await client.send({"op": "getParameters", "id": "alive", "parameterNames": ["max_velocity"]})
            assert (await client.expect(op_is("parameterValues", id="alive")))["parameters"][0]["value"] == 1.0
            await arm.sleep(0.1)
            assert dict(arm.params) == before_params
            assert arm.active_goal is None
            assert arm.joint_state.position == pytest.approx(before, abs=1e-6)
            assert not [m for m in client.backlog if m.get("topic") == "/arm_mover/safe_move/status"]  # no goal started
            errors = [m for m in client.backlog if m.get("op") == "status" and m.get("level") == 2]
            assert len(errors) >= 5  # the server answered the malformed frames with errors


@pytest.mark.anyio
@pytest.mark.parametrize("anyio_backend", ["trio"])
async def test_the_live_view_serves_calls_on_trio(anyio_backend) -> None:
    """On trio the view hands calls to the loop through its TrioToken; the client runs on its own
    thread (websockets needs asyncio), waiting on its socket, not spinning."""
    async with open_arm(camera=False, params=PARAMS) as arm, foxglove(arm, port=0, control=True) as live:
        out: dict = {}

        async def drive() -> None:
            async with connect(live.url) as ws:
                client = await open_client(ws)
                out["move"] = payload(await client.call("/arm_mover/safe_move", {"joint_1": 0.5}, 1))
                await client.send({"op": "setParameters", "id": "s",
                                   "parameters": [{"name": "max_acceleration", "value": 1.5}]})
                out["set"] = await client.expect(op_is("parameterValues", id="s"))

        thread = threading.Thread(target=lambda: asyncio.run(drive()))
        thread.start()
        await anyio.to_thread.run_sync(thread.join)  # once, for the whole conversation
        assert out["move"]["status"] == "SUCCEEDED" and arm.joint_state.position[0] == pytest.approx(0.5, abs=0.01)
        assert out["set"]["parameters"][0]["value"] == 1.5
        await arm.sleep(0.1)
        assert arm.params["max_acceleration"] == 1.5


@pytest.mark.anyio
async def test_a_busy_port_says_how_to_pick_another() -> None:
    async with open_arm(camera=False) as arm, foxglove(arm, port=0) as live:
        with pytest.raises(OSError, match="in use.*port=0 for any free one"):
            async with foxglove(arm, port=live.port):
                pass


@pytest.mark.anyio
async def test_the_camera_renders_for_the_view_only_while_a_client_watches_it() -> None:
    async with open_arm(camera=True, realtime=True) as arm, foxglove(arm, port=0, image="raw") as live:
        await arm.sleep(0.3)
        assert arm.statistics().frames_rendered == 0  # nobody watches: no render in the stepping task
        async with connect(live.url) as ws:
            client = await open_client(ws, control=False)
            subs = await client.subscribe("/rgb_camera/image_raw")
            raw = await client.expect(lambda m: m.get("topic") == "/rgb_camera/image_raw", 10)
            image = client.decoder("/rgb_camera/image_raw")(raw["payload"])
            pixels = np.frombuffer(image.data, np.uint8).reshape(image.height, image.width, 3)
            assert pixels.shape == (480, 640, 3) and (pixels == pixels.flat[0]).all()  # lossless: the grey sky
            await client.send({"op": "unsubscribe", "subscriptionIds": list(subs.values())})
            # The view notices at the next joint state; the SDK hands it the unsubscribe from its own
            # thread, which a loaded machine may run late: allow a few tries, each of 0.3 s of
            # sim time (9 camera periods) that must see no new frame.
            for _ in range(10):
                rendered = arm.statistics().frames_rendered
                await arm.sleep(0.3)
                if arm.statistics().frames_rendered == rendered:
                    break
            assert rendered > 0 and arm.statistics().frames_rendered == rendered


@pytest.mark.anyio
async def test_a_render_process_that_dies_ends_only_the_images_of_the_view() -> None:
    import os
    import signal

    from arm_async import RenderError

    async with open_arm(camera=True, realtime=True) as arm, foxglove(arm, port=0, control=True, image="raw") as live, \
            connect(live.url) as ws:
        client = await open_client(ws)
        await client.subscribe("/rgb_camera/image_raw", "/joint_states")
        await client.expect(lambda m: m.get("topic") == "/rgb_camera/image_raw", 10)
        os.kill(arm._core.camera.processes()[0].pid, signal.SIGKILL)  # the renderer dies
        await wait_until(lambda: live.feed.camera_error is not None)
        assert isinstance(live.feed.camera_error, RenderError)
        reply = payload(await client.call("/arm_mover/safe_move", {"joint_1": 0.5, "joint_2": 0.5}, 1))
        assert reply["status"] == "SUCCEEDED"  # the view serves on, and the arm moves
        client.backlog.clear()
        msg = await client.expect(lambda m: m.get("topic") == "/joint_states", 10)
        state = client.decoder("/joint_states")(msg["payload"])
        assert [j.position for j in state.joints] == pytest.approx([0.5, 0.5], abs=0.01)


@pytest.mark.anyio
async def test_a_fast_arm_broadcasts_its_clock_at_most_time_rate_a_second() -> None:
    import time

    from arm_async.viz.live import TIME_RATE

    async with open_arm(camera=False) as arm, foxglove(arm, port=0) as live, connect(live.url) as ws:
        client = await open_client(ws, control=False)
        client.backlog.clear()
        # While the test waits on the network, the fast arm runs on: thousands of joint states a
        # second of wall time. Listen for one second.
        stamps, t0 = [], time.monotonic()
        while time.monotonic() - t0 < 1.0:
            try:
                m = await client.recv(0.1)
            except TimeoutError:
                continue
            if m.get("op") == "time":
                stamps.append(m["timestamp"])
        wall = time.monotonic() - t0
        assert 5 <= len(stamps) <= TIME_RATE * wall + 5, (len(stamps), wall)  # a flood would be thousands
        assert stamps == sorted(stamps)
        assert (stamps[-1] - stamps[0]) / 1e9 > 1.0  # sim time ran ahead of the wall clock meanwhile


@pytest.mark.anyio
async def test_a_cancel_never_waits_behind_queued_safe_moves(monkeypatch) -> None:
    """Issue 21, defect 3: 150 safe_move calls (from 6 connections: a client's control queue is
    BACKLOG long) are held on the event loop before they start a goal; a cancel sent after them is
    answered (not refused busy) while they wait, and cancels the goal that was active when it
    arrived; released, none of them had started before it (else that goal ends PREEMPTED)."""
    from contextlib import AsyncExitStack

    from arm_async.viz import _services

    release, held, twenty_five = anyio.Event(), [], anyio.Event()
    safe_move = _services.Services._safe_move

    async def holding(self, request, call):  # each queued call waits here, before start_move
        held.append(request)
        if len(held) == 25:
            twenty_five.set()
        await release.wait()
        return await safe_move(self, request, call)

    monkeypatch.setattr(_services.Services, "_safe_move", holding)
    async with (
        open_arm(camera=False, realtime=True, params=PARAMS) as arm,
        foxglove(arm, port=0, control=True) as live,
        AsyncExitStack() as stack,
    ):
        sockets = [await stack.enter_async_context(connect(live.url)) for _ in range(6)]
        clients = [await open_client(ws) for ws in sockets]
        handle = await arm.start_move(1.57, 1.57)
        await arm.sleep(0.2)
        move, cancel = clients[0].services["/arm_mover/safe_move"]["id"], clients[0].services["/arm_mover/cancel"]["id"]
        for k in range(150):
            await sockets[k % 6].send(struct.pack("<BIII", 2, move, k, 4) + b"json"
                                      + b'{"target": [0.0, 0.0], "wait": false}')
        with anyio.fail_after(30):
            await twenty_five.wait()  # the first connection's calls, all sent before its cancel, wait
        await sockets[0].send(struct.pack("<BIII", 2, cancel, 999, 4) + b"json" + b"{}")
        reply = await clients[0].expect(lambda m: m.get("callId") == 999, 10)
        waiting = len(held)
        assert payload(reply) == {"canceled": True, "goal_id": handle.id, "status": "CANCELING",
                                  "message": "cancel requested"}
        release.set()
        assert (await handle.wait()).status.name == "CANCELED"
        assert waiting >= 25


@pytest.mark.anyio
async def test_a_waiting_safe_move_holds_an_sdk_thread_a_bounded_time(monkeypatch) -> None:
    """Issue 21, defect 6: a wait=true safe_move longer than WAIT_BOUND is answered at the bound
    with the goal still running (its end comes on the status channel); the goal goes on."""
    from arm_async.viz import _services

    monkeypatch.setattr(_services, "WAIT_BOUND", 0.5)
    async with (
        open_arm(camera=False, realtime=True, params={**PARAMS, "max_velocity": 0.2}) as arm,
        foxglove(arm, port=0, control=True) as live,
        connect(live.url) as ws,
    ):
        client = await open_client(ws)
        reply = payload(await client.call("/arm_mover/safe_move", {"joint_1": 1.5}, 1, timeout=3.0))  # 7.5 s
        assert reply["status"] == "EXECUTING" and "still running" in reply["message"]
        goal = arm.active_goal
        assert goal is not None and goal.id == reply["goal_id"]
        moved = arm.joint_state.position[0]
        await arm.sleep(0.3)
        assert arm.joint_state.position[0] > moved + 0.03  # the goal goes on
        assert payload(await client.call("/arm_mover/cancel", {"goal_id": goal.id}, 2))["canceled"] is True


@pytest.mark.anyio
async def test_status_messages_are_published_from_the_event_loop(monkeypatch) -> None:
    """Issue 21, defect 6: the SDK warns against publishing from its callbacks; a refused
    parameter set's status is published on the event loop's thread, not the callback's."""
    from arm_async.viz import _parameters

    threads: list[threading.Thread] = []
    status = _parameters.Parameters._status

    def watched(self, message: str, level: str) -> None:
        threads.append(threading.current_thread())
        status(self, message, level)

    monkeypatch.setattr(_parameters.Parameters, "_status", watched)
    async with open_arm(camera=False, params=PARAMS) as arm, foxglove(arm, port=0, control=True) as live, \
            connect(live.url) as ws:
        client = await open_client(ws)
        await client.send({"op": "setParameters", "id": "bad", "parameters": [{"name": "max_velocity", "value": 5.0}]})
        await client.expect(lambda m: m.get("op") == "status" and m.get("id") == "arm_async/parameters")
        assert threads == [threading.current_thread()]


#: Run first in a subprocess: ``import sniffio`` fails there, as on a fresh ``[viz]`` install
#: (anyio does not depend on sniffio; only trio, of the test extra, brings it).
NO_SNIFFIO = '''
import importlib.abc, sys
class NoSniffio(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] == "sniffio":
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
sys.meta_path.insert(0, NoSniffio())
'''


def test_the_live_view_needs_no_sniffio() -> None:
    """``foxglove(arm)`` serves a joint state and a service call with sniffio unimportable."""
    code = NO_SNIFFIO + (
        "import json, anyio\n"
        "from arm_async import open_arm\n"
        "from arm_async.viz import foxglove\n"
        "from arm_async.viz.wsclient import Client, connect, op_is\n"
        "async def main():\n"
        "    async with open_arm(camera=False) as arm, foxglove(arm, port=0, control=True) as live, "
        "connect(live.url) as ws:\n"
        "        client = Client(ws)\n"
        "        await client.expect(op_is('advertiseServices'))\n"
        "        await client.subscribe('/joint_states')\n"
        "        state = await client.expect(lambda m: m.get('topic') == '/joint_states', 10)\n"
        "        names = [j.name for j in client.decoder('/joint_states')(state['payload']).joints]\n"
        "        answer = await client.call('/arm_mover/safe_move', {'joint_1': 0.5}, 1)\n"
        "        print(*names, json.loads(answer['payload'])['status'], round(arm.joint_state.position[0], 2))\n"
        "    print('sniffio' in sys.modules)\n"
        "import sys\n"
        "anyio.run(main)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["joint_1", "joint_2", "SUCCEEDED", "0.5", "False"]
