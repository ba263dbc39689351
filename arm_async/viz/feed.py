"""The feed that fills the shared channels (``arm_async.viz.channels``) from an arm.

One ``ChannelFeed`` per arm feeds one ``foxglove.Context``; its sinks (a WebSocket server, an MCAP
writer, or both) receive the same channels. Every message is logged with its sim time stamp as
the log time [ns of sim time], so a recording and the live view's clock (``broadcast_time``) read
in sim time. The motion's channels (the reference, plans, the limits and zone in force, goal
status and feedback) are ``arm_async.viz._motion_feed``'s, from the stepping task's events;
Safety rule 8's (the keep-out boxes, each stop with its pair) are ``arm_async.viz._rule8_feed``'s.

Where the work happens: the stepping task only runs the feed's observer, which appends the
public events and, every 20th tick, the reference to bounded queues. Everything else runs in the
feed's own tasks on the event loop (building and logging messages, forward kinematics on its
own ``MjData``), JPEG encoding included: no thread of the feed's runs Python beside the physics.
The camera renders for the feed only while an image channel has a sink.
"""

from __future__ import annotations

import io
import logging
import math
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import anyio
import numpy as np

from ..errors import RenderError
from ._deps import need
from ._motion_feed import MotionFeed
from ._rule8_feed import Rule8Feed
from .channels import IMAGE_FORMATS, JPEG_QUALITY, SCHEMAS, TOPICS, image_topic, ns
from .geometry import Kinematics, scene_entities

if TYPE_CHECKING:
    import foxglove

    from ..interface import LocalArmLike
    from ..messages import Frame, JointState
    from ..topics import Subscription

__all__ = ("ChannelFeed", "FeedStats", "open_feed")

log = logging.getLogger("arm_async.viz")

#: How often the joints that are not the arm's (free objects) are read from the arm [Hz of sim].
OTHERS_RATE = 5.0


@dataclass
class FeedStats:
    """What a feed logged.

    Attributes:
        messages: Messages logged per topic.
    """

    messages: dict[str, int] = field(default_factory=dict)

    def count(self, topic: str) -> None:
        self.messages[topic] = self.messages.get(topic, 0) + 1


class _Jpeg:
    """JPEG encoding of camera frames with Pillow, in the caller's thread (the feed's task).

    Not on a thread of its own: measured (``arm-async bench``, figure 9), an encoder thread beside
    the physics made the stepping task 10 times later (GIL hand-offs on every ``mj_step``).
    """

    def __init__(self, quality: int) -> None:
        self._image = need("PIL.Image", "the compressed image channel")
        self._quality = quality

    def encode(self, frame: Frame) -> bytes:
        buf = io.BytesIO()
        self._image.fromarray(frame.image).save(buf, "JPEG", quality=self._quality)
        return buf.getvalue()


def _value(v: Any) -> Any:
    return list(v) if isinstance(v, tuple) else v


