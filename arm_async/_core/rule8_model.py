"""Safety rule 8's model analysis: the private model with the keep-out boxes, the pairs, the reach.

* ``private_model``: a copy of the arm's model, the keep-out boxes added as static box geoms of
  a body appended last to the world body (so every index of the scene's own model stays the same).
  A scene given as an ``MjModel`` or ``.mjb`` has no MJCF to add them to (``ConfigError``).
* ``candidate_pairs``: every pair of collision geoms that MuJoCo's collision filter lets collide
  (``contype`` / ``conaffinity``, not one welded body, not parent and child unless the model
  disables that filter, not ``<exclude>``\\d; or named by a ``<pair>``) and that the arm's joints
  move relative to each other.
* ``reach_table``: per geom and arm joint, an upper bound, over every configuration, of how far any
  point of the geom can be from the joint's axis (1 for a slide joint): turning joint ``j`` by
  ``dq`` moves each point of ``g`` by at most ``|dq| * reach[g, j]``.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .._mujoco import mujoco
from ..errors import ConfigError
from ..keep_out import KeepOut
from ..scene import Scene, embedded_scenes, scenes_folder

__all__ = ("KEEP_OUT_BODY", "candidate_pairs", "moved_by", "private_model", "reach_table", "scene_file")

#: Name of the body that holds the keep-out boxes in the private model.
KEEP_OUT_BODY = "arm_async_keep_out"

_HINGE, _SLIDE, _BALL = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE),
                         int(mujoco.mjtJoint.mjJNT_BALL))


def scene_file(scene: Scene) -> Path | None:
    """The MJCF file ``scene`` was compiled from, or None (an ``MjModel`` or a ``.mjb`` model)."""
    if scene.name in embedded_scenes():
        return scenes_folder() / scene.name / "scene.xml"
    if not scene.name.endswith(".mjb") and scene.name != "<MjModel>":
        path = Path(scene.name)
        return path if path.is_file() else None
    return None


def private_model(scene: Scene, boxes: Sequence[KeepOut]) -> mujoco.MjModel:
    """A copy of ``scene``'s model with ``boxes`` as static geoms in a body appended last."""
    if not boxes:
        return copy.copy(scene.model)
    path = scene_file(scene)
    if path is None:
        raise ConfigError(
            f"keep-out boxes need the scene as an MJCF .xml file (they are added to its model); scene "
            f"{scene.name!r} is a compiled model: open the arm on its .xml file, or without keep_out"
        )
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except ValueError as exc:  # (not MJCF after all: a compiled model under another name)
        raise ConfigError(f"keep-out boxes need the scene as an MJCF .xml file; {path} does not parse as one "
                          f"({exc})") from None
    body = spec.worldbody.add_body(name=KEEP_OUT_BODY)
    for i, box in enumerate(boxes):
        body.add_geom(name=f"{KEEP_OUT_BODY}_{i + 1}", type=mujoco.mjtGeom.mjGEOM_BOX, pos=list(box.center),
                      size=list(box.half_size), contype=-1, conaffinity=-1, group=5, rgba=[1, 0.2, 0.2, 0.3])
    model = spec.compile()
    base = scene.model
    if model.ngeom != base.ngeom + len(boxes) or model.nbody != base.nbody + 1 or model.nq != base.nq:
        raise ConfigError(f"scene {scene.name!r}: its MJCF file compiles to another model than the arm's; "
                          "keep-out boxes cannot be added to it")
    return model


def _ball_through(kind: int, anchor: np.ndarray, axis: np.ndarray, low: float, high: float,
                  center: np.ndarray, radius: float) -> tuple[np.ndarray, float]:
    """A ball holding every image of the ball (``center``, ``radius``) under one joint, in the
    joint's body frame before that joint: a hinge turns it about its axis, a slide moves it."""
    if kind == _HINGE:
        rel = center - anchor
        along = float(rel @ axis)
        return anchor + along * axis, radius + float(np.linalg.norm(rel - along * axis))
    if kind == _SLIDE:
        return center + 0.5 * (low + high) * axis, radius + 0.5 * (high - low)
    if kind == _BALL:
        return anchor.copy(), radius + float(np.linalg.norm(center - anchor))
    return center, math.inf  # a free joint: nothing above it is an arm joint


