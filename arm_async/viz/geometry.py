"""The arm's model as Foxglove sees it: a frame per body, its geometry, and forward kinematics.

Frames are the model's bodies by name (``world`` at the root; an unnamed body is ``body_<id>``),
each a child of its parent body, plus one frame per named camera (MuJoCo's camera axes: it looks
along -z, image up is +y) and that camera's ``<name>_optical`` frame (z forward, x right, y down:
what an image's ``frame_id`` and a ``CameraCalibration`` mean).

The geometry is one ``SceneEntity`` per body, locked to the body's frame, with the visible geoms
(groups 0-2; MuJoCo hides group 3 and up, where models keep collision geoms) as primitives: box →
cube, sphere and ellipsoid → sphere, cylinder → cylinder, capsule → a cylinder and two spheres,
plane → a thin cube (an infinite plane as 40 m), mesh → a ``ModelPrimitive`` carrying the compiled
mesh as binary STL (flat shaded; MuJoCo's textures are not carried, colours are the geom's or its
material's). Height fields and SDFs are left out.

Forward kinematics runs on a ``Kinematics`` object's own ``MjData`` of the arm's model: the arm's
``MjData`` belongs to its stepping task.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, TypedDict

import numpy as np

from .._mujoco import mujoco

if TYPE_CHECKING:  # foxglove is the viz extra's, imported where it is used
    from foxglove.messages import CubePrimitive, CylinderPrimitive, ModelPrimitive, Pose, SceneEntity, SpherePrimitive

    class _Primitives(TypedDict):
        """A body's primitives, by the ``SceneEntity`` field that carries them."""

        cubes: list[CubePrimitive]
        spheres: list[SpherePrimitive]
        cylinders: list[CylinderPrimitive]
        models: list[ModelPrimitive]

__all__ = ("DEFAULT_RGBA", "Frame", "Kinematics", "add_geom", "body_names", "geom_rgba", "mesh_stl", "no_primitives",
           "scene_entities")

#: MuJoCo's default geom colour: a geom that keeps it shows its material's colour instead.
DEFAULT_RGBA = (0.5, 0.5, 0.5, 1.0)
#: Geom groups a renderer shows by default.
VISIBLE_GROUPS = range(3)
#: Size of an infinite plane in the 3D view [m].
PLANE_SIZE = 40.0
#: Thickness of a plane in the 3D view [m].
PLANE_THICKNESS = 0.002

# Optical frame (z forward, x right, y down) in a MuJoCo camera frame (-z forward, x right, y up):
# a half turn about x, as the quaternion (w, x, y, z).
_OPTICAL = (0.0, 1.0, 0.0, 0.0)

Frame = tuple[str, str, tuple[float, float, float], tuple[float, float, float, float]]
"""(parent, child, translation [m], rotation quaternion (w, x, y, z))."""


def _name(model: mujoco.MjModel, kind: mujoco.mjtObj, i: int, prefix: str) -> str:
    return mujoco.mj_id2name(model, kind, i) or f"{prefix}_{i}"


def body_names(model: mujoco.MjModel) -> tuple[str, ...]:
    """Frame name of every body, by body id (``world`` first)."""
    return tuple(_name(model, mujoco.mjtObj.mjOBJ_BODY, i, "body") for i in range(model.nbody))


def camera_names(model: mujoco.MjModel) -> tuple[str, ...]:
    """Frame name of every camera, by camera id."""
    return tuple(_name(model, mujoco.mjtObj.mjOBJ_CAMERA, i, "camera") for i in range(model.ncam))


