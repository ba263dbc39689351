"""Safety rule 8 in the live view, the recording and the plot: the keep-out boxes drawn, and each
rejected goal and stream brake with the pair that stopped it.

What the tests assert is recomputed from the public inputs: the boxes passed to the arm, the
scene's MJCF compiled by the test with those boxes (``mj_geomDistance`` and ``mj_kinematics`` on a
fresh ``MjData``), the ``GoalRejected`` raised, the warnings logged and the plans the independent
``SafetyMonitor`` saw.
"""

from __future__ import annotations

import json
import logging

import pytest

pytest.importorskip("foxglove", reason="the viz extra (foxglove-sdk) is not installed")
pytest.importorskip("mcap_protobuf", reason="the viz extra (mcap-protobuf-support) is not installed")

import mujoco
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from arm_async import GoalRejected, KeepOut
from arm_async.scene import load_scene, scenes_folder
from arm_async.testing import sim_arm
from arm_async.viz import record

pytestmark = pytest.mark.anyio

#: In front of simple_arm: link_2 sweeps through it on the lesson's move to (1.57, 1.57) (rejected).
IN_FRONT = KeepOut(center=(0.2, 0.45, 1.55), half_size=(0.06, 0.06, 0.06))
#: Where link_2 points at q2 = pi/2: a stream toward (0, 1.57) brakes short of it.
BELOW = KeepOut(center=(0.55, 0.2, 1.1), half_size=(0.1, 0.2, 0.3))
BOXES = (IN_FRONT, BELOW)
MARGIN = 0.005  # collision_margin's default [m]


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


class World:
    """The test's own model: simple_arm's MJCF with the boxes as geoms, a fresh ``MjData`` per question."""

    def __init__(self, boxes: tuple[KeepOut, ...]) -> None:
        spec = mujoco.MjSpec.from_file(str(scenes_folder() / "simple_arm" / "scene.xml"))
        for i, box in enumerate(boxes):
            spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, pos=list(box.center), size=list(box.half_size),
                                    name=f"test_box_{i}")
        self.model = spec.compile()
        self.joints = load_scene("simple_arm").joints

    def data(self, q) -> mujoco.MjData:
        m = self.model
        d = mujoco.MjData(m)
        for name, x in zip(self.joints, q, strict=True):
            d.qpos[m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)]] = x
        mujoco.mj_kinematics(m, d)
        return d

    def geom(self, name: str) -> int:
        return mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, name)

    def distance(self, q, geom: str, box: int) -> float:
        """Geom ``geom``'s distance to box ``box`` (from 0) at ``q`` [m]."""
        return float(mujoco.mj_geomDistance(self.model, self.data(q), self.geom(geom), self.geom(f"test_box_{box}"),
                                            1.0, None))


def read(path) -> tuple[dict, list, dict]:
    """(topic -> count, [(topic, log_time, decoded or JSON)], metadata) of the rule-8 channels."""
    topics = ["/keep_out", "/safety/rule8", "/safety/rule8/scene"]
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        counts = {summary.channels[c].topic: n for c, n in summary.statistics.channel_message_counts.items()}
        meta = next(m.metadata for m in reader.iter_metadata() if m.name == "arm_async")
        out = [(c.topic, m.log_time, d) for _, c, m, d in reader.iter_decoded_messages(topics=topics[::2])]
        out += [(c.topic, m.log_time, json.loads(m.data)) for _, c, m in reader.iter_messages(topics=topics[1:2])]
    return counts, sorted(out, key=lambda x: x[1]), meta


def vec(v) -> tuple[float, float, float]:
    return (v.x, v.y, v.z)


def assert_box_cube(cube, box: KeepOut) -> None:
    assert vec(cube.pose.position) == pytest.approx(box.center, abs=1e-12)
    assert (cube.pose.orientation.w, *vec(cube.pose.orientation)) == pytest.approx((1, 0, 0, 0))
    assert vec(cube.size) == pytest.approx(tuple(2 * h for h in box.half_size), abs=1e-12)


