"""Any MuJoCo arm, driven: parameters generalised from the model (one number or one per joint,
max_velocity from a velocity servo's ctrlrange), seven joints and the UR5e in realtime, the command
line and the launch config on any scene, and the hot loop that writes the servos as the observed
loop does. Which arms and the API on N joints: tests/test_any_arm.py."""

from __future__ import annotations

import logging
import math
import shutil
from pathlib import Path

import anyio
import numpy as np
import pytest
from any_arm_helpers import SEVEN, THREE, UR5E, model

from arm_async import GoalStatus, ParameterError, open_arm
from arm_async.params import Params, specs_for
from arm_async.scene import load_scene, scenes_folder
from arm_async.testing import sim_arm

pytestmark = pytest.mark.anyio


# -- parameters ---------------------------------------------------------------------------------


async def test_parameters_generalise_by_index_with_defaults_from_the_model() -> None:
    async with open_arm(UR5E, camera=False) as arm:
        specs = arm.params.specs
        assert [n for n in specs if n.startswith("max_joint_")] == [f"max_joint_{i}_angle" for i in range(1, 7)]
        assert arm.params["min_joint_3_angle"] == -3.1415 and arm.params["max_joint_3_angle"] == 3.1415  # elbow range
        assert arm.params["max_joint_1_angle"] == pytest.approx(6.28319)
        assert arm.params["max_velocity"] == 1.0  # the documented default: MJCF has no velocity limit
    async with open_arm(THREE, camera=False) as arm:
        p = arm.params
        assert (p["min_joint_1_angle"], p["max_joint_1_angle"]) == (-2.5, 2.5)  # limited: its range
        assert (p["min_joint_2_angle"], p["max_joint_2_angle"]) == pytest.approx((-2 * math.pi, 2 * math.pi))
        assert (p["min_joint_3_angle"], p["max_joint_3_angle"]) == (-0.05, 0.15)  # a slide joint, in m
        assert specs_unit(arm, "max_velocity") == "rad or m/s"
    async with open_arm(camera=False) as arm:  # simple_arm keeps the lesson's
        assert arm.params["max_joint_1_angle"] == pytest.approx(2 * math.pi) and arm.params["min_joint_2_angle"] == 0


def specs_unit(arm, name: str) -> str:
    return arm.params.specs[name].unit


SERVOS = """<actuator><position name="pa" joint="a" kp="100"/><position name="pb" joint="b" kp="100"/>
  <velocity name="va" joint="a" kv="5" {a}/><velocity name="vb" joint="b" kv="5" {b}/></actuator>"""


def test_max_velocity_comes_from_the_velocity_servos_ctrlrange_and_is_bounded_by_it(tmp_path) -> None:
    """Issue 21, defect 5: where the model states a velocity limit (a velocity servo's ctrlrange),
    it is max_velocity's default and upper bound, joint by joint; one number for every joint must
    be within the smallest."""
    path = tmp_path / "servo.xml"
    path.write_text(model(SERVOS.format(a='ctrlrange="-2 2"', b='ctrlrange="-3 3"')))
    params = Params(None, specs_for(load_scene(path)))
    spec = params.spec("max_velocity")
    assert spec.default == (2.0, 3.0) and spec.highs == (2.0, 3.0) and spec.high == 3.0
    assert "ctrlrange" in spec.source and "caller" not in spec.source
    assert spec.range_text() == "[0.001, 2 / 3]"
    params["max_velocity"] = [2.0, 3.0]
    with pytest.raises(ParameterError, match=r"max_velocity\[0\] must be finite and in \[0.001, 2\] rad/s, got 2.5"):
        params["max_velocity"] = [2.5, 3.0]
    with pytest.raises(ParameterError, match=r"max_velocity must be finite and in \[0.001, 2\] rad/s, got 2.5"):
        params["max_velocity"] = 2.5  # the same for every joint: joint a's servo cannot
    assert params["max_velocity"] == (2.0, 3.0)


