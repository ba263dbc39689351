"""The docs' images show what the code produces: docs/figures.py recomputes the data behind them
(the demo in fast mode, recorded) and it must match docs/figures/figures.json, which the script wrote
beside the images it drew. When this fails, run ``python docs/figures.py`` and commit the new images."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

pytest.importorskip("mcap_protobuf", reason="the viz extra reads the recording")
pytest.importorskip("PIL", reason="the viz extra (pillow) reads the images")

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _figures() -> ModuleType:
    spec = importlib.util.spec_from_file_location("docs_figures", DOCS / "figures.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def recomputed(tmp_path_factory: pytest.TempPathFactory) -> dict[str, object]:
    out = tmp_path_factory.mktemp("figures") / "figures.json"
    run = subprocess.run([sys.executable, str(DOCS / "figures.py"), "--data", str(out)], check=False,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    return json.loads(out.read_text())  # type: ignore[no-any-return]


def test_the_figures_data_matches_what_the_code_produces(recomputed: dict[str, object]) -> None:
    figures = _figures()
    committed = json.loads(figures.DATA.read_text())
    differences = figures.compare(committed, recomputed)
    assert not differences, ("docs/figures/figures.json is stale (run python docs/figures.py):\n"
                             + "\n".join(differences[:20]))


def test_the_committed_camera_images_are_the_ones_the_data_describes() -> None:
    figures = _figures()
    committed = json.loads(figures.DATA.read_text())["camera"]
    for name, expected in committed.items():
        assert not figures.compare(expected, figures._image(DOCS / name), name), f"docs/{name} is not the image drawn"


def test_the_data_shows_the_lesson_as_the_docs_describe_it(recomputed: dict[str, object]) -> None:
    """An independent look at the recomputed data: the sky before, the boards after, one goal that
    succeeded at (1.57, 1.57), the measured joints ending there, the lesson's step settling near it."""
    camera = recomputed["camera"]
    assert camera["before.png"]["uniform"] and not camera["after.png"]["uniform"]  # type: ignore[index]
    joints = recomputed["demo_joints.png"]
    goals = joints["goals"]  # type: ignore[index]
    assert [(g["status"], g["target"]) for g in goals] == [("SUCCEEDED", [1.57, 1.57])]
    assert np.allclose(joints["measured_position"][-1], [1.57, 1.57], atol=0.01)  # type: ignore[index]
    lesson = np.array(recomputed["lesson_vs_ours.png"]["lesson_position"])  # type: ignore[index]
    assert np.allclose(lesson[-1], [1.57, 1.57], atol=0.05)
