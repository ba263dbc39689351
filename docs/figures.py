"""Regenerate every image of the docs from the code as it is, and the data the images show.

Run:
    python docs/figures.py          # docs/before.png, after.png, demo_joints.png, lesson_vs_ours.png
                                    # and docs/figures/figures.json (about 15 s)
    python docs/figures.py --data FILE  # only the data, into FILE (what the test compares)
    python docs/figures.py --notes  # the figures quoted in the closing notes (printed, no file)

The images come from the lesson's demo in fast mode (deterministic): ``arm-async demo --record``
saves the camera's view before and after ``look_away`` moved the arm and records the run, then
``arm-async plot`` and ``arm-async plot --lesson`` draw the recording. ``figures.json`` holds what
those images show (the camera's mean colours, the joints every 0.1 s, the goals, the lesson's
simulated move); ``tests/test_docs_figures.py`` recomputes it with ``compute`` and fails when it no
longer matches: then run this script again and commit the new images with the change.
"""

from __future__ import annotations

import contextlib
import io
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

DOCS = Path(__file__).resolve().parent
DATA = DOCS / "figures" / "figures.json"
#: The images of the docs, made in ``compute``'s folder.
IMAGES = ("before.png", "after.png", "demo_joints.png", "lesson_vs_ours.png")
#: The plotted series are compared at this sampling period [s] of sim time.
SAMPLE = 0.1
#: Decimals kept in figures.json (the comparison allows one unit of the last).
DECIMALS = 6


def _round(values: Any) -> Any:
    return np.round(np.asarray(values, dtype=float), DECIMALS).tolist()


def _at(stamps: np.ndarray, values: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """``values`` at the last stamp at or before each time of ``grid`` (what a plot's line passes through)."""
    index = np.clip(np.searchsorted(stamps, grid + 1e-9, side="right") - 1, 0, len(stamps) - 1)
    return values[index]


def _image(path: Path) -> dict[str, Any]:
    from PIL import Image

    pixels = np.asarray(Image.open(path).convert("RGB"), dtype=float)
    return {"shape": list(pixels.shape), "mean_rgb": np.round(pixels.mean(axis=(0, 1)), 2).tolist(),
            "uniform": bool((pixels == pixels[0, 0]).all())}


def compute(folder: Path, *, draw: bool = False) -> dict[str, Any]:
    """Run the demo into ``folder`` and return the data of every figure (``draw``: the images too)."""
    from arm_async.bench import lesson_motion
    from arm_async.cli import main
    from arm_async.viz.plot import plot_lesson_vs_recording, plot_recording, read_recording

    recording = folder / "demo.mcap"
    with contextlib.redirect_stdout(io.StringIO()):
        code = main(["demo", "--fast", "--out", str(folder), "--record", str(recording)])
    if code != 0:
        raise RuntimeError(f"arm-async demo exited {code}")
    data = read_recording(recording)
    if draw:
        plot_recording(recording, folder / "demo_joints.png")  # as `arm-async plot demo.mcap` draws it
        plot_lesson_vs_recording(data, folder / "lesson_vs_ours.png")
    grid = np.arange(0.0, float(data.states[-1]) + 1e-9, SAMPLE)
    goal = next(g for g in data.goals if g.target is not None)
    target = (float(goal.target[0]), float(goal.target[1]))  # type: ignore[index]
    horizon = max(4.0, (goal.end or float(data.states[-1])) - goal.start + 1.0)
    dt, lesson_q, _ = lesson_motion(target, horizon)
    lesson_grid = np.arange(0.0, horizon + 1e-9, SAMPLE)
    lesson_at = lesson_q[np.minimum(np.rint(lesson_grid / dt).astype(int), len(lesson_q) - 1)]
    return {
        "camera": {"before.png": _image(folder / "before.png"), "after.png": _image(folder / "after.png")},
        "demo_joints.png": {
            "joints": data.joints,
            "time": _round(grid),
            "commanded_position": _round(_at(data.reference, data.commanded["position"], grid)),
            "commanded_velocity": _round(_at(data.reference, data.commanded["velocity"], grid)),
            "measured_position": _round(_at(data.states, data.position, grid)),
            "goals": [{"goal_id": g.goal_id, "start": round(g.start, DECIMALS),
                       "end": None if g.end is None else round(g.end, DECIMALS), "status": g.status,
                       "target": g.target} for g in data.goals],
            "limits": {k: v for k, v in data.limits[0][1].items() if k != "stamp"} if data.limits else None,
        },
        "lesson_vs_ours.png": {"target": list(target), "time": _round(lesson_grid),
                               "lesson_position": _round(lesson_at)},
    }


def compare(expected: Any, actual: Any, where: str = "figures.json") -> list[str]:
    """Where ``actual`` differs from ``expected``: numbers by one unit of the last decimal kept."""
    if isinstance(expected, dict) and isinstance(actual, dict):
        if expected.keys() != actual.keys():
            return [f"{where}: keys {sorted(expected)} != {sorted(actual)}"]
        return [d for k in expected for d in compare(expected[k], actual[k], f"{where}[{k!r}]")]
    if isinstance(expected, list) and isinstance(actual, list):
        if len(expected) != len(actual):
            return [f"{where}: {len(expected)} items != {len(actual)}"]
        return [d for i, (e, a) in enumerate(zip(expected, actual)) for d in compare(e, a, f"{where}[{i}]")]
    if isinstance(expected, float | int) and isinstance(actual, float | int) and not isinstance(expected, bool):
        tolerance = 0.5 if "mean_rgb" in where else 1.5 * 10.0**-DECIMALS
        return [] if abs(expected - actual) <= tolerance else [f"{where}: {expected} != {actual}"]
    return [] if expected == actual else [f"{where}: {expected!r} != {actual!r}"]


def regenerate() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        data = compute(folder, draw=True)
        for name in IMAGES:
            (DOCS / name).write_bytes((folder / name).read_bytes())
    DATA.parent.mkdir(exist_ok=True)
    DATA.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {', '.join(IMAGES)} and {DATA.relative_to(DOCS.parent)}")


def notes() -> None:
    """Figures quoted in the closing notes that the benchmark does not print itself."""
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


def data_only(out: Path) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        out.write_text(json.dumps(compute(Path(tmp))) + "\n")


if __name__ == "__main__":
    if "--notes" in sys.argv[1:]:
        notes()
    elif "--data" in sys.argv[1:]:
        data_only(Path(sys.argv[sys.argv.index("--data") + 1]))
    else:
        regenerate()
