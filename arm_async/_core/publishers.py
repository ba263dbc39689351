"""The arm's streams: joint states at 50 Hz of sim time, and camera frames at the camera rate.

Both publish from the stepping task between batches, synchronously: a slow subscriber only loses
its own oldest items (``arm_async.topics``). The camera renders only while somebody subscribes.
"""

from __future__ import annotations

from .._mujoco import mujoco
from ..camera import CameraConfig, Renderer
from ..messages import Frame, JointState
from ..scene import Scene
from ..topics import Topic

__all__ = ("JOINT_STATE_RATE", "Camera", "JointStates")

#: Joint states per sim second [Hz].
JOINT_STATE_RATE = 50.0


class JointStates:
    """The ``joint_states`` topic and the latest joint state."""

    __slots__ = ("_data", "_scene", "every", "latest", "topic")

    def __init__(self, scene: Scene, data: mujoco.MjData) -> None:
        self._scene = scene
        self._data = data
        self.every = max(1, round(1.0 / (JOINT_STATE_RATE * scene.timestep)))
        """Ticks between two joint states."""
        self.topic: Topic[JointState] = Topic("joint_states")
        self.latest = self.read(0.0)
        """The latest joint state published."""

    def read(self, stamp: float) -> JointState:
        """The measured joint state now, stamped ``stamp`` [s]."""
        d, s = self._data, self._scene
        return JointState(
            stamp=stamp,
            name=s.joints,
            position=tuple(d.qpos[s.qpos].tolist()),
            velocity=tuple(d.qvel[s.dof].tolist()),
            effort=tuple(d.qfrc_actuator[s.dof].tolist()),
        )

    def due(self, tick: int) -> bool:
        """Whether a joint state is published at ``tick``."""
        return tick % self.every == 0

    def next_tick(self, tick: int) -> int:
        """The first publishing tick after ``tick``."""
        return (tick // self.every + 1) * self.every

    def publish(self, stamp: float) -> None:
        """Read and publish the joint state at ``stamp`` [s]."""
        self.latest = self.read(stamp)
        self.topic.publish(self.latest)


class Camera:
    """The ``rgb_camera/image_raw`` topic and its renderer (created by ``start``)."""

    __slots__ = ("_k", "_renderer", "_scene", "config", "next_tick", "rendered", "topic")

    def __init__(self, scene: Scene, config: CameraConfig | None) -> None:
        self._scene = scene
        self.config = config
        self._renderer: Renderer | None = None
        self.topic: Topic[Frame] = Topic("rgb_camera/image_raw")
        self._k = 0
        self.next_tick = 0
        """The tick of the next camera period."""
        self.rendered = 0
        """Frames rendered so far."""

    def start(self) -> None:
        """Create the renderer on this thread (may raise ``RenderError``)."""
        if self.config is not None and self._renderer is None:
            self._renderer = Renderer(self._scene, self.config)

    @property
    def wanted(self) -> bool:
        """Whether a batch must stop at the next camera period (somebody subscribes)."""
        return self._renderer is not None and self.topic.subscribed

    def after_batch(self, tick: int, dt: float, data: mujoco.MjData) -> None:
        """Render and publish when ``tick`` is a camera period's tick and somebody subscribes."""
        if self._renderer is None or tick < self.next_tick:
            return
        assert self.config is not None
        if self.topic.subscribed and tick == self.next_tick:
            image = self._renderer.render(data)
            self.rendered += 1
            self.topic.publish(Frame(stamp=tick * dt, seq=self._k, image=image))
        rate = self.config.rate
        while self.next_tick <= tick:
            self._k += 1
            self.next_tick = round(self._k / (rate * dt))

    def close(self) -> None:
        """Release the renderer and end the topic (idempotent)."""
        renderer, self._renderer = self._renderer, None
        if renderer is not None:
            renderer.close()
        self.topic.close()
