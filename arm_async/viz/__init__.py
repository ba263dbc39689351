"""See it and keep it: the Foxglove live view, MCAP recordings, plots and video of an arm.

``async with arm_async.viz.foxglove(arm):`` serves the arm to the Foxglove app, read-only (joint
states, the camera, every body's frame and the arm's geometry for the 3D panel, goal status and
feedback, the parameters; with ``control=True`` also the safe_move and cancel services and
parameter sets, for native clients and the allowed web pages); ``async with arm_async.viz.record(arm, "run.mcap"):``
records the same channels; ``async with arm_async.viz.video(arm, "run.mp4"):`` writes the camera;
``arm_async.viz.plot_recording("run.mcap", "run.png")`` draws the joints against their limits.

Needs the ``viz`` extra (``pip install 'arm_async[viz]'``): foxglove-sdk, mcap,
mcap-protobuf-support, matplotlib, imageio-ffmpeg. Nothing here is imported by ``arm_async``
itself, and each name below imports its own dependencies only when first used.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ._deps import MissingExtra
    from .channels import TOPICS
    from .live import LiveView, foxglove
    from .plot import plot_lesson_vs_recording, plot_recording, read_recording
    from .recorder import Recording, record
    from .video_writer import Video, video

__all__ = (
    "TOPICS",
    "LiveView",
    "MissingExtra",
    "Recording",
    "Video",
    "foxglove",
    "plot_lesson_vs_recording",
    "plot_recording",
    "read_recording",
    "record",
    "video",
)

_MODULES = {
    "MissingExtra": "._deps",
    "TOPICS": ".channels",
    "LiveView": ".live", "foxglove": ".live",
    "plot_lesson_vs_recording": ".plot", "plot_recording": ".plot", "read_recording": ".plot",
    "Recording": ".recorder", "record": ".recorder",
    "Video": ".video_writer", "video": ".video_writer",
}


def __getattr__(name: str) -> Any:
    if name not in _MODULES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(_MODULES[name], __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
