"""The served arm's streams: its joint states and its camera frames, each published only while a
remote subscriber exists (Zenoh's matching status).

* Joint states: every one the arm publishes, sent only while somebody subscribes; each also checks
  the parameters (an event when they changed). When the arm closes, the stream ends and the server
  withdraws its liveliness token, so its clients see it go.
* Camera frames: the camera renders only while a remote subscriber exists (a matching listener
  wakes the task; the last subscriber leaving stops it). A camera that fails ends only the frames:
  every frame subscriber, present or later, gets the ``RenderError`` every ``FRAME_ERROR_REPEAT``
  seconds, and the arm and every other stream go on.
"""

from __future__ import annotations

import logging
from collections.abc import Awaitable, Callable
from typing import TYPE_CHECKING, Any

import anyio

from ..errors import RenderError
from . import wire

if TYPE_CHECKING:
    from ..arm import Arm

__all__ = ("FRAME_ERROR_REPEAT", "Streams")

log = logging.getLogger("arm_async.remote")

#: How often [wall s] a server whose camera failed repeats the error to its frame subscribers.
FRAME_ERROR_REPEAT = 1.0


class Streams:
    """The joint states and frames publishers' tasks of one server.

    Args:
        arm: The served arm.
        session: The server's Zenoh session (timestamps).
        keys: The server's key expressions.
        counts: The server's counters (``joint_states``, ``frames``).
        pubs: The server's publishers (``joint_states`` and ``image`` are used), declared once it runs.
        check_params: Publishes a parameter event when the parameters changed.
        stop: Withdraws the server (the arm closed).
        goals_ended: Waits until every goal's end has been answered (before the server withdraws).
    """

    def __init__(self, arm: Arm, session: Any, keys: wire.Keys, counts: dict[str, int], pubs: dict[str, Any],
                 check_params: Callable[[], None], stop: Callable[[], None],
                 goals_ended: Callable[[], Awaitable[None]]) -> None:
        self.arm = arm
        self.keys = keys
        self._session = session
        self._counts = counts
        self._pubs = pubs
        self._check_params = check_params
        self._stop = stop
        self._goals_ended = goals_ended
        self._image_wanted = anyio.Event()

    async def joint_states(self) -> None:
        """Publish the arm's joint states until it closes, then withdraw the server."""
        pub, session = self._pubs["joint_states"], self._session
        async with self.arm.joint_states(queue_size=64) as states:
            async for state in states:
                self._check_params()
                if pub.matching_status.matching:
                    pub.put(wire.encode_joint_state(state), timestamp=session.new_timestamp())
                    self._counts["joint_states"] += 1
        await self._goals_ended()  # each goal's end reaches its clients before the server goes
        log.warning("the served arm %s has closed: withdrawing the server", self.keys.prefix)
        self._stop()  # the arm closed (or failed): clients see the server go

    def on_image_matching(self, status: Any) -> None:
        """The image publisher's matching status changed (a ``zenoh.MatchingStatus``)."""
        if status.matching:
            self._image_wanted.set()
        elif self._image_wanted.is_set():
            self._image_wanted = anyio.Event()

    async def frames(self) -> None:
        """Publish camera frames while somebody subscribes, until the arm closes."""
        pub, session = self._pubs["image"], self._session
        buffer: bytearray | None = None
        try:
            while True:
                await self._image_wanted.wait()
                async with self.arm.frames(queue_size=1) as frames:  # the camera renders while this is open
                    async for frame in frames:
                        if not pub.matching_status.matching:  # the last subscriber left: stop rendering
                            break
                        buffer = wire.encode_frame(frame, buffer)
                        pub.put(buffer, timestamp=session.new_timestamp())
                        self._counts["frames"] += 1
                    else:
                        return  # the camera's topic ended: the arm has closed
        except RenderError as exc:
            # Only the frames end: the arm, its goals and every other stream of the server go on.
            log.error("the camera of %s failed; serving on without frames: %s", self.keys.prefix, exc)
            error = wire.encode_error("RenderError", str(exc))
            while True:  # tell every frame subscriber, including those that come later
                await self._image_wanted.wait()
                pub.put(error, encoding="application/json", timestamp=session.new_timestamp())
                await anyio.sleep(FRAME_ERROR_REPEAT)
