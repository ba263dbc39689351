"""Safety rule 8 as the live view and the recording show it: the keep-out boxes, and each goal or
command stream rule 8 stopped, with the pair that stopped it.

* ``/keep_out`` (``foxglove.SceneUpdate``): one translucent red cube per box of ``arm.keep_out``
  in the ``world`` frame, centred on the box, its size the box's (2·half_size) [m], entity
  ``keep_out/<n>`` (n from 1, as rule 8's messages number the boxes). Logged when the feed opens
  and again for each new subscriber; never when the arm has no box.
* ``/safety/rule8`` (JSON ``arm_async.Rule8Stop``): one record per goal rule 8 rejected
  (``kind`` "goal rejected") and per command stream it braked (``kind`` "stream brake"), logged
  at the tick that decided it: the pair (geom names, their bodies, the box's number), their
  distance (null: no brake could be planned) and ``collision_margin`` [m], and where on the
  refused plan it came too close (time into it [s], the configuration [rad or m]). The stepping
  task's events carry it all (``arm_async.events.TooClose``): nothing here parses a message.
* ``/safety/rule8/scene`` (``foxglove.SceneUpdate``): that pair where it came too close, for
  ``HIGHLIGHT`` s of sim time, in the ``world`` frame: the arm's geoms posed at that
  configuration in orange, the box in opaque red, and a label (entity ``rule8``: the next stop
  replaces it).

The poses come from forward kinematics on an ``MjData`` of this feed's own (``Kinematics``), in
the feed's task; the stepping task's ``MjData`` is never read.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from .._mujoco import mujoco
from .channels import ns
from .geometry import Kinematics, add_geom, body_names, no_primitives

if TYPE_CHECKING:
    from ..events import TooClose
    from ..interface import LocalArmLike
    from ..keep_out import KeepOut

__all__ = ("BOX_RGBA", "GEOM_RGBA", "HIGHLIGHT", "HIT_BOX_RGBA", "Rule8Feed", "keep_out_entities")

#: How long the pair stays highlighted on ``/safety/rule8/scene`` [s of sim time].
HIGHLIGHT = 3.0
#: A keep-out box on ``/keep_out``: translucent red (r, g, b, a).
BOX_RGBA = (1.0, 0.2, 0.2, 0.3)
#: The box of a pair rule 8 stopped (``/safety/rule8/scene``).
HIT_BOX_RGBA = (1.0, 0.0, 0.0, 0.7)
#: A geom of a pair rule 8 stopped, where it came too close (``/safety/rule8/scene``).
GEOM_RGBA = (1.0, 0.55, 0.0, 0.85)

#: ``kind`` of a record: a goal rejected, or a command stream braked.
KINDS = ("goal rejected", "stream brake")


def _cube(box: KeepOut, rgba: tuple[float, float, float, float]) -> Any:
    from foxglove.messages import Color, CubePrimitive, Pose, Quaternion, Vector3

    (cx, cy, cz), (hx, hy, hz) = box.center, box.half_size
    return CubePrimitive(pose=Pose(position=Vector3(x=cx, y=cy, z=cz), orientation=Quaternion(w=1.0, x=0, y=0, z=0)),
                         size=Vector3(x=2 * hx, y=2 * hy, z=2 * hz), color=Color(r=rgba[0], g=rgba[1], b=rgba[2],
                                                                                  a=rgba[3]))


def keep_out_entities(boxes: tuple[KeepOut, ...]) -> list[Any]:
    """The keep-out boxes as Foxglove ``SceneEntity`` messages in the ``world`` frame, one per box
    (``keep_out/1``, ...), each a cube of the box's size [m], with its center and half sizes as metadata."""
    from foxglove.messages import Duration, KeyValuePair, SceneEntity

    return [SceneEntity(
        frame_id="world", id=f"keep_out/{n}", lifetime=Duration(sec=0, nsec=0), frame_locked=False,
        cubes=[_cube(box, BOX_RGBA)],
        metadata=[KeyValuePair(key="keep_out", value=str(n)), KeyValuePair(key="center", value=repr(box.center)),
                  KeyValuePair(key="half_size", value=repr(box.half_size))],
    ) for n, box in enumerate(boxes, start=1)]


