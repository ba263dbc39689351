"""The package as users install it: the wheel ships the typing markers and the licence."""

from __future__ import annotations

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
    assert "scenes/simple_arm/scene.xml" in names and "arm_async/robot_spawn.toml" in names


def test_the_sdist_includes_the_license() -> None:
    hatch = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["hatch"]["build"]["targets"]
    assert "LICENSE" in hatch["sdist"]["include"]
