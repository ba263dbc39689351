"""The package as users install it: the wheel ships the typing markers and the licence."""

from __future__ import annotations

import importlib.util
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


def build_wheel(dest: Path) -> Path:
    out = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", str(ROOT), "-w", str(dest), "--no-deps", "-q"],
        capture_output=True, text=True, timeout=300, check=False,
    )
    if out.returncode != 0 and "hatchling" in out.stderr and "No matching distribution" in out.stderr:
        pytest.skip("hatchling is not available to pip on this machine (offline?)")
    assert out.returncode == 0, out.stderr
    (wheel,) = dest.glob("arm_async-*.whl")
    return wheel


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    return build_wheel(tmp_path_factory.mktemp("dist"))


def test_the_wheel_ships_py_typed_and_the_license(wheel) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    assert {"arm_async/py.typed", "trajectories/py.typed"} <= names
    licenses = [n for n in names if n.endswith(".dist-info/licenses/LICENSE")]
    assert len(licenses) == 1
    assert zipfile.ZipFile(wheel).read(licenses[0]).decode() == (ROOT / "LICENSE").read_text()
    metadata = zipfile.ZipFile(wheel).read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
    assert "License-Expression: Apache-2.0" in metadata and "License-File: LICENSE" in metadata
    assert "arm_async/robot_spawn.toml" in names


def test_the_repositorys_scenes_folder_is_installed_inside_arm_async(wheel) -> None:
    """scenes/ stays at the repository's root, MJCF only; the wheel puts those very files in
    arm_async/scenes/ and has no top-level `scenes`, which would collide with any user's scenes/."""
    mjcf = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "scenes").rglob("*") if p.is_file())
    assert mjcf == ["scenes/simple_arm/scene.xml", "scenes/simple_arm/simple_arm.xml"]  # no __init__.py
    archive = zipfile.ZipFile(wheel)
    names = set(archive.namelist())
    assert {n for n in names if n.startswith("arm_async/scenes/")} == {f"arm_async/{n}" for n in mjcf}
    for name in mjcf:
        assert archive.read(f"arm_async/{name}") == (ROOT / name).read_bytes()
    assert {n.split("/")[0] for n in names if not n.split("/")[0].endswith(".dist-info")} == {
        "arm_async", "trajectories"}


USER = (
    "import anyio, scenes, arm_async\n"
    "from arm_async.scene import scenes_folder\n"
    "async def main():\n"
    "    async with arm_async.open_arm(camera=False) as arm:\n"
    "        print(*arm.joint_names, (await arm.safe_move(0.5, 0.5)).status.name, scenes.MINE, scenes_folder())\n"
    "anyio.run(main)\n"
)


def users_project(tmp_path: Path) -> Path:
    """A project of the user's with its own ``scenes`` package (no MJCF in it)."""
    project = tmp_path / "project"
    (project / "scenes").mkdir(parents=True)
    (project / "scenes" / "__init__.py").write_text("MINE = True\n")
    return project


def run_users_project(project: Path, env: dict[str, str]) -> Path:
    """The user's code and ``arm-async demo``, run from the project's folder: both work; returns the
    folder the arm read its scenes from."""
    out = subprocess.run([sys.executable, "-c", USER], cwd=project, env=env, capture_output=True, text=True,
                         timeout=120, check=False)
    assert out.returncode == 0, out.stderr
    *words, folder = out.stdout.split()
    assert words == ["joint_1", "joint_2", "SUCCEEDED", "True"]
    cli = subprocess.run([sys.executable, "-m", "arm_async.cli", "demo", "--fast", "--no-camera", "--out", "out"],
                         cwd=project, env=env, capture_output=True, text=True, timeout=120, check=False)
    assert cli.returncode == 0 and "Traceback" not in cli.stderr, cli.stderr
    return Path(folder)


def test_a_scenes_folder_of_the_users_changes_nothing(tmp_path) -> None:
    """From this checkout (the editable install): the scenes come from the repository's scenes/."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    assert run_users_project(users_project(tmp_path), env) == ROOT / "scenes"


def test_the_installed_wheel_finds_its_scenes_whatever_the_working_folder(wheel, tmp_path) -> None:
    """The wheel unpacked as pip installs it (ahead of the editable install on the path): the arm
    reads the scenes installed inside arm_async, not the repository's, not the user's scenes/."""
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"} | {"PYTHONPATH": str(site)}
    assert run_users_project(users_project(tmp_path), env) == site / "arm_async" / "scenes"


def test_the_sdist_includes_the_license_and_the_scenes() -> None:
    """The sdist keeps the repository's layout (scenes/ at the root): a wheel built from it installs
    them inside arm_async as the checkout's does."""
    hatch = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["hatch"]["build"]["targets"]
    assert {"LICENSE", "scenes"} <= set(hatch["sdist"]["include"])
    assert hatch["wheel"]["force-include"] == {"scenes": "arm_async/scenes"}


def test_ci_runs_the_install_matrix_and_a_failing_row_fails_it(monkeypatch, tmp_path, capsys) -> None:
    """.ci/run runs .ci/matrix.py under `set -e`; the matrix exits 1 when one row fails (the others
    still run), 0 when all pass, 2 for a row it does not know."""
    run = (ROOT / ".ci" / "run").read_text()
    commands = [line.split("#")[0].strip() for line in run.splitlines() if not line.startswith("#")]
    assert "set -euo pipefail" in commands and "python .ci/matrix.py" in commands
    spec = importlib.util.spec_from_file_location("matrix", ROOT / ".ci" / "matrix.py")
    assert spec is not None and spec.loader is not None
    matrix = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(matrix)
    ran: list[str] = []

    def go(row) -> str | None:
        ran.append(row.name)
        return f"{row.name}: broken" if row.name in broken else None

    monkeypatch.setattr(matrix.Row, "go", go)
    monkeypatch.setattr(matrix, "build_wheel", lambda dist: dist / "arm_async-0-py3-none-any.whl")
    broken = {"viz"}
    assert matrix.main([]) == 1
    assert sorted(ran) == ["base", "remote", "remote+viz", "ros2", "viz"]
    assert "FAILED viz: broken" in capsys.readouterr().err
    broken = set()
    assert matrix.main(["remote"]) == 0
    assert matrix.main(["nope"]) == 2
    assert "the rows are base, viz, remote, remote+viz" in capsys.readouterr().err
