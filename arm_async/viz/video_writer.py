"""Writing the camera to a video file (``video``): H.264 MP4 through imageio-ffmpeg's own ffmpeg.

The frames are piped to an ffmpeg process by one writer thread the context manager owns (the
pipe writes release the GIL; ffmpeg encodes in its own process, on the other core). The video
runs at the camera rate in sim time: a camera period without a frame (a frame the writer could
not keep up with, or a skipped period) repeats the frame before it, so the video lasts as long
as the sim time it shows.

The block never blocks a realtime arm's event loop: ffmpeg starts (imageio-ffmpeg first probes the
encoders) on a worker thread, and at the exit the writer is drained and ffmpeg finishes the file on
a worker thread, bounded by ``CLOSE_WAIT``. In fast mode both run on the loop's thread, so that sim
time stands still meanwhile (the video begins and ends where the block does). An ffmpeg that stops
taking frames or never finishes is killed after that bound, and the exit raises ``OSError`` (the
file is then incomplete).
"""

from __future__ import annotations

import contextlib
import os
import queue
import subprocess
import threading
import time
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

__all__ = ("CLOSE_WAIT", "QUEUE", "Video", "video")

#: Frames waiting for the writer thread at most; beyond, a frame is dropped (and repeated over).
QUEUE = 32
#: Longest wait [wall s], at the block's exit, for the writer to hand ffmpeg its queued frames, and
#: again for ffmpeg to finish the file; beyond either, ffmpeg is killed.
CLOSE_WAIT = 30.0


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
        self._wait = CLOSE_WAIT
        # ffmpeg_timeout: imageio-ffmpeg kills an ffmpeg that has not finished the file by then.
        self._gen = ffmpeg.write_frames(str(path), size, fps=fps, quality=quality, macro_block_size=2,
                                        ffmpeg_log_level="error", ffmpeg_timeout=self._wait)
        self._gen.send(None)  # start ffmpeg now: a bad path or codec fails here, in the caller
        frame = self._gen.gi_frame  # imageio-ffmpeg's Popen, to kill an ffmpeg that stops reading
        proc = None if frame is None else frame.f_locals.get("p")
        self._proc: subprocess.Popen[bytes] | None = proc if isinstance(proc, subprocess.Popen) else None
        self._info = info
        self._queue: queue.Queue[Frame | None] = queue.Queue(maxsize=QUEUE)
        self._last: Any = None
        self._seq: int | None = None
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="arm_async.viz video", daemon=True)
        self._thread.start()

    def submit(self, frame: Frame) -> None:
        try:
            self._queue.put_nowait(frame)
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

    def close(self, rest: list[Frame]) -> None:
        """Queue ``rest``, write what is queued, let ffmpeg finish the file, stop the thread: blocks
        (run it on a worker thread), ``CLOSE_WAIT`` at most for each; then ffmpeg is killed.

        Raises:
            OSError: the writer failed, or ffmpeg had to be killed (the file is incomplete).
        """
        end = time.monotonic() + self._wait
        try:
            for frame in [*rest, None]:
                self._queue.put(frame, timeout=max(end - time.monotonic(), 0.0))
        except queue.Full:
            pass  # the writer is stuck: ffmpeg stopped taking frames
        self._thread.join(max(end - time.monotonic(), 0.0))
        if self._thread.is_alive():
            if self._proc is not None:
                self._proc.kill()  # the writer's pipe write fails, and it ends
            self._thread.join(1.0)
            if self._proc is not None:  # reaped, its pipes closed: nothing of it is left open
                with contextlib.suppress(subprocess.TimeoutExpired):
                    self._proc.wait(1.0)
                for pipe in (self._proc.stdin, self._proc.stdout, self._proc.stderr):
                    if pipe is not None:
                        with contextlib.suppress(OSError):
                            pipe.close()
            raise OSError(f"ffmpeg took no frame for {self._wait:g} s: it was killed, and the video is incomplete")
        self._gen.close()  # (imageio-ffmpeg waits ``ffmpeg_timeout`` at most, then kills it)
        code = None
        if self._proc is not None:  # ended, or just killed by imageio-ffmpeg: reap it for its exit code
            try:
                code = self._proc.wait(1.0)
            except subprocess.TimeoutExpired:  # stuck in the kernel: reported below as not finished
                code = -1
        if self.error is not None:
            raise OSError(f"the video writer failed: {self.error}") from self.error
        if code is not None and code != 0:
            raise OSError(f"ffmpeg did not finish the video within {self._wait:g} s, or failed (exit code {code}): "
                          "the video is incomplete")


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
        args = (target, (camera.width, camera.height), camera.rate, quality, info)
        if getattr(arm, "realtime", False):
            # ffmpeg's start off the loop's thread: imageio-ffmpeg probes the encoders first (two runs
            # of ffmpeg, a second or more on a busy machine), and a realtime arm steps on meanwhile.
            with anyio.CancelScope(shield=True):  # a cancel meanwhile lands below, where the writer is closed
                writer = await anyio.to_thread.run_sync(_Writer, *args)
        else:  # fast mode: sim time stands still while ffmpeg starts (the video begins where the block does)
            writer = _Writer(*args)
    except BaseException:
        frames.close()
        raise
    try:
        while frames.receive_nowait() is not None:  # published while ffmpeg started: the video begins now
            pass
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
        rest = []
        while (frame := frames.receive_nowait()) is not None:
            rest.append(frame)
        frames.close()
        if getattr(arm, "realtime", False):
            with anyio.CancelScope(shield=True):  # bounded: CLOSE_WAIT
                await anyio.to_thread.run_sync(writer.close, rest)  # once per video
        else:  # fast mode: sim time stands still while ffmpeg finishes (bounded all the same)
            writer.close(rest)
    if info.error is not None:
        raise RenderError(f"the video {str(target)!r} ends after {info.frames} frames: {info.error}") from info.error
