"""The pytest plugin as other projects meet it: loaded in every pytest session, it must cost nothing.

Each test runs pytest in a subprocess, in a temporary folder with its own tiny test files and no
MUJOCO_GL, so the plugin is loaded exactly as in someone else's project.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: Run pytest as if pytest-asyncio were not installed: its entry point is disabled, and importing
#: it fails exactly as it does when it is absent.
WITHOUT_PYTEST_ASYNCIO = '''
import importlib.abc
import sys


class NotInstalled(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == "pytest_asyncio" or name.startswith("pytest_asyncio."):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None


sys.meta_path.insert(0, NotInstalled())
import pytest

sys.exit(pytest.main(["-p", "no:asyncio", *sys.argv[1:]]))
'''

UNRELATED = '''
import os
import sys


def test_an_unrelated_project(request):
    assert request.config.pluginmanager.has_plugin("arm_async")  # the plugin is loaded ...
    assert "arm_async.testing.plugin" in sys.modules
    assert "mujoco" not in sys.modules                              # ... and costs nothing
    assert "arm_async.arm" not in sys.modules and "arm_async._core" not in sys.modules
    assert "MUJOCO_GL" not in os.environ and "PYOPENGL_PLATFORM" not in os.environ
    print("PYTEST_ASYNCIO_IMPORTED", "pytest_asyncio" in sys.modules)
'''

ANYIO_TESTS = '''
import pytest
import sniffio

from arm_async import GoalStatus


@pytest.fixture(params=["asyncio", "trio"])
def anyio_backend(request):
    return request.param


@pytest.mark.anyio
async def test_arm_on_anyio(arm, anyio_backend):
    assert sniffio.current_async_library() == anyio_backend
    assert arm.monitor is not None and arm.camera is None and arm.time < 0.1
    result = await arm.safe_move(0.5, 0.25)
    assert result.status is GoalStatus.SUCCEEDED
    assert arm.monitor.ticks >= result.time_elapsed / arm.dt - 1


@pytest.mark.anyio
async def test_arm_factory_on_anyio(arm_factory, anyio_backend):
    async with arm_factory(start=(1.0, 0.5), params={"max_velocity": 0.5}) as arm:
        result = await arm.safe_move(0.0, 0.0)
        assert result.time_elapsed >= 2.0 and arm.monitor is not None
'''

ASYNCIO_TESTS = '''
import asyncio

import pytest

from arm_async import GoalStatus


@pytest.mark.asyncio
async def test_arm_on_pytest_asyncio(arm):
    asyncio.get_running_loop()
    result = await arm.safe_move(0.5, 0.25)
    assert result.status is GoalStatus.SUCCEEDED and arm.monitor is not None


@pytest.mark.asyncio
async def test_arm_factory_on_pytest_asyncio(arm_factory):
    async with arm_factory(start=(0.2, 0.2)) as arm:
        assert (await arm.safe_move(0.0, 0.0)).status is GoalStatus.SUCCEEDED


def test_a_sync_test_gets_a_clear_error(arm):
    pass
'''

INI = """
[pytest]
asyncio_mode = strict
asyncio_default_fixture_loop_scope = function
asyncio_default_test_loop_scope = function
"""


def _env() -> dict[str, str]:
    drop = ("MUJOCO_GL", "PYOPENGL_PLATFORM", "PYTEST_ADDOPTS", "PYTEST_PLUGINS", "PYTEST_DISABLE_PLUGIN_AUTOLOAD")
    return {k: v for k, v in os.environ.items() if k not in drop}


def run_pytest(folder: Path, files: dict[str, str], *, python: str = sys.executable,
               without_pytest_asyncio: bool = False) -> tuple[subprocess.CompletedProcess[str], dict[str, str]]:
    """Run pytest in ``folder`` on ``files``; the result and each test's outcome by name."""
    for name, text in files.items():
        (folder / name).write_text(textwrap.dedent(text))
    (folder / "pytest.ini").write_text(INI)
    report = folder / "report.xml"
    args = ["-p", "no:cacheprovider", "-s", f"--junit-xml={report}", *files]
    if without_pytest_asyncio:
        (folder / "run.py").write_text(WITHOUT_PYTEST_ASYNCIO)
        command = [python, "run.py", *args]
    else:
        command = [python, "-m", "pytest", *args]
    out = subprocess.run(command, cwd=folder, env=_env(), capture_output=True, text=True, timeout=300, check=False)
    outcomes: dict[str, str] = {}
    if report.exists():
        for case in ET.parse(report).iter("testcase"):
            kinds = [child.tag for child in case if child.tag in ("failure", "error", "skipped")]
            outcomes[case.get("name", "")] = kinds[0] if kinds else "passed"
    return out, outcomes


