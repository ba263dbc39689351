"""The topics of a served arm, as a ``RemoteArm`` meets them: what the arm publishes (joint states,
camera frames, every goal's feedback, the goal statuses, the parameter events) and the position
commands the client streams to it.

Each sample is decoded on the event loop (``_link.Link``'s loop handoff); one that breaks the wire is
dropped and counted. The topics end with the connection's loss: their subscriptions raise it from
``receive`` (``LossTopic``) instead of ending quietly. Frames are subscribed to only while somebody
reads them, so the server renders only then. A command is sent without waiting for its reply; the
server's refusal of one is raised at the next.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any, TypeVar

import anyio

from ..errors import RenderError
from ..goals import Feedback
from ..messages import Frame, JointState
from ..topics import Subscription, Topic
from . import wire
from .errors import ConnectionLost, ProtocolError

if TYPE_CHECKING:
    from . import _zenoh
    from ._clock import HeardClock
    from ._link import Link
    from .handles import RemoteGoalHandle
    from .params import RemoteParams

__all__ = ("LossSubscription", "LossTopic", "Streams")

log = logging.getLogger("arm_async.remote")

T = TypeVar("T")


class LossTopic(Topic[T]):
    """A topic whose subscriptions raise the connection's loss instead of ending quietly."""

    __slots__ = ("error",)

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.error: BaseException | None = None

    def _new_subscription(self, queue_size: int) -> Subscription[T]:
        return LossSubscription(self, queue_size)

    def close_with(self, error: BaseException) -> None:
        if not self.closed:
            self.error = error
            self.close()


class LossSubscription(Subscription[T]):
    __slots__ = ()

    async def receive(self) -> T:
        try:
            return await super().receive()
        except anyio.EndOfStream:
            error = self._topic.error  # type: ignore[attr-defined]
            if error is not None:
                raise error from None
            raise