async def rejected_then_braked(arm) -> tuple[GoalRejected, tuple[float, float]]:
    """The lesson's move into IN_FRONT (rejected), then a 10 Hz stream toward (0, 1.57) into BELOW
    (it brakes). Returns the rejection and the sim times [s] around it."""
    before = arm.time
    with pytest.raises(GoalRejected, match=r"Safety rule 8: link_2 and keep-out box 1") as exc:
        await arm.safe_move(1.57, 1.57)
    after = arm.time
    for k in range(1, 41):
        arm.command(0.0, 0.04 * k)
        await arm.sleep(0.1)
    await arm.sleep(1.0)
    return exc.value, (before, after)


async def test_a_recording_draws_the_boxes_and_names_the_pair_of_each_rejection_and_brake(tmp_path, caplog) -> None:
    path = tmp_path / "rule8.mcap"
    caplog.set_level(logging.WARNING, logger="arm_async.command")
    async with sim_arm(keep_out=list(BOXES)) as arm:
        async with record(arm, path):
            rejection, (before, after) = await rejected_then_braked(arm)
        brakes = [p for p in arm.monitor.plans if p.message.startswith("Safety rule 8")]
        stats, dt = arm.statistics(), arm.dt
    warned = [r.getMessage() for r in caplog.records
              if r.name == "arm_async.command" and "Safety rule 8" in r.getMessage()]
    assert stats.collision_brakes == len(brakes) == len(warned) >= 1
    counts, messages, meta = read(path)
    world = World(BOXES)

    # the boxes: one cube each, in the world frame, centred on the box, of its full size
    (keep_out,) = [m for topic, _, m in messages if topic == "/keep_out"]
    assert [e.id for e in keep_out.entities] == ["keep_out/1", "keep_out/2"]
    for entity, box in zip(keep_out.entities, BOXES, strict=True):
        assert entity.frame_id == "world" and len(entity.cubes) == 1 and not entity.frame_locked
        assert_box_cube(entity.cubes[0], box)
    assert json.loads(meta["keep_out"]) == [{"center": list(b.center), "half_size": list(b.half_size)} for b in BOXES]

    # one record per rejected goal and per brake, naming the pair, at the tick that decided it
    records = [m for topic, _, m in messages if topic == "/safety/rule8"]
    assert counts["/safety/rule8"] == len(records) == 1 + stats.collision_brakes
    goal, *braked = records
    assert goal["kind"] == "goal rejected" and goal["goal_id"] == 1 and goal["message"] == str(rejection)
    assert before <= goal["stamp"] <= after
    assert (goal["first"], goal["bodies"], goal["box"]) == ("link_2", ["link_2", None], 1)
    assert goal["second"].startswith("keep-out box 1 (keep-out box at (0.2, 0.45, 1.55) m")
    assert goal["position"][0] == pytest.approx(goal["position"][1], abs=1e-9)  # on the lesson's straight path
    assert [r["kind"] for r in braked] == ["stream brake"] * len(brakes)
    assert [r["stamp"] for r in braked] == pytest.approx([p.tick * dt for p in brakes], abs=1e-9)
    for r in braked:
        assert (r["first"], r["bodies"], r["box"], r["goal_id"]) == ("link_2", ["link_2", None], 2, None)
        assert r["name"] == ["joint_1", "joint_2"] and r["position"][0] == pytest.approx(0.0, abs=1e-9)
    for r, box in [(goal, 0)] + [(r, 1) for r in braked]:
        # the test's own distance at the recorded configuration: within the margin, as recorded
        assert r["margin"] == MARGIN and r["distance"] < MARGIN + 1e-5
        assert world.distance(r["position"], "link_2", box) == pytest.approx(r["distance"], abs=1e-5)

    # each stop highlighted at its stamp: link_2 where it came too close, and the box
    scenes = [(t, m) for topic, t, m in messages if topic == "/safety/rule8/scene"]
    assert [t for t, _ in scenes] == [round(r["stamp"] * 1e9) for r in records]
    link_2 = world.geom("link_2")
    for (_, update), r in zip(scenes, records, strict=True):
        (entity,) = update.entities
        assert entity.frame_id == "world" and entity.lifetime.seconds == 3
        geom, box_cube = entity.cubes  # link_2 is a box geom; then the keep-out box
        d = world.data(r["position"])
        assert vec(geom.pose.position) == pytest.approx(tuple(d.geom_xpos[link_2]), abs=1e-9)
        assert vec(geom.size) == pytest.approx(tuple(2 * world.model.geom_size[link_2]), abs=1e-12)
        assert_box_cube(box_cube, BOXES[r["box"] - 1])
        assert "link_2 / keep-out box" in entity.texts[0].text


