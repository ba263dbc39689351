"""The files a user keeps: the plot, the video, the lesson comparison; the limits and goal phases
a recording holds; the CLI's flags; and that the core never pays for any of it."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import warnings

import pytest

pytest.importorskip("foxglove", reason="the viz extra (foxglove-sdk) is not installed")
pytest.importorskip("matplotlib", reason="the viz extra (matplotlib) is not installed")
pytest.importorskip("imageio_ffmpeg", reason="the viz extra (imageio-ffmpeg) is not installed")

import imageio_ffmpeg
import numpy as np
from PIL import Image
from test_viz_record import CAMERA_RATE, periods  # tests/ is on sys.path (rootdir conftest)

from arm_async import open_arm
from arm_async.cli import main
from arm_async.testing import SafetyMonitor
from arm_async.viz import plot_recording, read_recording, record, video

PARAMS = {"max_joint_1_angle": 1.57, "max_joint_2_angle": 1.57}


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


def video_frames(path) -> tuple[tuple[int, int], float, int]:
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    # imageio-ffmpeg (0.8) leaves the pipes of an ffmpeg that has read to the end unclosed (read_frames
    # closes them only for an ffmpeg still running): its ResourceWarning, at the last frame, is not ours.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ResourceWarning)
        return tuple(meta["size"]), meta["fps"], sum(1 for _ in reader)


@pytest.mark.anyio
async def test_the_video_holds_every_frame_of_the_block(tmp_path) -> None:
    path = tmp_path / "run.mp4"
    async with open_arm(camera=True, params=PARAMS) as arm, arm.frames(queue_size=1000) as mine:
        await arm.sleep(0.2)
        t0 = arm.time
        async with video(arm, path) as vid:
            await arm.safe_move(1.0, 1.2)
        last = None
        seen = 0
        # A frame arrives one camera period (its latency) after its stamp: the video holds every
        # frame delivered after t0, stamped after t0 minus that latency.
        after = (round(t0 / arm.dt) - round(arm.camera.delay / arm.dt)) * arm.dt
        while (frame := mine.receive_nowait()) is not None:
            if round(frame.stamp / arm.dt) > round(after / arm.dt):
                seen, last = seen + 1, frame.stamp
    size, fps, count = video_frames(path)
    assert size == (640, 480) and fps == CAMERA_RATE
    assert count == vid.frames == seen == periods(CAMERA_RATE, arm.dt, after, last)
    assert vid.repeated == 0


@pytest.mark.anyio
async def test_a_render_process_that_dies_ends_only_the_images_of_a_recording_and_a_video(tmp_path) -> None:
    import os
    import signal

    from arm_async import RenderError

    mcap, mp4 = tmp_path / "run.mcap", tmp_path / "run.mp4"
    async with open_arm(camera=True, params=PARAMS) as arm:
        async with record(arm, mcap) as rec:
            with pytest.raises(RenderError, match="ends after .* frames: the camera renderer stopped") as failed:
                async with video(arm, mp4) as vid:
                    await arm.sleep(0.3)
                    os.kill(arm._core.camera.processes()[0].pid, signal.SIGKILL)  # the renderer dies
                    result = await arm.safe_move(1.0, 1.2)  # the body is not interrupted
                    t_end = arm.time
        assert result.succeeded and isinstance(vid.error, RenderError)
        assert isinstance(rec.feed.camera_error, RenderError)
        assert "run.mp4" in str(failed.value)
    # The video is a complete file holding the frames before the failure.
    _, _, count = video_frames(mp4)
    assert count == vid.frames >= 5
    # The recording goes on without images: joint states to the end of the block.
    recorded = read_recording(mcap)
    assert recorded.states[-1] == pytest.approx(t_end, abs=0.021)
    assert recorded.position[-1] == pytest.approx((1.0, 1.2), abs=0.01)
    assert 5 <= rec.messages["/rgb_camera/image_raw"] < 0.3 * CAMERA_RATE + 3


@pytest.mark.anyio
async def test_a_recording_holds_the_limits_in_force_and_each_goals_phases(tmp_path) -> None:
    path = tmp_path / "run.mcap"
    async with open_arm(camera=False, params=PARAMS) as arm:
        monitor = SafetyMonitor.attach(arm)  # the independent oracle of the limits in force
        async with record(arm, path):
            await arm.safe_move(1.5, 1.5)
            first = await arm.start_move(0.0, 0.0)
            await arm.sleep(0.8)  # at full speed
            arm.params.update(max_velocity=0.3, max_acceleration=0.5)  # lowered under the moving arm
            second = await arm.start_move(0.2, 0.2, speed=0.5)  # preempts the first
            await arm.sleep(0.5)
            second.cancel()
            await second.wait()
            await arm.sleep(0.2)
            in_force = monitor.limits
    data = read_recording(path)
    assert [g.status for g in data.goals] == ["SUCCEEDED", "PREEMPTED", "CANCELED"]
    assert data.goals[1].goal_id == first.id and data.goals[2].goal_id == second.id
    assert data.goals[2].canceling is not None and data.goals[2].start < data.goals[2].canceling < data.goals[2].end
    assert data.goals[1].canceling is None and data.goals[1].end == pytest.approx(data.goals[2].start)
    _, last = data.limits[-1]
    assert (tuple(last["max_velocity"]), tuple(last["max_acceleration"]), tuple(last["max_jerk"])) == in_force
    assert max(last["max_velocity"]) > 0.15  # rule 2: the faster old limits stay in force until the arm slows
    assert data.position.shape == (len(data.states), 2) and data.commanded["jerk"].shape == (len(data.reference), 2)
    out = plot_recording(data, tmp_path / "run.png")
    with Image.open(out) as png:
        assert png.size == (740, 900)  # 3.3 in per joint + 0.8 in, 9 in tall, at 100 dpi
        colours = np.unique(np.asarray(png.convert("RGB")).reshape(-1, 3), axis=0)
        assert len(colours) > 50  # drawn, not blank


def test_the_cli_records_plots_and_films_the_demo(tmp_path, capsys) -> None:
    mcap, mp4 = tmp_path / "demo.mcap", tmp_path / "demo.mp4"
    assert main(["demo", "--out", str(tmp_path), "--record", str(mcap), "--video", str(mp4)]) == 0
    text = capsys.readouterr().out
    assert f"recorded {mcap}" in text and f"video {mp4}" in text and "safe_move SUCCEEDED" in text
    data = read_recording(mcap)
    size, _, frames = video_frames(mp4)
    # one frame per camera period: the k-th at tick round(k / (rate dt)), up to half a tick after k / rate
    assert size == (640, 480) and frames == periods(CAMERA_RATE, 0.001, 0.0, frames / CAMERA_RATE + 0.0005)
    assert data.messages["/rgb_camera/image_raw"] >= frames  # the recorder closes after the video
    assert main(["plot", str(mcap), "-o", str(tmp_path / "joints.png")]) == 0
    assert main(["plot", str(mcap), "--lesson"]) == 0
    assert "wrote" in capsys.readouterr().out
    with Image.open(tmp_path / "joints.png") as png:
        assert png.size == (740, 900)
    with Image.open(tmp_path / "demo.lesson.png") as png:
        assert png.size == (1100, 950)
    # one-line errors that say what to do
    assert main(["plot", str(tmp_path / "nope.mcap")]) == 2
    assert "record one with arm-async demo --record" in capsys.readouterr().err
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap file")
    assert main(["plot", str(tmp_path / "junk.mcap")]) == 2
    assert "not a readable MCAP file" in capsys.readouterr().err


def test_move_and_mover_take_the_flags(tmp_path, capsys) -> None:
    assert main(["move", "0.5", "0.5", "--record", str(tmp_path / "move.mcap")]) == 0
    # --video turns the camera on
    assert main(["mover", "--duration", "1", "--video", str(tmp_path / "mover.mp4")]) == 0
    assert main(["move", "0.2", "0.2", "--foxglove", "--foxglove-port", "0", "--fast", "--hold", "0.2"]) == 0
    text = capsys.readouterr().out
    assert "live view: ws://127.0.0.1:" in text and "holding:" in text
    assert read_recording(tmp_path / "move.mcap").goals[0].status == "SUCCEEDED"
    assert video_frames(tmp_path / "mover.mp4")[2] == 29  # 1 s at 30 Hz; the last arrives after the end
    assert main(["move", "0.1", "0.1", "--record", str(tmp_path / "missing" / "x.mcap")]) == 2
    assert "does not exist" in capsys.readouterr().err


CHECK = """
import sys
{prelude}
import arm_async, arm_async.cli
from arm_async.cli import main
code = main(["demo", "--no-camera", "--out", sys.argv[1]])
assert code == 0, code
code = main(["params"])
assert code == 0, code
heavy = sorted(m for m in sys.modules if m.split(".")[0] in {{"foxglove", "mcap", "mcap_protobuf", "matplotlib",
               "imageio", "imageio_ffmpeg", "websockets", "PIL"}} or m.startswith("arm_async.viz"))
