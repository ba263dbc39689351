"""The safety monitor's own check of Safety rule 8, computed apart from the core's.

The core picks its pairs itself and measures each with ``mj_geomDistance``; this oracle lets
MuJoCo's own collision pipeline pick and measure them: on its own copy of the arm's model (the
keep-out boxes added from ``arm.keep_out`` to the scene's MJCF by its own code), every geom's
margin set to ``collision_margin``, ``mj_collision`` on its own ``MjData`` reports every pair the
model lets collide that is closer than that. The pairs already that close at the first reference
it sees (the base on its floor) are left out, as the rule says. Every control tick's commanded
reference is checked, never the core's plans or pairs.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import TYPE_CHECKING

from .._mujoco import mujoco
from ..scene import embedded_scenes, scenes_folder

if TYPE_CHECKING:
    from ..arm import Arm

__all__ = ("CollisionOracle",)

#: Distance below ``collision_margin`` the oracle lets pass as rounding [m].
SLACK = 1e-9


def _model_of(arm: Arm) -> mujoco.MjModel:
    """The arm's model, with its keep-out boxes as static box geoms when it has any."""
    boxes = arm.keep_out
    if not boxes:
        return copy.copy(arm.model)
    name = arm.scene_name
    path = scenes_folder() / name / "scene.xml" if name in embedded_scenes() else Path(name)
    spec = mujoco.MjSpec.from_file(str(path))
    holder = spec.worldbody.add_body(name="safety_monitor_keep_out")
    for box in boxes:
        holder.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, pos=list(box.center), size=list(box.half_size),
                        contype=0x7FFFFFFF, conaffinity=0x7FFFFFFF)
    return spec.compile()


class CollisionOracle:
    """Rule 8 for one arm: every pair MuJoCo would collide, closer than the margin in force."""

    def __init__(self, arm: Arm) -> None:
        model = _model_of(arm)
        model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        model.opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_OVERRIDE)
        model.geom_gap[:] = 0.0
        model.pair_gap[:] = 0.0
        self.model = model
        self.data = mujoco.MjData(model)
        home = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")
        if home >= 0:
            mujoco.mj_resetDataKeyframe(model, self.data, home)
        self._boxes = arm.model.ngeom  # the first box's geom id
        self._adr = [int(model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)])
                     for j in arm.joint_names]
        self.margin = -1.0
        self._excluded: set[tuple[int, int]] = set()
        self._last: list[float] | None = None

    def set_margin(self, margin: float) -> None:
        """The ``collision_margin`` in force from now [m]."""
        if margin != self.margin:
            self.margin = margin
            m = self.model
            m.geom_margin[:] = margin
            m.body_margin[:] = margin  # (the broadphase's, compiled from the geoms')
            m.pair_margin[:] = margin
            self._last = None

    def _contacts(self, position: list[float]) -> list[tuple[float, int, int]]:
        m, d = self.model, self.data
        for adr, x in zip(self._adr, position, strict=True):
            d.qpos[adr] = x
        mujoco.mj_kinematics(m, d)
        mujoco.mj_collision(m, d)
        if d.warning[int(mujoco.mjtWarning.mjWARN_CONTACTFULL)].number:
            raise AssertionError("the safety monitor's collision check ran out of contact memory")
        if not d.ncon:
            return []
        con = d.contact
        return [(x, min(a, b), max(a, b)) for a, b, x in
                zip(con.geom1.tolist(), con.geom2.tolist(), con.dist.tolist(), strict=True)]

    def start(self, position: list[float], margin: float) -> None:
        """The first reference seen: its pairs closer than ``margin`` [m] are left out from now."""
        self.set_margin(margin)
        self._excluded = {(a, b) for _, a, b in self._contacts(position)}
        self._last = list(position)

    def name(self, g: int) -> str:
        """Geom ``g`` for messages."""
        m = self.model
        if g >= self._boxes:
            return f"keep-out box {g - self._boxes + 1}"
        body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[g])) or f"body {m.geom_bodyid[g]}"
        geom = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g)
        return f"geom {geom or g} of {body}"

    def closest(self, position: list[float]) -> tuple[float, int, int] | None:
        """The closest pair closer than the margin at ``position`` (not left out), or None."""
        if position == self._last:
            return None  # (the same configuration as the tick before: checked already)
        self._last = list(position)
        worst = None
        for hit in self._contacts(position):
            if (hit[1], hit[2]) not in self._excluded and hit[0] < self.margin - SLACK and (
                    worst is None or hit[0] < worst[0]):
                worst = hit
        return worst
