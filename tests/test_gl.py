"""No OpenGL, or the wrong one: only the camera may fail, with one line naming the fix.

``import mujoco`` itself raises for an invalid ``MUJOCO_GL`` (RuntimeError) or a backend whose
library is missing (``osmesa`` without OSMesa: AttributeError from PyOpenGL). Each case runs the
installed ``arm-async`` in a subprocess with that ``MUJOCO_GL``.
"""

from __future__ import annotations

import ctypes.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

ARM_ASYNC = str(Path(sys.executable).with_name("arm-async"))  # this environment's, not another one's
HAS_OSMESA = ctypes.util.find_library("OSMesa") is not None

BAD_GL = [
    pytest.param("bogus", "MUJOCO_GL=bogus is not a rendering backend MuJoCo knows", id="bogus"),
    pytest.param("osmesa", "MUJOCO_GL=osmesa: OSMesa is not installed on this machine", id="osmesa-missing",
                 marks=pytest.mark.skipif(HAS_OSMESA, reason="this machine has OSMesa")),
]


def run(gl: str, *args: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"} | {"MUJOCO_GL": gl}
    return subprocess.run([ARM_ASYNC, *args], env=env, capture_output=True, text=True, timeout=120, check=False)


@pytest.mark.parametrize("gl,message", BAD_GL)
def test_everything_without_a_camera_works_with_a_bad_backend(gl, message, tmp_path) -> None:
    for args in (["--help"], ["move", "1", "1"], ["demo", "--no-camera", "--out", str(tmp_path)], ["params"]):
        out = run(gl, *args)
        assert out.returncode == 0, (args, out.stderr)
        assert "Traceback" not in out.stderr and "Error" not in out.stderr, (args, out.stderr)
    assert "status: SUCCEEDED" in run(gl, "move", "1", "1").stdout


@pytest.mark.parametrize("gl,message", BAD_GL)
def test_the_camera_fails_with_one_line_naming_the_fix(gl, message, tmp_path) -> None:
    out = run(gl, "demo", "--out", str(tmp_path))
    assert out.returncode == 2, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert lines[0].startswith("arm-async demo: error: ") and message in lines[0]
    assert lines[0].endswith("set MUJOCO_GL=egl, or run with camera=False / --no-camera")
    assert not (tmp_path / "before.png").exists()


def test_the_fallback_restores_the_users_variable_and_keeps_the_reason() -> None:
    code = (
        "import os, sys; from arm_async import _mujoco, open_arm, RenderError; import anyio\n"
        "print(os.environ['MUJOCO_GL'], 'PYOPENGL_PLATFORM' in os.environ, _mujoco.GL_ERROR is not None)\n"
        "async def main():\n"
        "    async with open_arm(camera=False) as arm:\n"
        "        print((await arm.safe_move(0.3, 0.3)).status.name)\n"
        "    try:\n"
        "        async with open_arm(camera=True):\n"
        "            pass\n"
        "    except RenderError as exc:\n"
        "        print('RenderError', str(exc) == _mujoco.GL_ERROR)\n"
        "anyio.run(main)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"} | {"MUJOCO_GL": "bogus"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["bogus", "False", "True", "SUCCEEDED", "RenderError", "True"]


def test_help_and_version_import_no_mujoco() -> None:
    code = (
        "import os, sys; from arm_async.cli import main\n"
        "for argv in (['--help'], ['demo', '--help'], ['--version']):\n"
        "    try:\n"
        "        main(argv)\n"
        "    except SystemExit:\n"
        "        pass\n"
        "print('IMPORTED', 'mujoco' in sys.modules, 'anyio' in sys.modules, 'MUJOCO_GL' in os.environ)\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "IMPORTED False False False"
