"""The package as users install it: the wheel ships the typing markers and the licence."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_license_is_the_apache_2_text_named_in_pyproject() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == "Apache-2.0"
    text = (ROOT / "LICENSE").read_text()
    assert "Apache License\n                           Version 2.0, January 2004" in text
    assert "TERMS AND CONDITIONS FOR USE, REPRODUCTION, AND DISTRIBUTION" in text
    assert "END OF TERMS AND CONDITIONS" in text and len(text) > 11000  # the full text, not a stub


def test_the_wheel_ships_py_typed_and_the_license(tmp_path) -> None:
    out = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", str(ROOT), "-w", str(tmp_path), "--no-deps", "-q"],
        capture_output=True, text=True, timeout=300, check=False,
    )
    if out.returncode != 0 and "hatchling" in out.stderr and "No matching distribution" in out.stderr:
        pytest.skip("hatchling is not available to pip on this machine (offline?)")
    assert out.returncode == 0, out.stderr
    (wheel,) = tmp_path.glob("arm_async-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    assert {"arm_async/py.typed", "trajectories/py.typed"} <= names
    licenses = [n for n in names if n.endswith(".dist-info/licenses/LICENSE")]
    assert len(licenses) == 1
    assert zipfile.ZipFile(wheel).read(licenses[0]).decode() == (ROOT / "LICENSE").read_text()
    metadata = zipfile.ZipFile(wheel).read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
    assert "License-Expression: Apache-2.0" in metadata and "License-File: LICENSE" in metadata
    assert "arm_async/scenes/simple_arm/scene.xml" in names and "arm_async/robot_spawn.toml" in names
    # Only our two packages at the top: a top-level `scenes` would collide with any user's scenes/ folder.
    assert {n.split("/")[0] for n in names if not n.split("/")[0].endswith(".dist-info")} == {
        "arm_async", "trajectories"}


def test_a_scenes_folder_of_the_users_changes_nothing(tmp_path) -> None:
    """A project of the user's with its own ``scenes`` package, run from its folder: both work."""
    (tmp_path / "scenes").mkdir()
    (tmp_path / "scenes" / "__init__.py").write_text("MINE = True\n")
    code = (
        "import anyio, scenes, arm_async\n"
        "async def main():\n"
        "    async with arm_async.open_arm(camera=False) as arm:\n"
        "        print(*arm.joint_names, (await arm.safe_move(0.5, 0.5)).status.name, scenes.MINE)\n"
        "anyio.run(main)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=120, check=False)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["joint_1", "joint_2", "SUCCEEDED", "True"]
    cli = subprocess.run([sys.executable, "-m", "arm_async.cli", "demo", "--fast", "--no-camera", "--out", "out"],
                         cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120, check=False)
    assert cli.returncode == 0 and "Traceback" not in cli.stderr, cli.stderr


def test_the_sdist_includes_the_license() -> None:
    hatch = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["hatch"]["build"]["targets"]
    assert "LICENSE" in hatch["sdist"]["include"]
