"""Loading a scene and finding in it the arm to drive.

Any MJCF arm works whose joints are hinge or slide joints, each driven by a position servo: a
MuJoCo ``<position>`` actuator, or a ``<general>`` actuator with an affine bias as MuJoCo Menagerie
writes them (``gaintype="fixed" biastype="affine" gainprm="kp" biasprm="0 -kp -kv"``). By default
the arm's joints are the joints those servos drive, in actuator order; ``joints=(...)`` picks some.
A joint may also have a velocity servo (``<velocity>``, ``biasprm="0 0 -kv"``): the stepping task
then writes the reference velocity into it as feed-forward. A joint without one gets the same
feed-forward through its position setpoint instead: ``ctrl = p + (kv·v + bias) / kp``, where ``bias``
is the joint's Coriolis and uncompensated gravity force (``qfrc_bias - qfrc_gravcomp``), so a stiff
servo with damping tracks a moving reference without lag or sag.

A model that cannot be driven this way (motor actuators only, tendon transmissions, ball joints, a
named joint without a servo, a velocity-controlled ``intvelocity``) raises ``SceneError`` saying what
was found and what is needed.
"""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Sequence
from contextlib import ExitStack
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from . import scenes
from ._mujoco import mujoco
from .errors import SceneError

__all__ = ("CAMERA", "JOINTS", "LESSON", "Scene", "find_camera", "load_scene")

#: The lesson's scene, joints and camera.
LESSON = "simple_arm"
JOINTS = ("joint_1", "joint_2")
CAMERA = "rgb_camera"

_REL = 1e-9  # relative tolerance when recognising -kp in biasprm

NEEDS = (
    "arm_async needs, per arm joint, a position servo: <position joint=... kp=.../> or <general "
    "joint=... gaintype=\"fixed\" biastype=\"affine\" gainprm=\"kp\" biasprm=\"0 -kp -kv\"/>"
)


@dataclass(frozen=True, eq=False)
class Scene:
    """A compiled model and what the stepping task needs to drive its arm.

    Attributes:
        name: Scene name or file path it came from.
        model: The compiled ``MjModel`` (only the stepping task's ``MjData`` uses it).
        joints: Names of the arm's joints, in order.
        slide: Per joint, whether it is a slide joint (positions in m) rather than a hinge (rad).
        qpos: Index of each joint in ``qpos`` (a slice when they are contiguous).
        dof: Index of each joint in ``qvel``.
        position_actuators: Index in ``ctrl`` of each joint's position servo.
        velocity_actuators: Index in ``ctrl`` of each joint's velocity servo, or None when not every
            joint has one (then the feed-forward goes through the position setpoint).
        kp: Position servo stiffness per joint [N·m/rad or N/m].
        kv: Position servo damping per joint [N·m·s/rad or N·s/m] (0 when it has none).
        ranges: Per joint, its ``range`` when the joint is limited, else None [rad or m].
        velocity_limits: Per joint, the largest |ctrl| of its velocity servo when that is limited,
            else None [rad/s or m/s].
        home_key: Id of the ``home`` keyframe, or -1.
    """

    name: str
    model: mujoco.MjModel
    joints: tuple[str, ...]
    slide: tuple[bool, ...]
    qpos: slice | np.ndarray
    dof: slice | np.ndarray
    position_actuators: slice | np.ndarray
    velocity_actuators: slice | np.ndarray | None
    kp: np.ndarray
    kv: np.ndarray
    ranges: tuple[tuple[float, float] | None, ...]
    velocity_limits: tuple[float | None, ...]
    home_key: int

    @property
    def timestep(self) -> float:
        """Physics timestep = control period [s]."""
        return float(self.model.opt.timestep)

    @property
    def dofs(self) -> int:
        """Number of arm joints."""
        return len(self.joints)

    @property
    def is_lesson(self) -> bool:
        """Whether this is the lesson's simple_arm (its parameters keep the lesson's defaults)."""
        return self.name == LESSON

    @property
    def servo_block(self) -> slice | None:
        """``ctrl`` slice of the position servos followed by the velocity servos when they lie
        that way (simple_arm), so one write sets both; else None."""
        pos, vel = self.position_actuators, self.velocity_actuators
        if isinstance(pos, slice) and isinstance(vel, slice) and pos.stop == vel.start:
            return slice(pos.start, vel.stop)
        return None

    @property
    def feedforward(self) -> bool:
        """Whether the velocity feed-forward goes through the position setpoint."""
        return self.velocity_actuators is None

    def home(self) -> tuple[float, ...]:
        """Joint positions of the ``home`` keyframe, or zeros when there is none [rad or m]."""
        if self.home_key < 0:
            return (0.0,) * self.dofs
        return tuple(self.model.key_qpos[self.home_key][self.qpos].tolist())

    def camera(self, name: str) -> int:
        """Id of the camera ``name``; ``SceneError`` listing the named cameras when there is none."""
        return find_camera(self.model, name, self.name)


