"""Figures 9 and 10, measured by the extras' own bench modules (``arm_async.remote.bench``,
``arm_async.viz.bench``), or a note saying why they were skipped."""

from __future__ import annotations

from typing import Any

__all__ = ("remote", "viz_cost")


def remote(quick: bool, camera: bool) -> dict[str, Any]:
    """Figure 9 (``arm_async.remote.bench``), or a note when eclipse-zenoh is not installed."""
    try:
        import zenoh  # noqa: F401
    except ImportError:
        return {"how": "skipped: eclipse-zenoh is not installed (pip install 'arm_async[remote]')", "skipped": True}
    from ..remote.bench import remote_figures

    return remote_figures(quick=quick, camera=camera)


def viz_cost(quick: bool, camera: bool) -> dict[str, Any]:
    """Figure 9 (``arm_async.viz.bench``), or a note saying why it was skipped."""
    try:
        from ..viz._deps import need

        for module in ("foxglove", "websockets", "PIL", "imageio_ffmpeg"):
            need(module, "figure 9 (the live view's cost)")
        from ..viz.bench import live_view_cost
    except ImportError as exc:
        return {"how": f"skipped: {exc}", "skipped": True}
    return live_view_cost(quick, camera)