def test_an_unrelated_project_loads_no_mujoco_and_leaves_mujoco_gl_alone(tmp_path) -> None:
    out, outcomes = run_pytest(tmp_path, {"test_unrelated.py": UNRELATED})
    assert outcomes == {"test_an_unrelated_project": "passed"}, out.stdout + out.stderr


def test_without_pytest_asyncio_pytest_runs_and_the_fixtures_work_on_anyio(tmp_path) -> None:
    out, outcomes = run_pytest(tmp_path, {"test_unrelated.py": UNRELATED, "test_anyio.py": ANYIO_TESTS},
                               without_pytest_asyncio=True)
    assert outcomes == {
        "test_an_unrelated_project": "passed",
        "test_arm_on_anyio[asyncio]": "passed",
        "test_arm_on_anyio[trio]": "passed",
        "test_arm_factory_on_anyio[asyncio]": "passed",
        "test_arm_factory_on_anyio[trio]": "passed",
    }, out.stdout + out.stderr
    assert "PYTEST_ASYNCIO_IMPORTED False" in out.stdout
    assert "Traceback" not in out.stderr


def test_the_fixtures_work_under_pytest_asyncio_strict_and_anyio_side_by_side(tmp_path) -> None:
    out, outcomes = run_pytest(tmp_path, {"test_anyio.py": ANYIO_TESTS, "test_asyncio.py": ASYNCIO_TESTS})
    assert outcomes == {
        "test_arm_on_anyio[asyncio]": "passed",
        "test_arm_on_anyio[trio]": "passed",
        "test_arm_factory_on_anyio[asyncio]": "passed",
        "test_arm_factory_on_anyio[trio]": "passed",
        "test_arm_on_pytest_asyncio": "passed",
        "test_arm_factory_on_pytest_asyncio": "passed",
        "test_a_sync_test_gets_a_clear_error": "error",
    }, out.stdout + out.stderr
    assert "the arm fixture needs an async test marked @pytest.mark.anyio" in out.stdout
    assert "PytestDeprecationWarning" not in out.stdout + out.stderr


@pytest.mark.soak
def test_in_a_fresh_venv_without_pytest_asyncio(tmp_path) -> None:
    """The real thing: a venv where pytest-asyncio was never installed (15 s from cached wheels)."""
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    python = str(venv / "bin" / "python")
    pip = [python, "-m", "pip", "install", "-q"]
    subprocess.run([*pip, "pytest", "anyio", "trio"], check=True, timeout=900, capture_output=True)
    subprocess.run([*pip, "-e", str(ROOT)], check=True, timeout=900, capture_output=True)  # mujoco, numpy, ruckig
    probe = subprocess.run([python, "-c", "import pytest_asyncio"], capture_output=True, text=True, check=False)
    assert probe.returncode == 1 and "No module named 'pytest_asyncio'" in probe.stderr
    work = tmp_path / "project"
    work.mkdir()
    out, outcomes = run_pytest(work, {"test_unrelated.py": UNRELATED, "test_anyio.py": ANYIO_TESTS}, python=python)
    assert outcomes == {
        "test_an_unrelated_project": "passed",
        "test_arm_on_anyio[asyncio]": "passed",
        "test_arm_on_anyio[trio]": "passed",
        "test_arm_factory_on_anyio[asyncio]": "passed",
        "test_arm_factory_on_anyio[trio]": "passed",
    }, out.stdout + out.stderr
