"""Importing MuJoCo so that a bad or missing OpenGL backend breaks only the camera.

``import mujoco`` loads the OpenGL backend named by ``MUJOCO_GL`` and raises when it cannot:
``MUJOCO_GL=bogus`` raises RuntimeError, ``MUJOCO_GL=osmesa`` on a machine without OSMesa raises
AttributeError from PyOpenGL. The physics needs no OpenGL, so every arm_async module imports
mujoco from here (``from ._mujoco import mujoco``):

* when ``MUJOCO_GL`` is unset it becomes ``egl`` first (headless rendering; Mesa's llvmpipe is
  enough), as arm_async always did before it imports mujoco;
* when the import fails because of the backend, the half-imported modules are dropped, mujoco is
  imported again with ``MUJOCO_GL=disable`` (the user's variable is restored afterwards), and
  ``GL_ERROR`` keeps a one-line message naming the fix. The camera raises it as ``RenderError``;
  everything that needs no camera works.

An import that fails for another reason (mujoco not installed, a broken install) still raises.
"""

from __future__ import annotations

import os
import sys
from types import ModuleType
from typing import TYPE_CHECKING

__all__ = ("GL_ERROR", "mujoco")

_ENV = ("MUJOCO_GL", "PYOPENGL_PLATFORM")  # mujoco's GL backends set PYOPENGL_PLATFORM on import
_NO_CAMERA = "run with camera=False / --no-camera"
#: The system library each Linux backend loads, and its human name.
_LIBRARIES = {"osmesa": ("OSMesa", "OSMesa"), "egl": ("EGL", "EGL"), "glx": ("GL", "OpenGL (libGL)")}


def _forget(before: set[str]) -> None:
    """Drop the mujoco and PyOpenGL modules a failed import left half-initialised."""
    for name in set(sys.modules) - before:
        if name == "mujoco" or name.startswith(("mujoco.", "OpenGL")):
            del sys.modules[name]


def _restore(saved: dict[str, str | None]) -> None:
    for name, value in saved.items():
        if value is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = value


def _message(value: str, exc: BaseException) -> str:
    """One line: what is wrong with ``MUJOCO_GL=value`` and how to fix it."""
    backend = value.strip().lower()
    if isinstance(exc, RuntimeError) and "invalid value" in str(exc):
        return (f"MUJOCO_GL={value} is not a rendering backend MuJoCo knows (on Linux: egl, osmesa, glfw, glx); "
                f"set MUJOCO_GL=egl, or {_NO_CAMERA}")
    fix = "install Mesa's EGL (libEGL) or set MUJOCO_GL=osmesa" if backend == "egl" else "set MUJOCO_GL=egl"
    if backend in _LIBRARIES:
        import ctypes.util

        library, name = _LIBRARIES[backend]
        if ctypes.util.find_library(library) is None:
            return f"MUJOCO_GL={value}: {name} is not installed on this machine; {fix}, or {_NO_CAMERA}"
    reason = (str(exc).strip().splitlines() or [""])[0]
    return (f"MUJOCO_GL={value}: MuJoCo could not load this OpenGL backend ({type(exc).__name__}: {reason}); "
            f"{fix}, or {_NO_CAMERA}")


def _import() -> tuple[ModuleType, str | None]:
    """mujoco, and the one-line GL error when it had to be imported without OpenGL."""
    if "mujoco" in sys.modules:  # imported before arm_async: whatever backend it chose stays
        return sys.modules["mujoco"], None
    os.environ.setdefault("MUJOCO_GL", "egl")
    saved = {name: os.environ.get(name) for name in _ENV}
    before = set(sys.modules)
    try:
        import mujoco

        return mujoco, None
    except Exception as exc:  # the GL backends fail with RuntimeError, ImportError, AttributeError, OSError
        if isinstance(exc, ModuleNotFoundError) and exc.name == "mujoco":
            raise
        error = exc
    _forget(before)
    _restore(saved)
    os.environ["MUJOCO_GL"] = "disable"
    try:
        import mujoco
    except Exception:  # noqa: BLE001 - any failure here means the first error was not the backend's
        _forget(before)
        raise error from None  # not the backend's fault: the first error is the one to see
    finally:
        _restore(saved)
    return mujoco, _message(saved["MUJOCO_GL"] or "", error)


if TYPE_CHECKING:
    import mujoco

    #: Why rendering is unavailable (one line naming the fix), or None when OpenGL loaded.
    GL_ERROR: str | None
else:
    mujoco, GL_ERROR = _import()
