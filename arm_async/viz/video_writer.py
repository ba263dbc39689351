"""Writing the camera to a video file (``video``): H.264 MP4 through imageio-ffmpeg's own ffmpeg.

The frames are piped to an ffmpeg process by one writer thread the context manager owns (the
pipe writes release the GIL; ffmpeg encodes in its own process, on the other core). The video
runs at the camera rate in sim time: a camera period without a frame (a frame the writer could
not keep up with, or a skipped period) repeats the frame before it, so the video lasts as long
as the sim time it shows.
"""

from __future__ import annotations

import os
import queue
import threading
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import anyio

from ..errors import RenderError
from ._deps import need

if TYPE_CHECKING:
    from ..interface import LocalArmLike
    from ..messages import Frame

__all__ = ("QUEUE", "Video", "video")

#: Frames waiting for the writer thread at most; beyond, a frame is dropped (and repeated over).
QUEUE = 32


@dataclass
class Video:
    """A video being written (``video`` yields it).

    Attributes:
        path: The file.
        fps: Frames per second of video = the camera rate [Hz of sim time].
        frames: Frames written so far, repeats included.
        repeated: Frames written again to fill a camera period without a frame of its own.
        dropped: Frames the writer could not keep up with (each filled by a repeat).
        error: The camera failure that ended the video early (the block's exit then raises it,
            once the file holds every frame before it), or None.
    """

    path: Path
    fps: float
    frames: int = 0
    repeated: int = 0
    dropped: int = 0
    error: RenderError | None = None


class _Writer:
    def __init__(self, path: Path, size: tuple[int, int], fps: float, quality: float, info: Video) -> None:
        ffmpeg = need("imageio_ffmpeg", "the video writer")
        self._gen = ffmpeg.write_frames(str(path), size, fps=fps, quality=quality, macro_block_size=2,
                                        ffmpeg_log_level="error")
        self._gen.send(None)  # start ffmpeg now: a bad path or codec fails here, in the caller
        self._info = info
        self._queue: queue.Queue[Frame | None] = queue.Queue(maxsize=QUEUE)
        self._last: Any = None
        self._seq: int | None = None
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="arm_async.viz video", daemon=True)
        self._thread.start()

    def submit(self, frame: Frame, wait: bool = False) -> None:
        try:
            self._queue.put(frame, block=wait)
        except queue.Full:
            self._info.dropped += 1

    def _run(self) -> None:
        info = self._info
        while True:
            frame = self._queue.get()
            if frame is None:
                return
            if self.error is not None:
                continue
            try:
                if self._seq is not None and self._last is not None:
                    for _ in range(max(frame.seq - self._seq - 1, 0)):
                        self._gen.send(self._last)
                        info.frames += 1
                        info.repeated += 1
                image = frame.image if frame.image.flags.c_contiguous else frame.image.copy()
                self._gen.send(image)
                info.frames += 1
                self._last, self._seq = image, frame.seq
            except BaseException as exc:  # noqa: BLE001 - reported by close(), in the caller
                self.error = exc

    def close(self) -> None:
        """Write what is queued, let ffmpeg finish the file, stop the thread (blocks until then)."""
        self._queue.put(None)
        self._thread.join()
        try:
            self._gen.close()
        finally:
            if self.error is not None:
                raise OSError(f"the video writer failed: {self.error}") from self.error


@asynccontextmanager
async def video(arm: LocalArmLike, path: str | os.PathLike[str], *, quality: float = 7.0) -> AsyncIterator[Video]:
    """Write the camera frames published while the block runs to the video file ``path``.

    Args:
        arm: An open arm with a camera.
        path: The video file (``.mp4``: H.264, yuv420p, playable everywhere).
        quality: imageio-ffmpeg's quality, 0 (smallest) to 10 (best).

    Raises:
        RenderError: the arm has no camera; or, at the block's exit, its renderer failed while the
            block ran (the body is not interrupted, and the file is complete up to the failure).
        MissingExtra: imageio-ffmpeg is not installed.
    """
    camera = arm.camera
    if camera is None:
        raise RenderError("the video needs the camera: open the arm with camera=True (CLI: without --no-camera)")
    if not 0 <= quality <= 10:
        raise ValueError(f"quality must be in [0, 10], got {quality!r}")
    target = Path(path)
    # no await before the frames subscription below: frames published as the call starts are kept
    if target.is_dir() or not target.parent.exists():  # noqa: ASYNC240 (two stats, before the first await)
        raise FileNotFoundError(f"cannot write the video {str(target)!r}: name a file in an existing folder")
    info = Video(target, camera.rate)
    frames = arm.frames(queue_size=8)  # first: a camera that already failed raises here, before ffmpeg starts
    try:
        writer = _Writer(target, (camera.width, camera.height), camera.rate, quality, info)
    except BaseException:
        frames.close()
        raise
    try:
        async with anyio.create_task_group() as tg:

            async def run() -> None:
                try:
                    async for frame in frames:
                        writer.submit(frame)
                except RenderError as exc:  # only the video ends; the block runs on
                    info.error = exc

            tg.start_soon(run)
            try:
                yield info
            finally:
                tg.cancel_scope.cancel()
    finally:
        while (frame := frames.receive_nowait()) is not None:
            writer.submit(frame, wait=True)
        frames.close()
        writer.close()
    if info.error is not None:
        raise RenderError(f"the video {str(target)!r} ends after {info.frames} frames: {info.error}") from info.error