def _relative(p_parent: np.ndarray, q_parent: np.ndarray, p_child: np.ndarray, q_child: np.ndarray
              ) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """The child's pose in the parent's frame, from both poses in the world."""
    inv = np.empty(4)
    mujoco.mju_negQuat(inv, q_parent)
    t = np.empty(3)
    mujoco.mju_rotVecQuat(t, p_child - p_parent, inv)
    q = np.empty(4)
    mujoco.mju_mulQuat(q, inv, q_child)
    return (float(t[0]), float(t[1]), float(t[2])), (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


class Kinematics:
    """Forward kinematics of the arm's model on an ``MjData`` of its own.

    Args:
        model: The arm's model (``arm.model``); only read.
        joints: The arm's joints, in the order of the joint states' positions.
        home_key: A keyframe to start the other joints from (``-1``: the model's ``qpos0``).
    """

    def __init__(self, model: mujoco.MjModel, joints: Sequence[str], home_key: int = -1) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        if home_key >= 0:
            mujoco.mj_resetDataKeyframe(model, self.data, home_key)
        ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name) for name in joints]
        if any(i < 0 for i in ids):
            missing = [n for n, i in zip(joints, ids, strict=True) if i < 0]
            raise ValueError(f"the model has no joint named {', '.join(map(repr, missing))}")
        self._qpos = np.array([model.jnt_qposadr[i] for i in ids], dtype=int)
        others = set(range(model.nq)) - set(self._qpos.tolist())
        self.others = np.array(sorted(others), dtype=int)
        """qpos indices of joints that are not the arm's (free objects, passive joints)."""
        self.bodies = body_names(model)
        self.cameras = camera_names(model)
        self._parents = model.body_parentid.copy()
        mujoco.mj_kinematics(model, self.data)

    def set_others(self, qpos: np.ndarray) -> None:
        """Take the joints that are not the arm's from a full ``qpos`` (from ``call_in_sim``)."""
        if self.others.size:
            self.data.qpos[self.others] = qpos[self.others]

    def update(self, position: Sequence[float]) -> None:
        """Pose every body for the arm's joint ``position`` [rad or m]."""
        self.data.qpos[self._qpos] = position
        mujoco.mj_kinematics(self.model, self.data)

    def frames(self) -> list[Frame]:
        """Every body's pose in its parent's frame, then every camera's (and its optical frame)."""
        d, names = self.data, self.bodies
        xpos, xquat = d.xpos, d.xquat
        out: list[Frame] = []
        for i in range(1, self.model.nbody):
            p = int(self._parents[i])
            t, q = _relative(xpos[p], xquat[p], xpos[i], xquat[i])
            out.append((names[p], names[i], t, q))
        m = self.model
        for c, name in enumerate(self.cameras):
            body = int(m.cam_bodyid[c])
            pos, quat = m.cam_pos[c], m.cam_quat[c]
            out.append((names[body], name, (float(pos[0]), float(pos[1]), float(pos[2])),
                        (float(quat[0]), float(quat[1]), float(quat[2]), float(quat[3]))))
            out.append((name, f"{name}_optical", (0.0, 0.0, 0.0), _OPTICAL))
        return out


def mesh_stl(model: mujoco.MjModel, mesh: int) -> bytes:
    """The compiled mesh ``mesh`` as binary STL, in the mesh's frame (the geom's frame) [m]."""
    start, count = int(model.mesh_vertadr[mesh]), int(model.mesh_vertnum[mesh])
    fstart, fcount = int(model.mesh_faceadr[mesh]), int(model.mesh_facenum[mesh])
    verts = np.asarray(model.mesh_vert[start:start + count], dtype=np.float32)
    faces = np.asarray(model.mesh_face[fstart:fstart + fcount], dtype=np.int64)
    tri = verts[faces]  # (F, 3, 3)
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)
    record = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")])
    body = np.zeros(fcount, dtype=record)
    body["normal"] = normals
    body["vertices"] = tri
    header = b"arm_async: MuJoCo mesh".ljust(80, b" ") + np.uint32(fcount).tobytes()
    return header + body.tobytes()


def _rgba(model: mujoco.MjModel, geom: int) -> tuple[float, float, float, float]:
    rgba = tuple(float(x) for x in model.geom_rgba[geom])
    mat = int(model.geom_matid[geom])
    if mat >= 0 and all(math.isclose(a, b, abs_tol=1e-6) for a, b in zip(rgba, DEFAULT_RGBA, strict=True)):
        rgba = tuple(float(x) for x in model.mat_rgba[mat])
    return rgba  # type: ignore[return-value]