def test_a_force_range_is_no_velocity_limit_and_the_caller_owns_max_velocity(tmp_path) -> None:
    path = tmp_path / "force.xml"
    path.write_text(model(SERVOS.format(a="", b=""), 'type="hinge" actuatorfrcrange="-30 30"'))
    spec = Params(None, specs_for(load_scene(path))).spec("max_velocity")
    assert spec.default == 1.0 and spec.high == 1000.0 and spec.highs is None
    assert "the caller owns it" in spec.source and "no velocity servo ctrlrange" in spec.source
    ur5e = specs_for(load_scene(UR5E))["max_velocity"]  # Menagerie's UR5e: force ranges, no velocity limit
    assert ur5e.high == 1000.0 and "the caller owns it" in ur5e.source
    with pytest.raises(ParameterError, match="unknown parameter 'speed'"):
        Params().spec("speed")


async def test_a_limit_may_be_one_number_or_one_per_joint(caplog: pytest.LogCaptureFixture) -> None:
    caplog.set_level(logging.WARNING, logger="arm_async")
    async with sim_arm(scene=THREE) as arm:
        arm.params["max_velocity"] = [1.0, 0.2, 0.05]
        with pytest.raises(ParameterError, match=r"max_velocity must be one number or a list of 3 \(one per joint\)"):
            arm.params["max_velocity"] = [1.0, 0.2]
        with pytest.raises(ParameterError, match=r"max_velocity\[1\] must be finite and in"):
            arm.params["max_velocity"] = [1.0, math.nan, 0.1]
        assert arm.params["max_velocity"] == (1.0, 0.2, 0.05)
        result = await arm.safe_move(1.0, 0.6, 0.5)  # 0.5 m is past the slide's range: clamped
        assert result.succeeded and result.target == (1.0, 0.6, 0.15)
        assert ("j3 is out of bounds, valid range (-0.05,0.15), clamping to: 0.15"
                in [r.getMessage() for r in caplog.records])
        speed = np.abs(np.array(arm.monitor.commanded)[:, 4:7]).max(axis=0)  # commanded |v| per joint
        assert np.all(speed <= np.array([1.0, 0.2, 0.05]) + 1e-9)  # each within its own limit
        assert max(speed / np.array([1.0, 0.2, 0.05])) == pytest.approx(1.0)  # the slowest sets the pace, at its limit


async def test_seven_joints_move_cancel_and_stream() -> None:
    async with sim_arm(scene=SEVEN) as arm:
        target = (0.5, -0.3, 0.4, -1.5, 0.6, 1.0, -0.7)
        assert (await arm.safe_move(*target)).succeeded
        handle = await arm.start_move(*[0.0] * 7)
        await arm.sleep(0.4)
        handle.cancel()
        assert (await handle.wait()).status is GoalStatus.CANCELED
        for k in range(10):
            arm.command(*[0.1 * k] * 7)
            await arm.sleep(0.1)
        await arm.sleep(2.0)
        # j4's range is [-3, 0.1]: a command is not clamped to the zone, but the joint limit holds it.
        assert arm.joint_state.position[:3] == pytest.approx((0.9, 0.9, 0.9), abs=0.01)


async def test_the_ur5e_in_realtime_is_paced_to_the_wall_clock() -> None:
    async with open_arm(UR5E, camera=False, realtime=True) as arm:
        start = anyio.current_time()
        await arm.sleep(0.2)
        assert anyio.current_time() - start >= 0.19


# -- the command line ---------------------------------------------------------------------------