async def test_the_plot_marks_each_brake_and_rejected_goal_on_its_time_axis(tmp_path, monkeypatch) -> None:
    pytest.importorskip("matplotlib", reason="the viz extra (matplotlib) is not installed")
    from arm_async.viz import plot

    path = tmp_path / "rule8.mcap"
    async with sim_arm(keep_out=list(BOXES)) as arm:
        async with record(arm, path):
            _, (before, after) = await rejected_then_braked(arm)
        brakes = [p.tick * arm.dt for p in arm.monitor.plans if p.message.startswith("Safety rule 8")]
    figures = []
    save = plot._save
    monkeypatch.setattr(plot, "_save", lambda fig, out: figures.append(fig) or save(fig, out))
    plot.plot_recording(path, tmp_path / "rule8.png")
    (fig,) = figures
    assert len(fig.axes) == 8 and brakes
    for ax in fig.axes:  # every panel: the rejection dashed, each brake solid, at their times
        marks = [line for line in ax.get_lines() if line.get_gid() == "rule8"]
        rejected = [m.get_xdata()[0] for m in marks if m.get_linestyle() == "--"]
        braked = [m.get_xdata()[0] for m in marks if m.get_linestyle() == "-"]
        assert len(rejected) == 1 and before <= rejected[0] <= after
        assert braked == pytest.approx(brakes, abs=1e-9)
    for ax in fig.axes[:2]:  # the position row names the pair
        labels = [t.get_text() for t in ax.texts if t.get_gid() == "rule8"]
        assert labels == ["rule 8 #1 rejected: link_2 / box 1"] + ["rule 8 brake: link_2 / box 2"] * len(brakes)
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert {"rule 8: goal rejected", "rule 8: stream brake"} <= set(legend)


async def test_the_live_view_shows_the_boxes_and_each_stop_with_its_pair() -> None:
    pytest.importorskip("websockets", reason="the viz extra (websockets) is not installed")
    from arm_async.viz import foxglove
    from arm_async.viz.wsclient import Client, connect, op_is

    async with sim_arm(keep_out=list(BOXES)) as arm, foxglove(arm, port=0) as live, connect(live.url) as ws:
        client = Client(ws)
        await client.expect(op_is("serverInfo"))
        await client.subscribe("/keep_out", "/safety/rule8", "/safety/rule8/scene")
        boxes = client.decoder("/keep_out")((await client.expect(lambda m: m.get("topic") == "/keep_out", 10))
                                            ["payload"])  # logged again for this subscriber
        assert [e.id for e in boxes.entities] == ["keep_out/1", "keep_out/2"]
        for entity, box in zip(boxes.entities, BOXES, strict=True):
            assert entity.frame_id == "world"
            assert_box_cube(entity.cubes[0], box)
        rejection, _ = await rejected_then_braked(arm)
        records = []
        while len(records) < 2:
            m = await client.expect(lambda m: m.get("topic") == "/safety/rule8", 10)
            records.append(client.decoder("/safety/rule8")(m["payload"]))
        highlight = client.decoder("/safety/rule8/scene")(
            (await client.expect(lambda m: m.get("topic") == "/safety/rule8/scene", 10))["payload"])
    goal, brake = records
    assert (goal["kind"], goal["first"], goal["box"], goal["message"]) == ("goal rejected", "link_2", 1, str(rejection))
    assert (brake["kind"], brake["first"], brake["box"]) == ("stream brake", "link_2", 2)
    assert highlight.entities[0].id == "rule8" and highlight.entities[0].metadata[0].value == "goal rejected"
    assert_box_cube(highlight.entities[0].cubes[-1], IN_FRONT)