def _pose(pos: np.ndarray, quat: np.ndarray, dz: float = 0.0) -> Pose:
    """A Foxglove ``Pose`` at ``pos`` and ``quat`` (w, x, y, z), moved ``dz`` along its own z [m]."""
    from foxglove.messages import Pose, Quaternion, Vector3

    offset = np.zeros(3)
    if dz:
        mujoco.mju_rotVecQuat(offset, np.array([0.0, 0.0, dz]), quat)
    p = pos + offset
    return Pose(position=Vector3(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                orientation=Quaternion(w=float(quat[0]), x=float(quat[1]), y=float(quat[2]), z=float(quat[3])))


def no_primitives() -> _Primitives:
    """An empty set of primitives, by the ``SceneEntity`` field that carries them."""
    return {"cubes": [], "spheres": [], "cylinders": [], "models": []}


def geom_rgba(model: mujoco.MjModel, geom: int) -> tuple[float, float, float, float]:
    """The colour a renderer shows geom ``geom`` in: its own, or its material's (r, g, b, a in [0, 1])."""
    return _rgba(model, geom)


def add_geom(prims: _Primitives, model: mujoco.MjModel, geom: int, pos: np.ndarray, quat: np.ndarray,
             rgba: tuple[float, float, float, float], stl: dict[int, bytes] | None = None) -> bool:
    """Append geom ``geom`` of ``model`` to ``prims`` as primitives at ``pos`` [m] and ``quat``
    (w, x, y, z) in the entity's frame, in colour ``rgba``; a mesh as STL (cached by mesh id in
    ``stl``; None: meshes are left out). Returns whether it was drawn (height fields and SDFs are not)."""
    from foxglove.messages import Color, CubePrimitive, CylinderPrimitive, ModelPrimitive, SpherePrimitive, Vector3

    g = mujoco.mjtGeom
    kind = int(model.geom_type[geom])
    size = model.geom_size[geom]
    color = Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])

    def pose(dz: float = 0.0) -> Pose:
        return _pose(pos, quat, dz)

    if kind == g.mjGEOM_BOX:
        prims["cubes"].append(CubePrimitive(pose=pose(), size=Vector3(x=2 * size[0], y=2 * size[1], z=2 * size[2]),
                                            color=color))
    elif kind == g.mjGEOM_SPHERE:
        d = 2 * float(size[0])
        prims["spheres"].append(SpherePrimitive(pose=pose(), size=Vector3(x=d, y=d, z=d), color=color))
    elif kind == g.mjGEOM_ELLIPSOID:
        prims["spheres"].append(SpherePrimitive(pose=pose(), size=Vector3(x=2 * size[0], y=2 * size[1], z=2 * size[2]),
                                                color=color))
    elif kind in (g.mjGEOM_CYLINDER, g.mjGEOM_CAPSULE):
        d, h = 2 * float(size[0]), float(size[1])
        prims["cylinders"].append(CylinderPrimitive(pose=pose(), size=Vector3(x=d, y=d, z=2 * h), bottom_scale=1.0,
                                                    top_scale=1.0, color=color))
        if kind == g.mjGEOM_CAPSULE:
            for end in (-h, h):
                prims["spheres"].append(SpherePrimitive(pose=pose(end), size=Vector3(x=d, y=d, z=d), color=color))
    elif kind == g.mjGEOM_PLANE:
        sx = 2 * float(size[0]) if size[0] > 0 else PLANE_SIZE
        sy = 2 * float(size[1]) if size[1] > 0 else PLANE_SIZE
        prims["cubes"].append(CubePrimitive(pose=pose(-PLANE_THICKNESS / 2),
                                            size=Vector3(x=sx, y=sy, z=PLANE_THICKNESS), color=color))
    elif kind == g.mjGEOM_MESH and stl is not None:
        mesh = int(model.geom_dataid[geom])
        if mesh not in stl:
            stl[mesh] = mesh_stl(model, mesh)
        prims["models"].append(ModelPrimitive(pose=pose(), scale=Vector3(x=1.0, y=1.0, z=1.0), color=color,
                                              override_color=True, media_type="model/stl", data=stl[mesh]))
    else:
        return False
    return True


def scene_entities(model: mujoco.MjModel, meshes: bool = True) -> list[SceneEntity]:
    """The model's visible geometry as Foxglove ``SceneEntity`` messages, one per body that has
    any, each locked to its body's frame (see the module docstring for what maps to what).

    Args:
        model: The arm's model.
        meshes: Carry mesh geoms as embedded STL models (False: leave them out).
    """
    from foxglove.messages import Duration, KeyValuePair, SceneEntity

    names = body_names(model)
    stl: dict[int, bytes] | None = {} if meshes else None
    per_body: dict[int, _Primitives] = {}
    for i in range(model.ngeom):
        if int(model.geom_group[i]) not in VISIBLE_GROUPS:
            continue
        rgba = _rgba(model, i)
        if rgba[3] <= 0.0:
            continue
        prims = per_body.setdefault(int(model.geom_bodyid[i]), no_primitives())
        add_geom(prims, model, i, model.geom_pos[i], model.geom_quat[i], rgba, stl)
    entities: list[SceneEntity] = []
    for body, prims in sorted(per_body.items()):
        entities.append(SceneEntity(
            frame_id=names[body], id=f"body/{names[body]}", lifetime=Duration(sec=0, nsec=0), frame_locked=True,
            metadata=[KeyValuePair(key="body", value=names[body])], **prims,
        ))
    return entities
