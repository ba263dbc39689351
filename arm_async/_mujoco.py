"""Importing MuJoCo so that a bad or missing OpenGL backend breaks only the camera.

An OpenGL backend fails in one of two places. ``import mujoco`` loads the backend named by
``MUJOCO_GL`` and raises for some failures (``MUJOCO_GL=bogus``: RuntimeError; an EGL library
without a function the import looks up: AttributeError). Other failures wait for the camera's
first OpenGL context (``new_context``): with PyOpenGL 4, OSMesa missing or lacking
``OSMesaCreateContextExt`` raises NullFunctionError there, a backend whose import failed raises
ImportError, a refused context RuntimeError. The physics needs no OpenGL, so every arm_async
module imports mujoco from here (``from ._mujoco import mujoco``):

* when ``MUJOCO_GL`` is unset it becomes ``egl`` first (headless rendering; Mesa's llvmpipe is
  enough), as arm_async always did before it imports mujoco;
* when the import fails because of the backend, the half-imported modules are dropped, mujoco is
  imported again with ``MUJOCO_GL=disable`` (the user's variable is restored afterwards), and
  ``GL_ERROR`` keeps a one-line message naming the fix. The camera raises it as ``RenderError``;
  everything that needs no camera works;
* when the first context fails, ``backend_error`` gives the same kind of line, and
  ``new_context`` keeps MuJoCo's half-made context from printing ``Exception ignored in:
  GLContext.__del__`` when it is collected: the user sees that one line and nothing else.

An import that fails for another reason (mujoco not installed, a broken install) still raises.
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
from types import ModuleType
from typing import TYPE_CHECKING, Any

__all__ = ("GL_ERROR", "backend_error", "mujoco", "new_context")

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


def _load_problem(library: str) -> str | None:
    """Why the system library ``library`` does not load (the loader's own words), or None when it does.

    On Linux this tries what PyOpenGL tries (``libX.so``, then ``libX.so.9`` .. ``libX.so.0``, each
    through the dynamic loader, so ``LD_LIBRARY_PATH`` counts); elsewhere ``find_library``.
    """
    import ctypes
    import ctypes.util

    if not sys.platform.startswith("linux"):
        return None if ctypes.util.find_library(library) else _NOT_INSTALLED
    problems = []
    for name in [f"lib{library}.so"] + [f"lib{library}.so.{k}" for k in range(9, -1, -1)]:
        try:
            ctypes.CDLL(name)
        except OSError as exc:
            problems.append(str(exc))
        else:
            return None
    found = [p for p in problems if "No such file" not in p]
    return found[0] if found else _NOT_INSTALLED


_NOT_INSTALLED = "not installed"


def _missing_function(exc: BaseException) -> str | None:
    """The function ``exc`` says the backend's library lacks, or None."""
    if type(exc).__name__ == "NullFunctionError":  # a context's first call
        match = re.search(r"undefined function (\w+)", str(exc))
    elif isinstance(exc, AttributeError):  # ctypes, when the backend's import looks a function up
        match = re.search(r"undefined symbol: (\w+)", str(exc))
    else:
        return None
    return match.group(1) if match else None


def _message(value: str, exc: BaseException, when: str = "load") -> str:
    """One line: what is wrong with ``MUJOCO_GL=value`` and how to fix it.

    ``exc`` is what failed: importing the backend (``when="load"``) or making its first OpenGL
    context (``when="start"``). However it failed (a library missing or not loading, a function
    missing from it, a context refused), the line names the backend, what is wrong, and the fix.
    """
    backend = value.strip().lower()
    if isinstance(exc, RuntimeError) and "invalid value" in str(exc):
        return (f"MUJOCO_GL={value} is not a rendering backend MuJoCo knows (on Linux: egl, osmesa, glfw, glx); "
                f"set MUJOCO_GL=egl, or {_NO_CAMERA}")
    platform = os.environ.get("PYOPENGL_PLATFORM", "")
    if backend in ("egl", "osmesa") and platform and platform.strip().lower() != backend:
        return (f"MUJOCO_GL={value} cannot work with PYOPENGL_PLATFORM={platform} (MuJoCo sets it to {backend} "
                f"itself); unset PYOPENGL_PLATFORM, or {_NO_CAMERA}")
    fix = "install Mesa's EGL (libEGL) or set MUJOCO_GL=osmesa" if backend == "egl" else "set MUJOCO_GL=egl"
    if backend in _LIBRARIES:
        library, name = _LIBRARIES[backend]
        problem = _load_problem(library)
        if problem == _NOT_INSTALLED:
            return f"MUJOCO_GL={value}: {name} is not installed on this machine; {fix}, or {_NO_CAMERA}"
        if problem is not None:
            return (f"MUJOCO_GL={value}: {name}'s library does not load ({problem}); reinstall it or {fix}, "
                    f"or {_NO_CAMERA}")
        function = _missing_function(exc)
        if function is not None:
            return (f"MUJOCO_GL={value}: this machine's {name} library has no {function} (it is not a "
                    f"complete {name}); {fix}, or {_NO_CAMERA}")
    reason = (str(exc).strip().splitlines() or [""])[0]
    what = "load this OpenGL backend" if when == "load" else "make an OpenGL context with this backend"
    return f"MUJOCO_GL={value}: MuJoCo could not {what} ({type(exc).__name__}: {reason}); {fix}, or {_NO_CAMERA}"


def backend_error(exc: BaseException) -> str:
    """The one line naming the fix for ``exc``, raised while making the camera's OpenGL context."""
    return _message(os.environ.get("MUJOCO_GL", ""), exc, "start")


def new_context(width: int, height: int) -> Any:
    """A new ``mujoco.GLContext(width, height)``; a failure raises without MuJoCo's own noise.

    MuJoCo's contexts free themselves in ``__del__``, which reads ``self._context``: a context
    whose ``__init__`` failed before setting it prints ``Exception ignored in: GLContext.__del__``
    (an AttributeError) whenever it is collected. Giving it ``_context = None`` first lets it go
    quietly; the failure itself still raises.
    """
    cls = getattr(mujoco, "GLContext", None)
    if cls is None:  # a MUJOCO_GL that renders without OpenGL
        raise RuntimeError(f"MUJOCO_GL={os.environ.get('MUJOCO_GL', '')} gives no OpenGL context")
    gl = cls.__new__(cls)
    with contextlib.suppress(AttributeError, TypeError):  # a context class without that attribute
        gl._context = None
    gl.__init__(width, height)
    return gl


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
