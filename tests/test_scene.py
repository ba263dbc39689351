"""The embedded simple_arm scene: compiles, steps cleanly, tracks, and its camera sees the lesson."""

from __future__ import annotations

import math
from importlib import resources

import mujoco
import numpy as np
import pytest

from arm_async import SceneError, scenes
from arm_async.camera import CameraConfig, Renderer
from arm_async.scene import load_scene
from trajectories import JointLimits, Stepper


def warnings_of(data: mujoco.MjData) -> list[int]:
    return [w.number for w in data.warning]


def test_embedded_scenes_are_package_data() -> None:
    assert "simple_arm" in scenes.available()
    folder = resources.files(scenes) / "simple_arm"
    assert '<include file="simple_arm.xml"/>' in (folder / "scene.xml").read_text()
    assert 'key name="home"' in (folder / "simple_arm.xml").read_text()


def test_model_matches_the_lesson() -> None:
    s = load_scene()
    m = s.model
    assert s.timestep == 0.001
    body = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n)
    assert m.body_mass[body("base_link")] == pytest.approx(50)
    assert m.body_mass[body("link_1")] == pytest.approx(10)
    assert m.body_mass[body("link_2")] == pytest.approx(1)
    assert m.body_ipos[body("link_1")] == pytest.approx([0, 0, 0.5])
    assert m.body_ipos[body("link_2")] == pytest.approx([0, 0, 0.375])
    assert m.body_pos[body("link_1")] == pytest.approx([0, 0, 0.2])
    assert m.body_pos[body("link_2")] == pytest.approx([0, 0.2, 0.9])
    j1, j2 = (mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in ("joint_1", "joint_2"))
    assert m.jnt_axis[j1] == pytest.approx([0, 0, 1]) and m.jnt_axis[j2] == pytest.approx([0, 1, 0])
    assert not m.jnt_limited[j1] and not m.jnt_limited[j2]  # continuous, as in the lesson
    assert m.jnt_actfrcrange[j1] == pytest.approx([-30, 30])
    cam = s.camera("rgb_camera")
    assert cam >= 0 and m.cam_pos[cam] == pytest.approx([0, 0, 0.75])
    assert m.vis.quality.offsamples == 0 and m.vis.quality.shadowsize == 0
    assert m.vis.global_.offwidth >= 640 and m.vis.global_.offheight >= 480
    assert s.home() == (0.0, 0.0)


def geom(m: mujoco.MjModel, name: str) -> int:
    g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)
    assert g >= 0, name
    return g


def test_world_matches_the_lessons_gazebo_world() -> None:
    """worlds/willow_garage.world, simple_arm.gazebo.xacro and the URDF of udacity/simple_arm."""
    m = load_scene().model
    assert m.opt.gravity == pytest.approx([0, 0, -9.8])  # <gravity>0 0 -9.8</gravity>
    # <clip><near>0.02</near><far>300</far></clip>; MuJoCo's planes are fractions of the extent.
    assert m.vis.map.znear * m.stat.extent == pytest.approx(0.02)
    assert m.vis.map.zfar * m.stat.extent == pytest.approx(300)
    # <scene><ambient>0.4 0.4 0.4</ambient>, and no light riding on the camera.
    assert m.vis.headlight.ambient == pytest.approx([0.4] * 3)
    assert m.vis.headlight.diffuse == pytest.approx([0, 0, 0]) and m.vis.headlight.specular == pytest.approx([0, 0, 0])
    sun = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_LIGHT, "sun")
    assert m.light_type[sun] == mujoco.mjtLightType.mjLIGHT_DIRECTIONAL and m.light_castshadow[sun]
    d = np.array([-0.5, 0.1, -0.9])
    assert m.light_dir[sun] == pytest.approx(d / np.linalg.norm(d))
    assert m.light_diffuse[sun] == pytest.approx([0.8] * 3) and m.light_specular[sun] == pytest.approx([0.2] * 3)
    # The numbers: 0.4 m cubes at the world's saved poses, visual only.
    for k, x, z in ((1, -1.0, 1.115), (2, 0.0, 1.11504), (3, 1.0, 1.115)):
        box = geom(m, f"box_{k}")
        assert m.geom_type[box] == mujoco.mjtGeom.mjGEOM_BOX and m.geom_size[box] == pytest.approx([0.2] * 3)
        body = m.geom_bodyid[box]
        assert m.body_pos[body] == pytest.approx([x, 3.34, z])
        for g in np.flatnonzero(m.geom_bodyid == body):
            assert m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0
            if g != box:  # the digit's strokes lie on the -y face, the one the camera sees
                assert m.geom_pos[g][1] + m.geom_size[g][1] == pytest.approx(-0.2, abs=1e-9)
    # Gazebo/White base_link and link_2, Gazebo/Orange link_1 (the URDF's blue is overridden).
    rgba = lambda name: m.mat_rgba[m.geom_matid[geom(m, name)]]
    assert rgba("base") == pytest.approx([1, 1, 1, 1]) and rgba("link_2") == pytest.approx([1, 1, 1, 1])
    assert rgba("link_1") == pytest.approx([1, 0.5088, 0.0468, 1])
    # camera_link: the 0.05 m sphere at the top of link_2, where the camera is.
    cam = geom(m, "camera_link")
    assert m.geom_type[cam] == mujoco.mjtGeom.mjGEOM_SPHERE and m.geom_size[cam][0] == pytest.approx(0.05)
    assert m.body(m.geom_bodyid[cam]).name == "link_2" and m.geom_pos[cam] == pytest.approx([0, 0, 0.75])
    assert m.geom_contype[cam] == 0 and m.geom_conaffinity[cam] == 0