def test_cli_move_mover_demo_and_params_on_any_scene(capsys) -> None:
    from arm_async.cli import main

    assert main(["move", "--scene", UR5E, "0", "-1", "1", "-1.5", "-1.5", "0.5"]) == 0
    text = capsys.readouterr().out
    assert "status: SUCCEEDED" in text and "target: [0, -1, 1, -1.5, -1.5, 0.5]" in text
    assert main(["mover", "--scene", SEVEN, "--duration", "1", "--print-rate", "2"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 3 and all("j7=" in line for line in lines) and "j1=+0.0000" in lines[0]
    assert main(["demo", "--scene", UR5E, "--no-camera", "--out", "/tmp"]) == 0
    text = capsys.readouterr().out
    assert "camera off: look_away has nothing to watch; calling safe_move(" in text
    assert "safe_move SUCCEEDED" in text and "wrist_3_joint=0.5000" in text  # home + 0.5 rad
    assert main(["params", "--scene", THREE]) == 0
    text = capsys.readouterr().out
    assert "joints 1=yaw, 2=pitch, 3=extend" in text and "max_joint_3_angle" in text and "0.15" in text


def test_cli_demo_with_a_camera_on_a_scene_without_one_says_so_in_one_line() -> None:
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "arm_async.cli", "demo", "--scene", UR5E, "--out", "/tmp"],
                         capture_output=True, text=True, check=False)
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 2 and len(lines) == 1, out.stderr
    assert ("has no camera named 'rgb_camera'" in lines[0] and "--no-camera" in lines[0]
            and "camera=False" not in lines[0])


def test_a_launch_config_takes_the_scenes_keys(tmp_path) -> None:
    from arm_async import ConfigError, LaunchConfig

    cfg = tmp_path / "ur5e.toml"
    cfg.write_text(f'[arm]\nscene = "{UR5E}"\nstart = [0, -1.5, 1.5, -1.5, -1.5, 0]\n'
                   "[camera]\nenabled = false\n"
                   "[arm_mover]\nmax_joint_6_angle = 1.0\nmax_velocity = [1, 1, 1, 2, 2, 2]\n")
    loaded = LaunchConfig.load(cfg)
    assert loaded.start == (0, -1.5, 1.5, -1.5, -1.5, 0) and loaded.params["max_velocity"] == (1, 1, 1, 2, 2, 2)
    cfg.write_text(f'[arm]\nscene = "{UR5E}"\n[arm_mover]\nmax_joint_7_angle = 1.0\n')
    with pytest.raises(ConfigError, match=r"ur5e.toml: \[arm_mover\] unknown parameter 'max_joint_7_angle'"):
        LaunchConfig.load(cfg)


class _Recorder:
    """An observer that keeps the measured position of every tick."""

    def __init__(self) -> None:
        self.positions: list[list[float]] = []

    def on_attach(self, tick, reference, params) -> None:
        pass

    def on_event(self, event) -> None:
        pass

    def on_tick(self, tick, reference, position, velocity, effort) -> None:
        self.positions.append(position)


