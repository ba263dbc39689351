"""The ``joint_states`` topic: the measured joints at 50 Hz of sim time.

The stepping task publishes between batches, synchronously, at each publishing tick: a slow
subscriber only loses its own oldest items (``arm_async.topics``).
"""

from __future__ import annotations

from .._mujoco import mujoco
from ..messages import JointState
from ..scene import Scene
from ..topics import Topic

__all__ = ("JOINT_STATE_RATE", "JointStates")

#: Joint states per sim second [Hz].
JOINT_STATE_RATE = 50.0


class JointStates:
    """The ``joint_states`` topic and the latest joint state.

    The stepping task hands it the measured lists at each publishing tick (``publish``); the
    ``JointState`` is made only for subscribers, or when somebody reads ``latest``.
    """

    __slots__ = ("_latest", "_raw", "_scene", "every", "topic")

    def __init__(self, scene: Scene, data: mujoco.MjData) -> None:
        self._scene = scene
        self.every = max(1, round(1.0 / (JOINT_STATE_RATE * scene.timestep)))
        """Ticks between two joint states."""
        self.topic: Topic[JointState] = Topic("joint_states")
        self._raw: tuple[float, list[float], list[float], list[float]] | None = None
        self._latest = JointState(0.0, scene.joints, tuple(data.qpos[scene.qpos].tolist()),
                                  tuple(data.qvel[scene.dof].tolist()), tuple(data.qfrc_actuator[scene.dof].tolist()))

    @property
    def latest(self) -> JointState:
        """The latest joint state published."""
        raw = self._raw
        if raw is not None:
            self._raw = None
            stamp, q, qd, effort = raw
            self._latest = JointState(stamp, self._scene.joints, tuple(q), tuple(qd), tuple(effort))
        return self._latest

    def due(self, tick: int) -> bool:
        """Whether a joint state is published at ``tick``."""
        return tick % self.every == 0

    def next_tick(self, tick: int) -> int:
        """The first publishing tick after ``tick``."""
        return (tick // self.every + 1) * self.every

    def publish(self, stamp: float, position: list[float], velocity: list[float], effort: list[float]) -> None:
        """Publish the joint state measured at ``stamp`` [s] (by the stepping task, at that tick;
        the lists are the caller's no more)."""
        self._raw = (stamp, position, velocity, effort)
        if self.topic.subscribed:
            self.topic.publish(self.latest)
        else:
            self.topic.published += 1