def find_camera(model: mujoco.MjModel, name: str, scene: str = "<model>") -> int:
    """Id of ``model``'s camera ``name``; ``SceneError`` listing its named cameras when there is none."""
    cid: int = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name)
    if cid < 0:
        names = (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(model.ncam))
        found = ", ".join(repr(c) for c in names if c) or "no named camera"
        raise SceneError(
            f"scene {scene!r} has no camera named {name!r} (it has {found}); open the arm with "
            "camera=False, or camera=CameraConfig(name=...) naming one of its cameras"
        )
    return cid


def load_scene(
    scene: str | os.PathLike[str] | mujoco.MjModel = scenes.DEFAULT, joints: Sequence[str] | None = None
) -> Scene:
    """Compile ``scene`` (an embedded scene's name, a path to an MJCF file, or an ``MjModel``) and
    find its arm: ``joints`` names them, in order; by default, the joints of its position servos.

    Raises:
        SceneError: unknown name, unreadable or invalid MJCF, or a model the arm cannot drive.
    """
    if isinstance(scene, mujoco.MjModel):
        return _index("<MjModel>", copy.copy(scene), joints)  # the arm adjusts its model: never the caller's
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
    return _index(name, model, joints)


def _name(model: mujoco.MjModel, kind: mujoco.mjtObj, i: int) -> str:
    return mujoco.mj_id2name(model, kind, i) or f"#{i}"


def _describe(model: mujoco.MjModel, i: int) -> str:
    """An actuator, the way a user wrote it, for error messages."""
    name = _name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i)
    trn = int(model.actuator_trntype[i])
    if trn != int(mujoco.mjtTrn.mjTRN_JOINT):
        what = {int(mujoco.mjtTrn.mjTRN_TENDON): "tendon", int(mujoco.mjtTrn.mjTRN_SITE): "site",
                int(mujoco.mjtTrn.mjTRN_BODY): "body", int(mujoco.mjtTrn.mjTRN_SLIDERCRANK): "slider-crank",
                int(mujoco.mjtTrn.mjTRN_JOINTINPARENT): "joint-in-parent"}.get(trn, "non-joint")
        return f"{name!r} (a {what} transmission)"
    joint = _name(model, mujoco.mjtObj.mjOBJ_JOINT, int(model.actuator_trnid[i, 0]))
    return f"{name!r} ({_kind(model, i)} on joint {joint!r})"


def _kind(model: mujoco.MjModel, i: int) -> str:
    """``"position"``, ``"velocity"``, ``"intvelocity"`` or ``"motor"``-like, from gain and bias."""
    gain, bias = model.actuator_gainprm[i], model.actuator_biasprm[i]
    if int(model.actuator_gaintype[i]) != int(mujoco.mjtGain.mjGAIN_FIXED) or gain[0] <= 0:
        return "other"
    if int(model.actuator_biastype[i]) != int(mujoco.mjtBias.mjBIAS_AFFINE):
        return "motor"
    kp = gain[0]
    if math.isclose(bias[1], -kp, rel_tol=_REL) and bias[0] == 0:
        if int(model.actuator_dyntype[i]) == int(mujoco.mjtDyn.mjDYN_INTEGRATOR):
            return "intvelocity"
        return "position"
    if bias[1] == 0 and bias[0] == 0 and math.isclose(bias[2], -kp, rel_tol=_REL):
        return "velocity"
    return "other"


def _indices(values: list[int]) -> slice | np.ndarray:
    """A slice when ``values`` are contiguous and increasing (fast to index), else an index array."""
    if values and values == list(range(values[0], values[0] + len(values))):
        return slice(values[0], values[-1] + 1)
    return np.array(values, dtype=int)


