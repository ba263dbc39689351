"""Figure 2: realtime pacing, the stepping task's lateness against a bare sleep loop's."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import anyio
import numpy as np

from ..arm import open_arm
from ..nodes import look_away

if TYPE_CHECKING:
    from .._core import Statistics

__all__ = ("realtime", "timer_baseline")


async def timer_baseline(seconds: float, period: float) -> dict[str, float]:
    """Lateness of a bare event-loop sleep loop at the same cadence: what this machine allows."""
    late = []
    start = anyio.current_time()
    for k in range(1, int(seconds / period) + 1):
        deadline = start + k * period
        wait = deadline - anyio.current_time()
        if wait > 0:
            await anyio.sleep(wait)
        late.append(max(anyio.current_time() - deadline, 0.0))
    arr = np.array(late)
    return {"p50_ms": float(np.percentile(arr, 50) * 1e3), "p99_ms": float(np.percentile(arr, 99) * 1e3),
            "max_ms": float(arr.max() * 1e3)}


async def _paced(seconds: float, camera: bool) -> tuple[float, Any]:
    """Run realtime for ``seconds`` of sim time (look_away on with the camera); (RTF, statistics)."""
    params = {"max_joint_1_angle": 1.57, "max_joint_2_angle": 1.57}
    async with open_arm(realtime=True, camera=camera, params=params) as arm:
        async with anyio.create_task_group() as tg:
            if camera:
                tg.start_soon(look_away, arm)
            start = time.perf_counter()
            await arm.sleep(seconds)
            wall = time.perf_counter() - start
            tg.cancel_scope.cancel()
        return seconds / wall, arm.statistics()


async def realtime(seconds: float, camera: bool) -> dict[str, Any]:
    rtf, s = await _paced(seconds, camera)
    side = seconds / 2
    _, off = await _paced(side, False)
    baseline = await timer_baseline(side, 0.005)

    def ms(st: Statistics) -> dict[str, float]:
        return {"p50_ms": st.lateness_p50 * 1e3, "p99_ms": st.lateness_p99 * 1e3, "max_ms": st.lateness_max * 1e3}

    return {
        "how": f"realtime mode for {seconds:g} s of sim time, camera "
               f"{'on (640x480, 30 Hz) with look_away' if camera else 'off'}; lateness = how late each batch's "
               "first control tick starts behind the wall clock; right after it, for comparison, "
               f"{side:g} s with the camera off and {side:g} s of a bare event-loop sleep loop at the same 5 ms "
               "cadence (what this machine's scheduler allows any program)",
        "rtf": rtf, "lateness_p50_ms": s.lateness_p50 * 1e3, "lateness_p99_ms": s.lateness_p99 * 1e3,
        "lateness_max_ms": s.lateness_max * 1e3, "resyncs": s.resyncs, "frames_rendered": s.frames_rendered,
        "camera_off_lateness": ms(off), "bare_timer_lateness": baseline,
        "camera_minus_bare_p99_ms": s.lateness_p99 * 1e3 - baseline["p99_ms"],
        "frames_late": s.frames_late, "frames_skipped": s.frames_skipped,
    }
