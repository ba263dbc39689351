"""Figure 7: what one camera frame costs the renderer, at three sizes."""

from __future__ import annotations

import statistics
import time
from typing import Any

from .._mujoco import mujoco
from ..camera import CameraConfig, Renderer
from ..scene import load_scene

__all__ = ("render_cost",)


def render_cost(frames: int) -> dict[str, Any]:
    out: dict[str, Any] = {"how": f"median wall ms of update_scene + render + read-back over {frames} frames, "
                                  "at q = (1.57, 1.57) (the boards in view), shadows/reflections off, no MSAA"}
    for width, height in ((320, 240), (640, 480), (1280, 960)):
        scene = load_scene()
        d = mujoco.MjData(scene.model)
        d.qpos[scene.qpos] = (1.57, 1.57)
        mujoco.mj_forward(scene.model, d)
        renderer = Renderer(scene.model, CameraConfig(width=width, height=height))
        try:
            for _ in range(3):
                renderer.render(d)
            times = []
            for _ in range(frames):
                start = time.perf_counter()
                renderer.render(d)
                times.append(time.perf_counter() - start)
        finally:
            renderer.close()
        out[f"{width}x{height}_ms"] = statistics.median(times) * 1e3
    return out