def _index(name: str, model: mujoco.MjModel, chosen: Sequence[str] | None) -> Scene:
    positions: dict[int, int] = {}  # joint id -> its position servo
    velocities: dict[int, int] = {}  # joint id -> its velocity servo
    unusable: list[str] = []
    for i in range(model.nu):
        kind = _kind(model, i)
        if int(model.actuator_trntype[i]) != int(mujoco.mjtTrn.mjTRN_JOINT) or kind not in ("position", "velocity"):
            unusable.append(_describe(model, i))
            continue
        jid = int(model.actuator_trnid[i, 0])
        if model.actuator_gear[i, 0] != 1.0:
            raise SceneError(f"scene {name!r}: actuator {_describe(model, i)} has gear {model.actuator_gear[i, 0]:g}; "
                             "arm_async drives servos with gear 1")
        table = positions if kind == "position" else velocities
        if jid in table:
            raise SceneError(
                f"scene {name!r}: joint {_name(model, mujoco.mjtObj.mjOBJ_JOINT, jid)!r} has two {kind} servos "
                f"({_describe(model, table[jid])} and {_describe(model, i)}); it needs exactly one"
            )
        table[jid] = i
    if chosen is None:
        if not positions:
            found = "; ".join(unusable) or "no actuator at all"
            raise SceneError(f"scene {name!r} has no position servo on any joint (found: {found}). {NEEDS}")
        jids = sorted(positions, key=positions.__getitem__)  # in actuator order
    else:
        if isinstance(chosen, str) or not chosen:
            raise SceneError(f"joints must be a non-empty sequence of joint names, got {chosen!r}")
        jids = []
        for joint in chosen:
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
            if jid < 0:
                names = [_name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(model.njnt)]
                raise SceneError(f"scene {name!r} has no joint named {joint!r}; its joints: {', '.join(names)}")
            if jid not in positions:
                on = [_describe(model, i) for i in range(model.nu)
                      if int(model.actuator_trntype[i]) == int(mujoco.mjtTrn.mjTRN_JOINT)
                      and model.actuator_trnid[i, 0] == jid]
                found = ", ".join(on) or "no actuator"
                raise SceneError(f"scene {name!r}: joint {joint!r} has no position servo (found {found}). {NEEDS}")
            if jid in jids:
                raise SceneError(f"joints names {joint!r} twice")
            jids.append(jid)
    for jid in jids:
        jtype = int(model.jnt_type[jid])
        if jtype not in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
            kind = {int(mujoco.mjtJoint.mjJNT_BALL): "ball", int(mujoco.mjtJoint.mjJNT_FREE): "free"}.get(jtype, str(jtype))
            raise SceneError(
                f"scene {name!r}: joint {_name(model, mujoco.mjtObj.mjOBJ_JOINT, jid)!r} is a {kind} joint; "
                "arm_async drives hinge and slide joints"
            )
    joints = tuple(_name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in jids)
    pos_ids = [positions[j] for j in jids]
    vel_ids = [velocities[j] for j in jids if j in velocities]
    if 0 < len(vel_ids) < len(jids):
        having = ", ".join(repr(joints[k]) for k, j in enumerate(jids) if j in velocities)
        lacking = ", ".join(repr(joints[k]) for k, j in enumerate(jids) if j not in velocities)
        raise SceneError(
            f"scene {name!r}: joints {having} have a velocity servo but {lacking} none; give every arm "
            "joint a velocity servo (it takes the reference velocity as feed-forward) or none (the "
            "position servo's setpoint carries it), or pick the joints with joints=..."
        )
    kp = np.array([model.actuator_gainprm[i, 0] for i in pos_ids])
    kv = np.array([-model.actuator_biasprm[i, 2] for i in pos_ids])
    ranges = tuple(
        (float(model.jnt_range[j, 0]), float(model.jnt_range[j, 1])) if model.jnt_limited[j] else None for j in jids
    )
    vlimits = tuple(
        float(np.abs(model.actuator_ctrlrange[velocities[j]]).min())
        if j in velocities and model.actuator_ctrllimited[velocities[j]] else None
        for j in jids
    )
    # Let divergence show instead of being silently reset, so goals can abort with the reason.
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
    return Scene(
        name=name,
        model=model,
        joints=joints,
        slide=tuple(int(model.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_SLIDE) for j in jids),
        qpos=_indices([int(model.jnt_qposadr[j]) for j in jids]),
        dof=_indices([int(model.jnt_dofadr[j]) for j in jids]),
        position_actuators=_indices(pos_ids),
        velocity_actuators=_indices(vel_ids) if len(vel_ids) == len(jids) else None,
        kp=kp,
        kv=kv,
        ranges=ranges,
        velocity_limits=vlimits,
        home_key=int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")),
    )
