"""Loading a scene and finding in it what the arm drives.

A scene for arm_async has two hinge joints ``joint_1`` and ``joint_2``, a position actuator per
joint named ``joint_N_position`` and, optionally, a velocity feed-forward actuator per joint named
``joint_N_velocity``, and (for the camera) a camera named ``rgb_camera``.
"""

from __future__ import annotations

import copy
import os
from contextlib import ExitStack
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

import scenes

from ._mujoco import mujoco
from .errors import SceneError

__all__ = ("CAMERA", "JOINTS", "Scene", "load_scene")

JOINTS = ("joint_1", "joint_2")
CAMERA = "rgb_camera"


@dataclass(frozen=True, eq=False)
class Scene:
    """A compiled model and the indices the stepping task needs.

    Attributes:
        name: Scene name or file path it came from.
        model: The compiled ``MjModel`` (only the stepping task's ``MjData`` uses it).
        joints: Names of the arm's joints, in order.
        qpos: Index of each joint in ``qpos``.
        dof: Index of each joint in ``qvel``.
        position_actuators: Slice of ``ctrl`` for the position servos, in joint order.
        velocity_actuators: Slice of ``ctrl`` for the velocity feed-forward, or None.
        camera: Id of ``rgb_camera``, or -1 when the scene has none.
    """

    name: str
    model: mujoco.MjModel
    joints: tuple[str, ...]
    qpos: np.ndarray
    dof: np.ndarray
    position_actuators: slice
    velocity_actuators: slice | None
    camera: int

    @property
    def timestep(self) -> float:
        """Physics timestep [s]."""
        return float(self.model.opt.timestep)

    def home(self) -> tuple[float, ...]:
        """Joint angles of the ``home`` keyframe (zeros when there is none) [rad]."""
        key = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, "home")
        qpos = self.model.key_qpos[key] if key >= 0 else self.model.qpos0
        return tuple(qpos[self.qpos].tolist())


def load_scene(scene: str | os.PathLike[str] | mujoco.MjModel = scenes.DEFAULT) -> Scene:
    """Compile ``scene``: an embedded scene's name, a path to an MJCF file, or an ``MjModel``.

    Raises:
        SceneError: unknown name, unreadable or invalid MJCF, or a model the arm cannot drive.
    """
    if isinstance(scene, mujoco.MjModel):
        return _index("<MjModel>", copy.copy(scene))  # the arm adjusts its model: never the caller's
    name = os.fspath(scene)
    with ExitStack() as stack:
        if name in scenes.available():
            ref = resources.files(scenes) / name / "scene.xml"
            path = stack.enter_context(resources.as_file(ref))
        elif name.endswith(".xml") or os.sep in name:
            path = Path(name)
            if not path.is_file():
                raise SceneError(f"scene file {name!r} does not exist")
        else:
            raise SceneError(
                f"unknown scene {name!r}; embedded scenes: {', '.join(scenes.available())} "
                "(or pass a path to an MJCF .xml file)"
            )
        try:
            model = mujoco.MjModel.from_xml_path(str(path))
        except ValueError as exc:
            raise SceneError(f"scene {name!r} does not compile: {exc}") from None
    return _index(name, model)


def _index(name: str, model: mujoco.MjModel) -> Scene:
    qpos, dof = [], []
    for joint in JOINTS:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
        if jid < 0:
            raise SceneError(f"scene {name!r} has no joint named {joint!r}; the arm needs {JOINTS}")
        if model.jnt_type[jid] != mujoco.mjtJoint.mjJNT_HINGE:
            raise SceneError(f"scene {name!r}: joint {joint!r} must be a hinge")
        qpos.append(int(model.jnt_qposadr[jid]))
        dof.append(int(model.jnt_dofadr[jid]))
    positions = _actuators(name, model, "position", required=True)
    velocities = _actuators(name, model, "velocity", required=False)
    # Let divergence show instead of being silently reset, so goals can abort with the reason.
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
    camera = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, CAMERA)
    return Scene(name, model, JOINTS, np.array(qpos), np.array(dof), positions, velocities, int(camera))


def _actuators(name: str, model: mujoco.MjModel, kind: str, *, required: bool) -> slice | None:
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{j}_{kind}") for j in JOINTS]
    if all(i < 0 for i in ids) and not required:
        return None
    wanted = [f"{j}_{kind}" for j in JOINTS]
    if any(i < 0 for i in ids) or list(np.diff(ids)) != [1] * (len(ids) - 1):
        raise SceneError(
            f"scene {name!r} needs actuators {wanted} next to each other in that order "
            f"(found ids {ids})"
        )
    return slice(ids[0], ids[-1] + 1)