def test_the_camera_never_draws_its_own_sphere() -> None:
    s = load_scene()
    d = mujoco.MjData(s.model)
    mujoco.mj_forward(s.model, d)
    renderer = Renderer(s.model, CameraConfig())
    try:
        renderer.render(d)
        drawn = renderer.scene
        objects = {(int(drawn.geoms[i].objtype), int(drawn.geoms[i].objid)) for i in range(drawn.ngeom)}
    finally:
        renderer.close()
    assert (int(mujoco.mjtObj.mjOBJ_GEOM), geom(s.model, "link_2")) in objects  # the arm is drawn ...
    assert (int(mujoco.mjtObj.mjOBJ_GEOM), geom(s.model, "camera_link")) not in objects  # ... its camera not


def test_steps_two_seconds_of_random_controls_without_warnings() -> None:
    s = load_scene()
    m, d = s.model, mujoco.MjData(s.model)
    rng = np.random.default_rng(0)
    for k in range(2000):
        if k % 100 == 0:
            d.ctrl[s.position_actuators] = rng.uniform(-math.pi, math.pi, 2)
            d.ctrl[s.velocity_actuators] = rng.uniform(-1, 1, 2)
        mujoco.mj_step(m, d)
    assert warnings_of(d) == [0] * len(d.warning)
    assert np.isfinite(d.qpos).all()
    assert np.abs(d.qfrc_actuator).max() <= 30 + 1e-9


@pytest.mark.parametrize(
    "start,goal", [((0, 0), (1.57, 1.57)), ((0, 1.57), (0, -1.57)), ((1, 2.5), (-2, -2.5)), ((0, 0), (3, 3))]
)
def test_servo_tracks_a_jerk_limited_reference(start, goal) -> None:
    s = load_scene()
    m, d = s.model, mujoco.MjData(s.model)
    d.qpos[:] = start
    d.ctrl[s.position_actuators] = start
    mujoco.mj_forward(m, d)
    stepper = Stepper(JointLimits.uniform(2, 1.0, 2.0, 10.0), 0.001, start)
    plan = stepper.move_to(goal)
    moving_error = 0.0
    for _ in range(int(plan.duration * 1000) + 1):
        p, v, _ = stepper.step()
        d.ctrl[s.position_actuators] = p
        d.ctrl[s.velocity_actuators] = v
        mujoco.mj_step(m, d)
        moving_error = max(moving_error, float(np.abs(d.qpos - p).max()))
    for _ in range(300):
        mujoco.mj_step(m, d)
    assert moving_error <= 0.01
    assert np.abs(d.qpos - goal).max() <= 0.002
    assert warnings_of(d) == [0] * len(d.warning)


def render_at(q) -> np.ndarray:
    s = load_scene()
    d = mujoco.MjData(s.model)
    d.qpos[s.qpos] = q
    mujoco.mj_forward(s.model, d)
    renderer = Renderer(s.model, CameraConfig())
    try:
        return renderer.render(d)
    finally:
        renderer.close()
        renderer.close()  # closing twice is harmless


def test_camera_sees_a_uniform_sky_at_home() -> None:
    image = render_at((0.0, 0.0))
    assert image.shape == (480, 640, 3) and image.dtype == np.uint8
    assert not image.flags.writeable
    assert (image == image[0, 0]).all()
    assert image[0, 0] == pytest.approx([178, 178, 178], abs=1)  # rgb 0.7 0.7 0.7


