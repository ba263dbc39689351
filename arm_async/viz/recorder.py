"""Recording an arm to MCAP (``record``): the live view's channels, zstd-compressed, which
Foxglove opens directly and ``arm-async plot`` reads back.

The file's metadata record ``arm_async`` says what was recorded: the scene, the joints and their
units, the control period, the camera, the keep-out boxes [m] and the parameter specs
(``read_metadata``). MCAP writing
costs CPU in the thread that logs: about 1 ms per 640x480 raw frame (zstd compresses rendered
frames some 400 times), some 50 µs per joint state (see the README's measured costs).
"""

from __future__ import annotations

import json
import os
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ._deps import need
from .channels import JPEG_QUALITY
from .feed import ChannelFeed, open_feed

if TYPE_CHECKING:
    from ..interface import LocalArmLike

__all__ = ("COMPRESSIONS", "METADATA", "Recording", "open_writer", "read_metadata", "record")

#: MCAP chunk compressions: zstd (the default: smallest), lz4 (faster to read), none.
COMPRESSIONS = ("zstd", "lz4", "none")
#: Name of the metadata record.
METADATA = "arm_async"


@dataclass
class Recording:
    """An MCAP recording in progress (``record`` yields it).

    Attributes:
        path: The file being written.
        feed: What feeds it (``feed.stats`` counts the messages per topic).
    """

    path: Path
    feed: ChannelFeed

    @property
    def messages(self) -> dict[str, int]:
        """Messages written so far, per topic."""
        return dict(self.feed.stats.messages)


def metadata(arm: LocalArmLike, image: str) -> dict[str, str]:
    """The ``arm_async`` metadata record for ``arm`` (every value a string, as MCAP wants)."""
    from .. import __version__
    from .channels import TOPICS, image_topic

    specs = arm.params.specs
    camera = arm.camera
    topics = dict(TOPICS)
    if camera is not None:
        topics["image"] = image_topic(camera.name, image)
    return {
        "version": str(__version__),
        "joints": json.dumps(list(arm.joint_names)),
        "units": json.dumps([specs[f"min_joint_{i + 1}_angle"].unit for i in range(len(arm.joint_names))]),
        "dt": repr(arm.dt),
        "joint_state_rate": "50.0",
        "camera": json.dumps(None if camera is None else {
            "name": camera.name, "width": camera.width, "height": camera.height, "rate": camera.rate,
            "fov": camera.fov}),
        "image": image,
        "topics": json.dumps(topics),
        "keep_out": json.dumps([{"center": list(b.center), "half_size": list(b.half_size)} for b in arm.keep_out]),
        "specs": json.dumps({k: {"default": list(s.default) if isinstance(s.default, tuple) else s.default,
                                 "unit": s.unit, "low": s.low, "high": s.high, "per_joint": s.per_joint, "doc": s.doc}
                             for k, s in specs.items()}),
    }


def open_writer(context: Any, path: str | os.PathLike[str], *, compression: str = "zstd",
                overwrite: bool = True) -> Any:
    """An MCAP writer on ``context`` at ``path`` (a clear error when it cannot be written)."""
    fg = need("foxglove", "the MCAP recording")
    from foxglove.mcap import MCAPCompression, MCAPWriteOptions

    if compression not in COMPRESSIONS:
        raise ValueError(f"compression must be one of {', '.join(map(repr, COMPRESSIONS))}, got {compression!r}")
    kind = {"zstd": MCAPCompression.Zstd, "lz4": MCAPCompression.Lz4, "none": None}[compression]
    target = Path(path)
    if target.is_dir():
        raise IsADirectoryError(f"cannot record to {str(target)!r}: it is a folder; name a file like run.mcap")
    if not target.parent.exists():
        raise FileNotFoundError(f"cannot record to {str(target)!r}: the folder {str(target.parent)!r} does not exist")
    try:
        return fg.open_mcap(target, allow_overwrite=overwrite, context=context,
                            writer_options=MCAPWriteOptions(compression=kind))
    except FileExistsError:
        raise FileExistsError(f"{str(target)!r} exists: pass overwrite=True to replace it") from None


@asynccontextmanager
async def record(
    arm: LocalArmLike,
    path: str | os.PathLike[str],
    *,
    image: str = "raw",
    compression: str = "zstd",
    overwrite: bool = True,
    jpeg_quality: int = JPEG_QUALITY,
) -> AsyncIterator[Recording]:
    """Record ``arm`` to the MCAP file ``path`` for the block (the live view's channels).

    Every joint state (50 Hz) and, when the arm has a camera, every frame (at the camera rate)
    published while the block runs is in the file when it ends, with the goal status, feedback,
    plans, the limits in force and the parameters; the geometry and the metadata come first.

    Args:
        arm: An open arm.
        path: The ``.mcap`` file to write.
        image: "raw" (lossless RGB8; zstd compresses rendered frames well) or "jpeg".
        compression: MCAP chunk compression, "zstd", "lz4" or "none".
        overwrite: Replace an existing file (False: ``FileExistsError``).
        jpeg_quality: JPEG quality (1-95) with ``image="jpeg"``.
    """
    fg = need("foxglove", "the MCAP recording")
    context = fg.Context()
    async with recording(arm, context, path, image=image, compression=compression, overwrite=overwrite,
                         jpeg_quality=jpeg_quality) as rec:
        yield rec


@asynccontextmanager
async def recording(arm: LocalArmLike, context: Any, path: str | os.PathLike[str] | None, *, image: str,
                    compression: str, overwrite: bool, jpeg_quality: int) -> AsyncIterator[Recording]:
    """A channel feed into ``context``, with an MCAP writer on it when ``path`` is given (the live view
    passes its server's context, so both sinks share the channels and their encoding)."""
    writer = None
    if path is not None:
        writer = open_writer(context, path, compression=compression, overwrite=overwrite)
        writer.write_metadata(METADATA, metadata(arm, image))
    try:
        async with open_feed(arm, context, image=image, jpeg_quality=jpeg_quality) as b:
            yield Recording(Path(path) if path is not None else Path(), b)
    finally:
        if writer is not None:
            writer.close()


def read_metadata(reader: Any) -> dict[str, Any]:
    """The ``arm_async`` metadata of an open ``mcap`` reader, decoded (``{}`` when absent)."""
    for record in reader.iter_metadata():
        if record.name == METADATA:
            out: dict[str, Any] = {}
            for key, value in record.metadata.items():
                try:
                    out[key] = json.loads(value)
                except ValueError:
                    out[key] = value
            return out
    return {}
