"""No OpenGL, or the wrong one: only the camera may fail, with one line naming the fix.

A backend fails at ``import mujoco`` (an invalid ``MUJOCO_GL``: RuntimeError; an EGL library
without a function the import looks up: AttributeError) or at the camera's first OpenGL context
(PyOpenGL 4 loads a missing or broken OSMesa as nothing: NullFunctionError; a backend whose import
failed: ImportError; a refused context: RuntimeError). Each case runs the installed ``arm-async``
in a subprocess whose environment makes the backend fail that way on any machine, with or
without OSMesa: fake libraries built here and found first through ``LD_LIBRARY_PATH`` (an empty
shared object, one whose ``OSMesaCreateContextExt`` returns NULL, files the loader refuses), or a
``PYOPENGL_PLATFORM`` that contradicts ``MUJOCO_GL``.
"""

from __future__ import annotations

import ctypes.util
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ARM_ASYNC = str(Path(sys.executable).with_name("arm-async"))  # this environment's, not another one's
HAS_OSMESA = ctypes.util.find_library("OSMesa") is not None
CC = shutil.which("cc") or shutil.which("gcc")
NO_CAMERA = "run with camera=False / --no-camera"
#: The names PyOpenGL's loader tries for a library X: libX.so, then libX.so.9 .. libX.so.0.
VERSIONS = ["", *(f".{k}" for k in range(10))]

#: A context the library refuses: what OSMesa does when it cannot make one.
REFUSING_OSMESA = """
void *OSMesaCreateContextExt(int format, int depth, int stencil, int accum, void *share) { return 0; }
void *OSMesaGetCurrentContext(void) { return 0; }
"""

#: (id, how the environment breaks the backend, MUJOCO_GL, the line's message, the fix it ends with)
CASES = [
    ("bogus", None, "bogus", "MUJOCO_GL=bogus is not a rendering backend MuJoCo knows", "set MUJOCO_GL=egl"),
    ("osmesa-unloadable", "junk OSMesa", "osmesa",
     "MUJOCO_GL=osmesa: OSMesa's library does not load (", "set MUJOCO_GL=egl"),
    ("osmesa-without-function", "empty OSMesa", "osmesa",
     "MUJOCO_GL=osmesa: this machine's OSMesa library has no OSMesaCreateContextExt", "set MUJOCO_GL=egl"),
    ("osmesa-context-refused", "refusing OSMesa", "osmesa",
     ("MUJOCO_GL=osmesa: MuJoCo could not make an OpenGL context with this backend (RuntimeError: Failed to "
      "create OSMesa GL context.)"), "set MUJOCO_GL=egl"),
    ("egl-without-function", "empty EGL", "egl",
     "MUJOCO_GL=egl: this machine's EGL library has no eglQueryString", "install Mesa's EGL (libEGL) or set MUJOCO_GL=osmesa"),
    ("osmesa-under-pyopengl-egl", "PYOPENGL_PLATFORM=egl", "osmesa",
     "MUJOCO_GL=osmesa cannot work with PYOPENGL_PLATFORM=egl", "unset PYOPENGL_PLATFORM"),
]
BAD_GL = [pytest.param(*case, id=case[0]) for case in CASES] + [
    # This machine's own case, where it has no OSMesa (the cases above need none and have it or not).
    pytest.param("osmesa-missing", None, "osmesa", "MUJOCO_GL=osmesa: OSMesa is not installed on this machine",
                 "set MUJOCO_GL=egl", marks=pytest.mark.skipif(HAS_OSMESA, reason="this machine has OSMesa")),
]


def _library(directory: Path, name: str, source: str | None) -> None:
    """``lib{name}.so`` and every versioned name in ``directory``: built from C ``source``, or
    junk the dynamic loader refuses (``source`` None)."""
    directory.mkdir()
    first = directory / f"lib{name}.so"
    if source is None:
        first.write_bytes(b"not a shared object\n")
    else:
        if CC is None:
            pytest.skip("needs a C compiler (cc) to build a fake library")
        (directory / "fake.c").write_text(source)
        subprocess.run([CC, "-shared", "-fPIC", "-o", str(first), str(directory / "fake.c")], check=True)
    for version in VERSIONS[1:]:
        shutil.copy(first, directory / f"lib{name}.so{version}")


@pytest.fixture(scope="module")
def fakes(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fake_gl")


def environment(breakage: str | None, gl: str, fakes: Path) -> dict[str, str]:
    # This process imported mujoco with EGL, which set PYOPENGL_PLATFORM: a new process starts clean.
    env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"} | {"MUJOCO_GL": gl}
    if breakage is None:
        return env
    if breakage.startswith("PYOPENGL_PLATFORM="):
        return env | {"PYOPENGL_PLATFORM": breakage.partition("=")[2]}
    kind, name = breakage.split()
    directory = fakes / breakage.replace(" ", "_")
    if not directory.exists():
        _library(directory, name, {"junk": None, "empty": "int fake;\n", "refusing": REFUSING_OSMESA}[kind])
    return env | {"LD_LIBRARY_PATH": os.pathsep.join(filter(None, [str(directory), env.get("LD_LIBRARY_PATH")]))}


def run(env: dict[str, str], *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([ARM_ASYNC, *args], env=env, capture_output=True, text=True, timeout=120, check=False)


@pytest.mark.parametrize("case,breakage,gl,message,fix", BAD_GL)
def test_everything_without_a_camera_works_with_a_bad_backend(case, breakage, gl, message, fix, fakes,
                                                               tmp_path) -> None:
    env = environment(breakage, gl, fakes)
    commands = [["move", "1", "1"]]
    if case == "bogus":  # the import itself failed: every kind of command
        commands += [["demo", "--no-camera", "--out", str(tmp_path)], ["--help"], ["params"]]
    for args in commands:
        out = run(env, *args)
        assert out.returncode == 0, (args, out.stderr)
        assert "Traceback" not in out.stderr and "Error" not in out.stderr, (args, out.stderr)
        if args[0] == "move":
            assert "status: SUCCEEDED" in out.stdout


@pytest.mark.parametrize("case,breakage,gl,message,fix", BAD_GL)
def test_the_camera_fails_with_one_line_naming_the_fix(case, breakage, gl, message, fix, fakes, tmp_path) -> None:
    out = run(environment(breakage, gl, fakes), "demo", "--out", str(tmp_path))
    assert out.returncode == 2, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr  # no "Exception ignored in: GLContext.__del__", no traceback
    assert lines[0].startswith("arm-async demo: error: " + message), lines[0]
    assert lines[0].endswith(f"{fix}, or {NO_CAMERA}"), lines[0]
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