def test_camera_sees_the_three_numbers_after_looking_away() -> None:
    image = render_at((1.57, 1.57)).astype(int)
    assert not (image == image[0, 0]).all()
    sky = (image == [178, 178, 178]).all(axis=2)
    neutral = image.max(axis=2) - image.min(axis=2) <= 2  # the boxes are grey; the ground is green
    box = neutral & ~sky & (image.min(axis=2) > 60)
    glyph_ink = neutral & (image.max(axis=2) < 60)
    # Three separate boxes side by side, each well in view ...
    columns = box.any(axis=0)
    starts = np.flatnonzero(np.diff(np.r_[0, columns.astype(int)]) == 1)
    ends = np.flatnonzero(np.diff(np.r_[columns.astype(int), 0]) == -1)
    assert len(starts) == 3 and all(e - s > 40 for s, e in zip(starts, ends))
    # ... each with a dark glyph on it; "1" is narrower than "2" and "3".
    widths = []
    for s, e in zip(starts, ends):
        rows = box[:, s : e + 1].any(axis=1)
        glyph = glyph_ink[rows, s : e + 1]
        assert glyph.sum() > 150
        widths.append(np.ptp(np.flatnonzero(glyph.any(axis=0))))
    assert widths[0] < 0.5 * widths[1] and widths[0] < 0.5 * widths[2]


def test_the_boxes_are_lit_as_in_gazebo() -> None:
    """Each face: ambient 0.4 plus the sun's diffuse 0.8 times cos(incidence), white material."""
    image = render_at((1.57, 1.57)).astype(int)
    d = np.array([-0.5, 0.1, -0.9])
    towards_sun = -d / np.linalg.norm(d)
    level = lambda normal: 255 * (0.4 + 0.8 * max(float(np.dot(normal, towards_sun)), 0.0))
    row = image[240]  # through the middle of the boxes
    front = level([0, -1, 0])  # the digit faces: 122
    side_lit, side_dark = level([1, 0, 0]), level([-1, 0, 0])  # box 1's +x face 201, box 3's -x face 102
    values = {int(v) for v in row[:, 0] if 80 < v < 255 and v != 178}
    for expected in (front, side_lit, side_dark):
        assert any(abs(v - expected) <= 2 for v in values), (expected, sorted(values))
    assert (row[:, 0] == round(front)).sum() > 100  # most of what the camera sees of the boxes


def test_shadows_are_an_option() -> None:
    s = load_scene()
    d = mujoco.MjData(s.model)
    d.qpos[s.qpos] = (1.57, 1.57)
    mujoco.mj_forward(s.model, d)
    plain = Renderer(s.model, CameraConfig())
    try:
        without = plain.render(d).astype(int)
        assert not plain.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW]
    finally:
        plain.close()
    assert s.model.vis.quality.shadowsize == 0  # the scene ships none: fast by default
    shaded = Renderer(s.model, CameraConfig(shadows=True))
    try:
        assert s.model.vis.quality.shadowsize == 2048  # sized after compile, before the GL context
        assert shaded.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW]
        with_shadows = shaded.render(d).astype(int)
    finally:
        shaded.close()
    darkened = with_shadows.sum(axis=2) < 0.5 * without.sum(axis=2)
    assert darkened.sum() > 1000  # the arm's shadow on the ground
    with pytest.raises(ValueError, match="camera shadows must be a bool"):
        CameraConfig(shadows="yes")  # type: ignore[arg-type]


@pytest.mark.parametrize("width,height", [(320, 320), (320, 160), (160, 320), (640, 480)])
def test_camera_keeps_its_horizontal_fov_at_other_resolutions(width: int, height: int) -> None:
    s = load_scene()
    renderer = Renderer(s.model, CameraConfig(width=width, height=height, fov=1.2))
    renderer.close()
    # The pinhole rule: tan(fovy / 2) / tan(fovx / 2) = height / width.
    fovy = math.radians(s.model.cam_fovy[s.camera("rgb_camera")])
    assert math.tan(fovy / 2) / math.tan(1.2 / 2) == pytest.approx(height / width, rel=1e-9)


def test_unknown_scene_names_the_alternatives() -> None:
    with pytest.raises(SceneError, match="unknown scene 'nope'; embedded scenes: simple_arm"):
        load_scene("nope")


def test_broken_mjcf_gives_the_mujoco_message(tmp_path) -> None:
    bad = tmp_path / "broken.xml"
    bad.write_text("<mujoco><worldbody><body><geom type='sphere'/></worldbody></mujoco>")
    with pytest.raises(SceneError, match=r"broken.xml' does not compile: .*"):
        load_scene(bad)
    with pytest.raises(SceneError, match="does not exist"):
        load_scene(tmp_path / "missing.xml")


def test_scene_without_the_arm_is_refused(tmp_path) -> None:
    f = tmp_path / "empty.xml"
    f.write_text("<mujoco><worldbody><geom type='plane' size='1 1 1'/></worldbody></mujoco>")
    with pytest.raises(SceneError, match="has no position servo on any joint \\(found: no actuator at all\\)"):
        load_scene(f)


def test_loading_an_mjmodel_never_changes_the_callers_model() -> None:
    original = load_scene().model
    before = original.opt.disableflags
    s = load_scene(original)
    assert s.model is not original and original.opt.disableflags == before