@pytest.mark.parametrize(
    "scene,target",
    [
        (None, (0.6, 0.6)),
        ("velocity-first", (0.6, 0.6)),
        (THREE, (0.6, 0.6, 0.1)),
        (UR5E, (-1.0, -1.0, 1.0, -1.0, -1.0, 0.6)),
    ],
    ids=["simple_arm", "simple_arm-velocity-servos-first", "three_joint", "ur5e"],
)
async def test_the_hot_loop_drives_the_servos_as_the_observed_loop_does(scene, target, tmp_path) -> None:
    """Without observers the stepping task writes the setpoints in a faster loop of its own (one
    per servo layout: a servo block, position and velocity servos, the feed-forward through the
    setpoint). It must drive the arm exactly as the general, observed loop does; and, with the
    feed-forward, hold the target against gravity at the end."""
    if scene == "velocity-first":  # simple_arm with its velocity servos listed first: no servo block
        shutil.copytree(scenes_folder() / "simple_arm", tmp_path, dirs_exist_ok=True)
        arm_xml = tmp_path / "simple_arm.xml"
        text = arm_xml.read_text()
        position = "".join(line for line in text.splitlines(True) if "<position name=" in line)
        assert position.count("<position name=") == 2
        arm_xml.write_text(text.replace(position, "").replace("  </actuator>", position + "  </actuator>"))
        scene = str(tmp_path / "scene.xml")
        assert load_scene(scene).servo_block is None and load_scene(scene).velocity_actuators is not None
    kwargs = {"camera": False} if scene is None else {"scene": scene, "camera": False}
    finals, recorders, ticks = [], [], []
    for observe in (True, False):
        async with open_arm(**kwargs) as arm:
            recorder = _Recorder()
            recorders.append(recorder)
            if observe:
                arm.add_observer(recorder)
            result = await arm.safe_move(*target)  # inside the safe zone: nothing clamped
            await arm.sleep(0.5)
            finals.append((result.time_elapsed, arm.joint_state.position))
            ticks.append(round(arm.time / arm.dt))
            assert result.succeeded
            assert arm.joint_state.position == pytest.approx(target, abs=2e-3)
    (t_observed, q_observed), (t_hot, q_hot) = finals
    # The first run was observed on every tick (the general loop), the second on none (the hot loop).
    assert len(recorders[0].positions) == ticks[0] and ticks[0] > 500
    assert len(recorders[1].positions) == 0
    assert t_hot == t_observed
    # (holding still, the hot loop keeps the last setpoint, bias included, where the observed one
    # rewrites it each tick: a few microradians apart against gravity)
    assert q_hot == pytest.approx(q_observed, abs=1e-4)


HERE_SCENES = Path(__file__).resolve().parent / "scenes"


def _seven_with_gravcomp(folder) -> str:
    """The 7-joint test arm with gravity compensation on three links (MuJoCo then computes
    ``qfrc_gravcomp``, which the feed-forward takes out of the bias)."""
    with open(SEVEN) as f:
        text = f.read()
    for link in ("link2", "link4", "link6"):
        text = text.replace(f'<body name="{link}" ', f'<body name="{link}" gravcomp="0.5" ', 1)
    path = folder / "seven_gravcomp.xml"
    path.write_text(text)
    assert load_scene(str(path)).model.ngravcomp == 3
    return str(path)


@pytest.mark.parametrize("arm_name", ["ur5e", "seven_gravcomp", "shuffled"])
async def test_batched_feedforward_setpoints_are_the_per_tick_ones_bit_for_bit(arm_name, tmp_path) -> None:
    """The UR5e's feed-forward goes through the position setpoint (so does the 7-joint arm's, with
    gravity compensation as well): the stepping loop computes a batch's ``p + v·kv/kp`` at once and
    adds the bias per tick. An observer makes it write each tick's setpoint the general way
    (``_write``): the motion must be the same, to the last bit."""
    scene, target = {  # (the shuffled arm's joints are not a block of MjData: the indexed loop)
        "ur5e": lambda: (UR5E, (0.5, -1.0, 1.2, -1.5, -1.2, 0.4)),
        "seven_gravcomp": lambda: (_seven_with_gravcomp(tmp_path), (0.4, 0.3, -0.2, -1.0, 0.3, 0.5, 0.2)),
        "shuffled": lambda: (str(HERE_SCENES / "shuffled_actuators.xml"), (0.1, 0.6, -0.5)),
    }[arm_name]()

    class Tap:
        def on_attach(self, *args) -> None: ...
        def on_event(self, *args) -> None: ...
        def on_tick(self, *args) -> None: ...

    finals = []
    for observed in (False, True):
        async with open_arm(scene, camera=False) as arm:
            if observed:
                arm.add_observer(Tap())  # type: ignore[arg-type]
            handle = await arm.start_move(*target)
            assert handle.planned_duration > 0.8
            await arm.sleep(0.75)  # many batches of many ticks, all of them moving (holding still, the
            # hot loop keeps the last setpoint where the observed one rewrites it with a fresh bias)
            finals.append(arm._core.data.qpos.tobytes() + arm._core.data.ctrl.tobytes())
    assert finals[0] == finals[1]
