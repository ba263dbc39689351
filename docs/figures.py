"""Figures quoted in the closing notes that the benchmark does not print itself.

Run: python docs/figures.py
"""

import time

import anyio

import arm_async
from arm_async.bench import drain_frames


async def main() -> None:
    async with arm_async.open_arm(camera=False) as arm:
        for target in [(1.57, 1.57), (0.2, 3.0), (3.0, 0.1), (0.5, 0.5), (2.0, 2.5)]:
            r = await arm.safe_move(*target)
            print(f"safe_move{target}: time_elapsed {r.time_elapsed:.3f} s, planned {r.planned_duration:.4f} s, "
                  f"ratio {r.time_elapsed / r.planned_duration:.4f}")
    for camera in (False, True):
        async with arm_async.open_arm(camera=camera) as arm, anyio.create_task_group() as tg:
            if camera:
                tg.start_soon(drain_frames, arm)
            start = time.perf_counter()
            await arm.sleep(10)
            wall = time.perf_counter() - start
            what = "on 640x480 @ 30 Hz, subscribed" if camera else "off"
            print(f"holding still, camera {what}: 10 s of sim in {wall:.3f} s = {10 / wall:.0f}x real time")
            tg.cancel_scope.cancel()


anyio.run(main)
