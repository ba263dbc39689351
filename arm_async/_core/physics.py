"""The arm's ``MjData``: its state at the start, whether it is still finite, the joints measured.

Only the stepping task touches ``MjData``: it writes the servo setpoints and steps it (``servo``),
runs the ``call_in_sim`` calls on it, and reads it here, between batches. After each batch and
each call it checks that the physics has not diverged (``finite``; the stepping task then stops
with a ``SimulationError``).
"""

from __future__ import annotations

import math

from .._mujoco import mujoco
from ..scene import Scene

__all__ = ("Physics",)


class Physics:
    """One arm's ``MjData`` at rest at ``start`` (default: the scene's ``home``) [rad or m].

    The whole ``home`` keyframe is applied first, when the scene has one: the arm, and anything
    else the scene holds.
    """

    __slots__ = ("_effort", "_qpos", "_qvel", "data", "model", "scene", "start")

    def __init__(self, scene: Scene, start: tuple[float, ...] | None) -> None:
        self.scene = scene
        self.model = scene.model
        self.data = data = mujoco.MjData(self.model)
        if scene.home_key >= 0:  # the whole keyframe: the arm, and anything else the scene holds
            mujoco.mj_resetDataKeyframe(self.model, data, scene.home_key)
        q0 = tuple(scene.home() if start is None else start)
        data.qpos[scene.qpos] = q0
        data.qvel[scene.dof] = 0.0
        mujoco.mj_forward(self.model, data)
        self.start = q0
        """The arm's joint positions at the start [rad or m]."""
        # Views of MjData's arrays, for its whole life (taking one costs as much as reading it).
        self._qpos, self._qvel, self._effort = data.qpos, data.qvel, data.qfrc_actuator

    def finite(self) -> bool:
        """Whether every position and velocity in ``MjData`` is finite (the physics has not diverged)."""
        # A NaN or an inf anywhere makes the sums non-finite (MuJoCo resets beyond 1e10, so finite
        # values never add up to an overflow). Python's sum of a list: cheaper than numpy's here.
        return math.isfinite(sum(self._qpos.tolist()) + sum(self._qvel.tolist()))

    def joints(self) -> tuple[list[float], list[float]]:
        """The arm's joint positions [rad or m] and velocities [rad/s or m/s], measured now."""
        s = self.scene
        return self._qpos[s.qpos].tolist(), self._qvel[s.dof].tolist()

    def effort(self) -> list[float]:
        """The arm's actuator efforts now [N·m or N]."""
        effort: list[float] = self._effort[self.scene.dof].tolist()
        return effort

    def measured(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """``joints()`` as tuples (what the supervisor measures a goal's tracking with)."""
        s = self.scene
        return tuple(self._qpos[s.qpos].tolist()), tuple(self._qvel[s.dof].tolist())