def reach_table(model: mujoco.MjModel, arm_joints: Sequence[int]) -> np.ndarray:
    """``reach[g, k]``: an upper bound, over every configuration, of how far any point of geom ``g``
    is from the axis of arm joint ``arm_joints[k]`` [m] (1 for a slide joint, 0 for a joint that
    does not move ``g``)."""
    column = {jid: k for k, jid in enumerate(arm_joints)}
    reach = np.zeros((model.ngeom, len(arm_joints)))
    for g in range(model.ngeom):
        plane = int(model.geom_type[g]) == int(mujoco.mjtGeom.mjGEOM_PLANE)
        center = np.array(model.geom_pos[g], dtype=float)
        radius = math.inf if plane else float(model.geom_rbound[g])
        body = int(model.geom_bodyid[g])
        while body > 0:
            first, count = int(model.body_jntadr[body]), int(model.body_jntnum[body])
            for jid in range(first + count - 1, first - 1, -1):  # the last joint applies innermost
                kind = int(model.jnt_type[jid])
                anchor, axis = np.array(model.jnt_pos[jid], float), np.array(model.jnt_axis[jid], float)
                if model.jnt_limited[jid]:
                    low, high = float(model.jnt_range[jid, 0]), float(model.jnt_range[jid, 1])
                else:
                    low, high = -math.inf, math.inf
                if jid in column:
                    if kind == _SLIDE:
                        reach[g, column[jid]] = 1.0
                    else:
                        rel = center - anchor
                        along = float(rel @ axis)
                        reach[g, column[jid]] = radius + float(np.linalg.norm(rel - along * axis))
                center, radius = _ball_through(kind, anchor, axis, low, high, center, radius)
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, model.body_quat[body])
            center = np.array(model.body_pos[body], float) + rot.reshape(3, 3) @ center
            body = int(model.body_parentid[body])
    return reach


def moved_by(model: mujoco.MjModel, arm_joints: Sequence[int]) -> np.ndarray:
    """``moved[b, k]``: whether arm joint ``arm_joints[k]`` moves body ``b``."""
    moved = np.zeros((model.nbody, len(arm_joints)), dtype=bool)
    owned: dict[int, list[int]] = {}
    for k, jid in enumerate(arm_joints):
        owned.setdefault(int(model.jnt_bodyid[jid]), []).append(k)
    for b in range(model.nbody):
        x = b
        while x > 0:
            for k in owned.get(x, ()):
                moved[b, k] = True
            x = int(model.body_parentid[x])
    return moved


def candidate_pairs(model: mujoco.MjModel, moved: np.ndarray) -> list[tuple[int, int]]:
    """The geom pairs MuJoCo's collision filter lets collide that the arm moves relative to each
    other (``g1 < g2``)."""
    weld, parent = model.body_weldid, model.body_parentid
    filter_parent = not (int(model.opt.disableflags) & int(mujoco.mjtDisableBit.mjDSBL_FILTERPARENT))
    excluded = {(int(s) >> 16, int(s) & 0xFFFF) for s in model.exclude_signature}
    explicit = {tuple(sorted((int(a), int(b)))) for a, b in zip(model.pair_geom1, model.pair_geom2, strict=True)}
    contype, conaffinity = model.geom_contype, model.geom_conaffinity
    colliding = [g for g in range(model.ngeom) if contype[g] or conaffinity[g]]
    pairs = []
    for i, g1 in enumerate(colliding):
        b1 = int(model.geom_bodyid[g1])
        for g2 in colliding[i + 1:]:
            b2 = int(model.geom_bodyid[g2])
            if (moved[b1] == moved[b2]).all():
                continue  # the arm moves both alike, or neither: their distance never changes
            if (g1, g2) in explicit:
                pairs.append((g1, g2))
                continue
            w1, w2 = int(weld[b1]), int(weld[b2])
            if w1 == w2 or not (contype[g1] & conaffinity[g2] or contype[g2] & conaffinity[g1]):
                continue
            if filter_parent and w1 != 0 and w2 != 0 and (w1 == weld[parent[w2]] or w2 == weld[parent[w1]]):
                continue
            if (min(b1, b2), max(b1, b2)) in excluded:
                continue
            pairs.append((g1, g2))
    return pairs