class ChannelFeed:
    """Feeds the shared channels of one ``foxglove.Context`` from one arm (see the module doc).

    Created and run by ``open_feed()``; the live view and the recording use it.
    """

    def __init__(self, arm: LocalArmLike, context: Any, image: str = "raw", jpeg_quality: int = JPEG_QUALITY) -> None:
        fg = need("foxglove", "the Foxglove live view and the MCAP recording")
        from foxglove import channels as ch

        if image not in IMAGE_FORMATS:
            raise ValueError(f"image must be one of {', '.join(map(repr, IMAGE_FORMATS))}, got {image!r}")
        if not (isinstance(jpeg_quality, int) and 1 <= jpeg_quality <= 95):
            raise ValueError(f"jpeg_quality must be an int in [1, 95], got {jpeg_quality!r}")
        self.arm = arm
        self.context = context
        self.image = image
        self.jpeg_quality = jpeg_quality
        self.stats = FeedStats()
        self.joints = arm.joint_names
        self.dt = arm.dt
        model = arm.model
        from .._mujoco import mujoco

        self.kinematics = Kinematics(model, self.joints, int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")))

        def json_channel(key: str) -> foxglove.Channel:
            channel: foxglove.Channel = fg.Channel(TOPICS[key], schema=SCHEMAS[key], context=context)
            return channel

        self.channels: dict[str, Any] = {
            "joint_states": ch.JointStatesChannel(TOPICS["joint_states"], context=context),
            "tf": ch.FrameTransformsChannel(TOPICS["tf"], context=context),
            "scene": ch.SceneUpdateChannel(TOPICS["scene"], context=context),
            "keep_out": ch.SceneUpdateChannel(TOPICS["keep_out"], context=context),
            "rule8_scene": ch.SceneUpdateChannel(TOPICS["rule8_scene"], context=context),
            **{key: json_channel(key) for key in SCHEMAS},
        }
        self.topics = dict(TOPICS)
        """Topic of each channel, by key."""
        self.camera = arm.camera
        if self.camera is not None:
            name = self.camera.name
            self.topics["image"] = image_topic(name, image)
            self.topics["camera_info"] = f"/{name}/camera_info"
            kind = ch.RawImageChannel if image == "raw" else ch.CompressedImageChannel
            self.channels["image"] = kind(self.topics["image"], context=context)
            self.channels["camera_info"] = ch.CameraCalibrationChannel(self.topics["camera_info"], context=context)
        self._m = need("foxglove.messages", "the Foxglove live view and the MCAP recording")
        self._scene: Any = None
        self._states: Subscription[JointState] | None = None
        self._frames: Subscription[Frame] | None = None
        self._rule8 = Rule8Feed(arm, self._log)
        self._motion = MotionFeed(arm, self._log, self._rule8.stop)
        self._detach: Callable[[], None] | None = None
        self._jpeg = _Jpeg(jpeg_quality) if image == "jpeg" else None
        self._tg: anyio.abc.TaskGroup | None = None
        self._params: Any = None
        self.last_stamp = 0.0
        self.camera_error: RenderError | None = None
        """Why the images ended early (the camera's renderer failed), or None."""
        self.on_state: Callable[[float], None] = lambda stamp: None
        """Called after each joint state is logged, with its stamp [s] (the live view broadcasts time)."""

    # -- lifetime (driven by ``open_feed()``) -----------------------------------------------------

    def open(self, tg: anyio.abc.TaskGroup) -> None:
        """Subscribe, attach the observer and log what every sink needs first (the geometry)."""
        self._tg = tg
        arm = self.arm
        self._states = arm.joint_states(queue_size=100)
        self._detach = arm.add_observer(self._motion.tap)
        self.publish_scene()
        self.publish_keep_out()
        self._log_parameters(arm.time)
        self._watch_images()
        tg.start_soon(self._run_states)
        if self.kinematics.others.size:
            tg.start_soon(self._run_others)

    def close(self) -> None:
        """Log what is still queued (every joint state and frame published so far), detach.

        A state the task was woken with is logged by the task itself (anyio and trio cancel only
        blocked tasks); what this drains is what was published after the task was cancelled,
        while the block's exit awaited (in fast mode the physics may advance then)."""
        if self._detach is not None:
            self._detach()
            self._detach = None
        states, self._states = self._states, None
        if states is not None:
            while (state := states.receive_nowait()) is not None:
                self._on_state(state)
            states.close()
        frames, self._frames = self._frames, None
        if frames is not None:
            while (frame := frames.receive_nowait()) is not None:
                self._on_frame(frame)
            frames.close()
        self._motion.drain_tap()
        self._motion.drain_feedback()

    # -- the tasks --------------------------------------------------------------------------

    async def _run_states(self) -> None:
        assert self._states is not None
        async for state in self._states:
            self._on_state(state)

    async def _run_frames(self, frames: Subscription[Frame]) -> None:
        try:
            async for frame in frames:
                self._on_frame(frame)
        except RenderError as exc:  # only the images end: the view and the arm go on
            self._camera_failed(exc)
            if self._frames is frames:
                self._frames = None

    def _camera_failed(self, exc: RenderError) -> None:
        if self.camera_error is None:
            log.error("the camera failed; the view goes on without images: %s", exc)
        self.camera_error = exc

    async def _run_others(self) -> None:
        """Keep the joints that are not the arm's (free objects) current at ``OTHERS_RATE``."""
        from ..errors import ArmError

        try:
            while True:
                qpos = await self.arm.call_in_sim(lambda m, d: d.qpos.copy())
                self.kinematics.set_others(qpos)
                await self.arm.sleep(1.0 / OTHERS_RATE)
        except ArmError:
            return  # the arm closed

    def _watch_images(self) -> None:
        """Render frames for the feed only while an image channel has a sink."""
        image = self.channels.get("image")
        if image is None or self._tg is None:
            return
        wanted = image.has_sinks()
        if wanted and self._frames is None and self.camera_error is None:
            try:
                self._frames = self.arm.frames(queue_size=4)
            except RenderError as exc:
                self._camera_failed(exc)
                return
            self._tg.start_soon(self._run_frames, self._frames)
        elif not wanted and self._frames is not None:
            frames, self._frames = self._frames, None
            frames.close()

    # -- messages ------------------------------------------------------------------------------

    def _log(self, key: str, message: Any, log_time: int) -> None:
        channel = self.channels[key]
        if channel.has_sinks():  # JSON channels encode before they look: skip that work too
            channel.log(message, log_time=log_time)
            self.stats.count(self.topics[key])

    def _stamp(self, log_time: int) -> Any:
        sec, nsec = divmod(log_time, 1_000_000_000)
        return self._m.Timestamp(sec, nsec)

    def publish_scene(self) -> None:
        """Log the geometry (again: the live view does it for each new subscriber)."""
        if self._scene is None:
            self._scene = self._m.SceneUpdate(entities=scene_entities(self.arm.model))
        self._log("scene", self._scene, ns(self.arm.time))

    def publish_keep_out(self) -> None:
        """Log the keep-out boxes (again: the live view does it for each new subscriber)."""
        self._rule8.publish_boxes(self.arm.time)

    def _on_state(self, state: JointState) -> None:
        self._motion.drain_tap()
        m, t = self._m, ns(state.stamp)
        self.last_stamp = state.stamp
        chans = self.channels
        if chans["joint_states"].has_sinks():
            joints = [m.JointState(name=n, position=p, velocity=v, effort=e)
                      for n, p, v, e in zip(state.name, state.position, state.velocity, state.effort, strict=True)]
            self._log("joint_states", m.JointStates(timestamp=self._stamp(t), joints=joints), t)
        if chans["tf"].has_sinks():
            kin = self.kinematics
            kin.update(state.position)
            stamp = self._stamp(t)
            transforms = [
                m.FrameTransform(timestamp=stamp, parent_frame_id=parent, child_frame_id=child,
                                 translation=m.Vector3(x=p[0], y=p[1], z=p[2]),
                                 rotation=m.Quaternion(w=q[0], x=q[1], y=q[2], z=q[3]))
                for parent, child, p, q in kin.frames()
            ]
            self._log("tf", m.FrameTransforms(transforms=transforms), t)
        self._motion.drain_feedback()
        if self.arm.params.snapshot() is not self._params:
            self._log_parameters(state.stamp)
        self._watch_images()
        self.on_state(state.stamp)

    def _log_parameters(self, stamp: float) -> None:
        snapshot = self.arm.params.snapshot()
        self._params = snapshot
        values = {k: _value(v) for k, v in snapshot.values.items()}
        self._log("parameters", {"stamp": stamp, "values": values}, ns(stamp))

    def _calibration(self, frame: Frame, stamp: Any) -> Any:
        cam = self.camera
        assert cam is not None
        w, h = frame.width, frame.height
        f = (w / 2) / math.tan(cam.fov / 2)
        return self._m.CameraCalibration(
            timestamp=stamp, frame_id=f"{cam.name}_optical", width=w, height=h, distortion_model="plumb_bob",
            D=[0.0] * 5, K=[f, 0.0, w / 2, 0.0, f, h / 2, 0.0, 0.0, 1.0], R=[1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0],
            P=[f, 0.0, w / 2, 0.0, 0.0, f, h / 2, 0.0, 0.0, 0.0, 1.0, 0.0],
        )

    def _on_frame(self, frame: Frame) -> None:
        t = ns(frame.stamp)
        stamp = self._stamp(t)
        assert self.camera is not None
        frame_id = f"{self.camera.name}_optical"
        if self._jpeg is not None:
            image = self._m.CompressedImage(timestamp=stamp, frame_id=frame_id, data=self._jpeg.encode(frame),
                                            format="jpeg")
        else:
            image = self._m.RawImage(timestamp=stamp, frame_id=frame_id, width=frame.width, height=frame.height,
                                     encoding="rgb8", step=3 * frame.width,
                                     data=np.ascontiguousarray(frame.image).tobytes())
        self._log("image", image, t)
        self._log("camera_info", self._calibration(frame, stamp), t)


@asynccontextmanager
async def open_feed(arm: LocalArmLike, context: Any, *, image: str = "raw", jpeg_quality: int = JPEG_QUALITY,
                 ) -> AsyncIterator[ChannelFeed]:
    """Run a ``ChannelFeed`` from ``arm`` into ``context`` for the block; on leaving it, log every joint
    state and frame published until then, and stop."""
    b = ChannelFeed(arm, context, image=image, jpeg_quality=jpeg_quality)
    try:
        async with anyio.create_task_group() as tg:
            b.open(tg)
            try:
                yield b
            finally:
                tg.cancel_scope.cancel()
    finally:
        b.close()