class Streams:
    """The subscriptions of one connection (``link``) and the topics they feed.

    Every stamp moves ``clock``; feedback and statuses reach the goal handles in ``handles`` (this
    client's goals, by goal id); parameter events reach the ``RemoteParams`` given to ``subscribe``.
    """

    def __init__(self, link: Link, clock: HeardClock, handles: Mapping[str, RemoteGoalHandle]) -> None:
        self._link = link
        self._clock = clock
        self._handles = handles
        self._lost: BaseException | None = None
        self._latest: JointState | None = None
        self._first_state = anyio.Event()
        self._states: LossTopic[JointState] = LossTopic("joint_states")
        self._frames: LossTopic[Frame] = LossTopic("rgb_camera/image_raw")
        self._feedback: LossTopic[tuple[str, Feedback]] = LossTopic("safe_move feedback")
        self._frame_sub: Any = None
        self._params: RemoteParams | None = None
        self._command_error: BaseException | None = None
        self.bad_messages = 0
        """Messages from the server that broke the wire and were dropped."""

    @property
    def latest(self) -> JointState | None:
        """The latest joint state received, None before the first."""
        return self._latest

    async def start(self, params: RemoteParams, wait: float) -> None:
        """Subscribe to the joint states, the feedback, the statuses and the parameter events (for
        ``params``), then wait at most ``wait`` [s] of wall time for the first joint state.

        Raises:
            ConnectionLost: no joint state came (or the connection was lost meanwhile).
        """
        self._params = params
        link, k = self._link, self._link.keys
        for key, fn in ((k.joint_states, self._on_joint_state), (k.feedback, self._on_feedback),
                        (k.status, self._on_status), (k.parameter_events, self._on_parameter_event)):
            link.subscribe(key, fn)
        with anyio.move_on_after(wait):
            await self._first_state.wait()
        link.check()
        if self._latest is None:
            raise ConnectionLost(f"{k.prefix} at {link.endpoint} sent no joint state within {wait:g} s")

    def joint_states(self, queue_size: int) -> Subscription[JointState]:
        return self._states.subscribe(queue_size)

    def frames(self, queue_size: int) -> Subscription[Frame]:
        """A subscription to the frames; the first one subscribes to the server's (it renders only then)."""
        sub = self._frames.subscribe(queue_size)
        if self._frame_sub is None and not self._frames.closed:  # once the camera failed, no more
            self._frame_sub = self._link.subscribe(self._link.keys.image, self._on_frame)
        return sub

    def action_feedback(self, queue_size: int) -> Subscription[tuple[str, Feedback]]:
        return self._feedback.subscribe(queue_size)

    def command(self, target: tuple[float, ...] | Mapping[str, float]) -> None:
        """Send a checked position target [rad] without waiting; raise first the server's refusal of the
        previous one, if it refused it."""
        error, self._command_error = self._command_error, None
        if error is not None:
            raise error
        self._link.send(self._link.keys.command, wire.encode_command(target), self._commanded)

    def _commanded(self, pending: _zenoh.Pending) -> None:
        if pending.replies:
            ok, data = pending.replies[0]
            if ok:
                self._clock.saw(wire.decode_stamp(data, "command reply"))
            elif self._command_error is None:
                self._command_error = self._link.error_from(data, "command")

    def lose(self, error: BaseException) -> None:
        """End every topic with ``error`` (and any wait for the first joint state)."""
        self._lost = error
        for topic in (self._states, self._frames, self._feedback):
            topic.close_with(error)
        self._first_state.set()

    def close(self) -> None:
        """Forget the frames' subscriber (the link undeclares it)."""
        if self._frame_sub is not None:
            self._frame_sub = None

    # -- handlers (on the event loop) ------------------------------------------------------------

    def _decode(self, decode: Callable[[bytes], T], sample: Any) -> T | None:
        try:
            return decode(sample.payload.to_bytes())
        except ProtocolError as exc:
            self.bad_messages += 1
            log.debug("dropped a bad message on %s: %s", sample.key_expr, exc)
            return None

    def _on_joint_state(self, sample: Any) -> None:
        state = self._decode(wire.decode_joint_state, sample)
        if state is None or self._lost is not None:
            return
        self._latest = state
        self._clock.saw(state.stamp)
        self._first_state.set()
        self._states.publish(state)
        self._clock.fire_due()

    def _on_feedback(self, sample: Any) -> None:
        item = self._decode(wire.decode_feedback, sample)
        if item is None or self._lost is not None:
            return
        goal_id, fb = item
        self._clock.saw(fb.stamp)
        self._feedback.publish(item)
        handle = self._handles.get(goal_id)
        if handle is not None and not handle.done:
            handle._update(fb.status)
            handle._feedback.publish(fb)

    def _on_status(self, sample: Any) -> None:
        item = self._decode(wire.decode_status, sample)
        if item is None:
            return
        stamp, goals = item
        self._clock.saw(stamp)
        for info in goals:
            handle = self._handles.get(info.goal_id)
            if handle is not None and not handle.done:
                handle._update(info.status)

    def _on_parameter_event(self, sample: Any) -> None:
        item = self._decode(lambda b: wire.decode_parameters(b, "parameter event"), sample)
        if item is not None and self._params is not None:
            values, revision, stamp = item
            self._clock.saw(stamp)
            self._params._set(values, revision)

    def _on_frame(self, sample: Any) -> None:
        if not self._frames.subscribed:  # nobody watches any more: let the server stop rendering
            self._drop_frames()
            return
        payload = sample.payload.to_bytes()
        if str(sample.encoding) == "application/json":  # not a frame: the served camera failed
            name, message = wire.decode_error(payload)
            if name == "RenderError":
                self._frames.close(RenderError(f"the camera of {self._link.keys.prefix} failed: {message}"))
                self._drop_frames()
            else:
                self.bad_messages += 1
            return
        frame = self._decode(wire.decode_frame, sample)
        if frame is not None and self._lost is None:
            self._frames.publish(frame)

    def _drop_frames(self) -> None:
        sub, self._frame_sub = self._frame_sub, None
        if sub is not None:
            self._link.decls.remove(sub)
            sub.undeclare()
