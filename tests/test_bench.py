"""The benchmark command runs and reports every figure (values are not asserted here)."""

from __future__ import annotations

import json
import subprocess
import sys

from arm_async.bench import FIGURES


def test_bench_quick_writes_every_figure(tmp_path) -> None:
    out_file = tmp_path / "bench.json"
    out = subprocess.run(
        [sys.executable, "-m", "arm_async.bench", "--quick", "--json", str(out_file)],
        capture_output=True, text=True, timeout=600, check=False,
    )
    assert out.returncode == 0, out.stderr
    report = json.loads(out_file.read_text())
    assert set(FIGURES) <= set(report)
    for key in FIGURES:
        assert report[key]["how"], key
    assert {"camera_off", "camera_on"} <= set(report["overhead"])
    assert "ratio" in report["overhead"]["camera_off"]
    assert {"rtf", "lateness_p99_ms", "camera_off_lateness", "bare_timer_lateness"} <= set(report["realtime"])
    assert {"step_us", "retarget_tick_us", "plan_us"} <= set(report["planning"])
    assert {"lesson", "arm_async"} <= set(report["lesson_vs_ours"])
    assert "640x480_ms" in report["render"]
    assert "How each figure was measured" in out.stdout