class Rule8Feed:
    """Logs the keep-out boxes and each rule-8 stop (see the module docstring).

    Args:
        arm: The arm (its model, joints and keep-out boxes are read; its ``MjData`` never).
        log: The feed's: log a message on the channel of a key, at a log time [ns of sim time].
    """

    def __init__(self, arm: LocalArmLike, log: Callable[[str, Any, int], None]) -> None:
        self._arm = arm
        self._log = log
        self.boxes = tuple(arm.keep_out)
        self._bodies = body_names(arm.model)
        self._kinematics: Kinematics | None = None  # (made at the first stop: most runs never need it)
        self._stl: dict[int, bytes] = {}

    def publish_boxes(self, stamp: float) -> None:
        """Log the keep-out boxes at sim time ``stamp`` [s] (again: for each new subscriber); nothing
        when there are none."""
        from foxglove.messages import SceneUpdate

        if not self.boxes:
            return
        self._log("keep_out", SceneUpdate(entities=keep_out_entities(self.boxes)), ns(stamp))

    def stop(self, kind: str, stamp: float, goal_id: int | None, too_close: TooClose, message: str) -> None:
        """Log that rule 8 stopped a goal (``kind`` "goal rejected") or a stream ("stream brake") at
        sim time ``stamp`` [s]: the record, and the pair highlighted."""
        model = self._arm.model
        bodies = [self._bodies[int(model.geom_bodyid[g])] if g >= 0 else None for g in too_close.geoms]
        box = None if too_close.box is None else too_close.box + 1
        self._log("rule8", {
            "stamp": stamp, "kind": kind, "goal_id": goal_id, "first": too_close.first, "second": too_close.second,
            "bodies": bodies, "box": box, "margin": too_close.margin,
            "distance": too_close.distance if math.isfinite(too_close.distance) else None,  # (JSON has no inf)
            "time": too_close.time, "name": list(self._arm.joint_names), "position": list(too_close.position),
            "message": message,
        }, ns(stamp))
        self._highlight(kind, stamp, too_close, bodies, box)

    def _highlight(self, kind: str, stamp: float, too_close: TooClose, bodies: list[str | None],
                   box: int | None) -> None:
        from foxglove.messages import (
            Color,
            Duration,
            KeyValuePair,
            Pose,
            Quaternion,
            SceneEntity,
            SceneUpdate,
            TextPrimitive,
            Timestamp,
            Vector3,
        )

        arm, model = self._arm, self._arm.model
        kin = self._kinematics
        if kin is None:
            home = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home"))
            kin = self._kinematics = Kinematics(model, arm.joint_names, home)
        kin.update(too_close.position)
        prims = no_primitives()
        anchors: list[np.ndarray] = []
        for g in too_close.geoms:
            if g < 0:
                continue
            quat = np.empty(4)
            mujoco.mju_mat2Quat(quat, kin.data.geom_xmat[g])
            pos = kin.data.geom_xpos[g].copy()
            add_geom(prims, model, g, pos, quat, GEOM_RGBA, self._stl)
            anchors.append(pos)
        if too_close.box is not None:
            target = self.boxes[too_close.box]
            prims["cubes"].append(_cube(target, HIT_BOX_RGBA))
            anchors.append(np.array(target.center))
        # each side: its body, else the box; a side with neither (a brake that cannot be planned) by its own name
        names = [b if b is not None else f"keep-out box {box}" if box is not None else own
                 for b, own in zip(bodies, (too_close.first, too_close.second), strict=True)]
        gap = f", {too_close.distance * 1e3:.1f} mm" if math.isfinite(too_close.distance) else ""
        label = f"rule 8 ({kind}): {names[0]} / {names[1]}{gap}"
        at = np.mean(anchors, axis=0) if anchors else np.zeros(3)
        text = TextPrimitive(
            pose=Pose(position=Vector3(x=float(at[0]), y=float(at[1]), z=float(at[2]) + 0.15),
                      orientation=Quaternion(w=1.0, x=0, y=0, z=0)),
            billboard=True, font_size=14.0, scale_invariant=True, color=Color(r=1.0, g=1.0, b=1.0, a=1.0), text=label)
        sec, nsec = divmod(ns(stamp), 1_000_000_000)
        whole, part = divmod(HIGHLIGHT, 1.0)
        entity = SceneEntity(
            timestamp=Timestamp(sec=sec, nsec=nsec), frame_id="world", id="rule8",
            lifetime=Duration(sec=int(whole), nsec=round(part * 1e9)), frame_locked=False, texts=[text],
            metadata=[KeyValuePair(key="kind", value=kind), KeyValuePair(key="first", value=too_close.first),
                      KeyValuePair(key="second", value=too_close.second)],
            **prims,
        )
        self._log("rule8_scene", SceneUpdate(entities=[entity]), ns(stamp))