print("HEAVY", heavy)
{after}
"""

BLOCK = """
import importlib.abc
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {"foxglove", "mcap", "mcap_protobuf", "matplotlib", "imageio_ffmpeg", "websockets"}:
            raise ImportError(f"No module named {name!r} (blocked by the test)")
        return None
sys.meta_path.insert(0, Block())
"""


def test_the_core_and_the_demo_import_none_of_the_viz_extra(tmp_path) -> None:
    out = subprocess.run([sys.executable, "-c", CHECK.format(prelude="", after=""), str(tmp_path)],
                         capture_output=True, text=True, timeout=120, check=False)
    assert out.returncode == 0, out.stderr
    assert "HEAVY []" in out.stdout


def test_without_the_viz_extra_the_core_works_and_the_flags_say_what_to_install(tmp_path) -> None:
    after = textwrap.dedent("""
        code = main(["move", "0.1", "0.1", "--record", sys.argv[1] + "/x.mcap"])
        print("CODE", code)
        import arm_async.viz as viz
        try:
            viz.foxglove
        except ImportError as exc:
            print("RAISED", type(exc).__name__, exc)
    """)
    out = subprocess.run([sys.executable, "-c", CHECK.format(prelude=BLOCK, after=after), str(tmp_path)],
                         capture_output=True, text=True, timeout=120, check=False)
    assert out.returncode == 0, out.stderr
    assert "CODE 2" in out.stdout
    assert ("pip install 'arm_async[viz]'" in out.stderr and "pip install '.[viz]'" in out.stderr
            and "Traceback" not in out.stderr)
    assert "RAISED MissingExtra" in out.stdout and "foxglove-sdk" in out.stdout


@pytest.fixture
def one_move(tmp_path, capsys):
    """A recorded move (joint_1 to its zone's upper bound) and what the command printed."""
    mcap = tmp_path / "move.mcap"
    assert main(["move", "1.57", "0.5", "--record", str(mcap)]) == 0
    return mcap, capsys.readouterr().out


def test_sizes_under_1_mb_print_in_kb(one_move) -> None:
    mcap, text = one_move
    size = mcap.stat().st_size
    assert size < 1e6 and f"{mcap}: " in text and f"{size / 1e3:.1f} kB" in text  # not "0.1 MB"


def test_plot_of_one_joint_reports_what_it_drew(one_move, capsys) -> None:
    mcap, _ = one_move
    out = mcap.with_name("j1.png")
    assert main(["plot", str(mcap), "--joints", "joint_1", "-o", str(out)]) == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith(f"wrote {out} (joint_1; ") and "joint_2" not in line


def test_plot_legend_fits_and_its_lines_and_labels_are_told_apart(one_move, monkeypatch) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from arm_async.viz import plot

    mcap, _ = one_move
    figures = []
    save = plot._save
    monkeypatch.setattr(plot, "_save", lambda fig, out: figures.append(fig) or save(fig, out))
    plot.plot_recording(mcap, mcap.with_name("j1.png"), joints=["joint_1"])
    fig = figures[0]
    canvas = FigureCanvasAgg(fig)  # drawn again as savefig drew it: the same layout, the same pixels
    canvas.draw()
    renderer = canvas.get_renderer()
    box = fig.bbox
    legend = fig.legends[0].get_window_extent(renderer)
    assert box.x0 <= legend.x0 and legend.x1 <= box.x1 and box.y0 <= legend.y0, (legend, box)
    lines = {line.get_label(): line for ax in fig.axes for line in ax.get_lines()}
    zone, limit = lines["safe zone"], lines["limit in force"]
    assert (zone.get_color(), zone.get_linestyle()) != (limit.get_color(), limit.get_linestyle())
    position = fig.axes[0]  # joint_1's position: the goal's label above the zone's upper bound (1.57 rad)
    label = next(t for t in position.texts if t.get_text().startswith("#1 "))
    top = position.transData.transform((0.0, 1.57))[1]
    assert label.get_window_extent(renderer).y0 > top
