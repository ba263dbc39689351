"""The arm's camera: its settings and the offscreen renderer its render worker owns.

A renderer is created, used and closed on one thread only (an EGL context works only on the
thread that created it): the render worker's (``arm_async._core.render``). Rendering uses no reflections, haze or multisampling, and no shadows
unless ``CameraConfig.shadows``: the cheap settings on a CPU (llvmpipe) renderer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _mujoco
from ._mujoco import mujoco
from .errors import RenderError
from .scene import CAMERA, find_camera

__all__ = ("CameraConfig",)


@dataclass(frozen=True, slots=True)
class CameraConfig:
    """Camera settings; the defaults are the lesson's camera.

    Attributes:
        width: Image width [px], 16..4096.
        height: Image height [px], 16..4096.
        rate: Frames per sim second [Hz], (0, 1000].
        fov: Horizontal field of view [rad], (0, π).
        shadows: Render the sun's shadows, as Gazebo does. Off by default: the shadow pass makes a
            frame about 2.7x slower on a CPU (llvmpipe) renderer.
        name: The scene's camera to render (the lesson's ``rgb_camera`` by default).
        latency: Sim time from a frame's stamp to its delivery [s], in [0, 10]; None (the default)
            for one camera period: delivery at the next period's tick (period k's tick is
            ``round(k / (rate * timestep))``), when the renderer is handed that period's frame, so
            it always has the next frame to draw. Rendering happens off the control path meanwhile: in fast mode
            the arm waits for a frame only if it is not ready by then (so runs stay deterministic);
            in realtime mode a late frame is delivered late and counted, never by stalling control.
    """

    width: int = 640
    height: int = 480
    rate: float = 30.0
    fov: float = 1.4
    shadows: bool = False
    name: str = CAMERA
    latency: float | None = None

    @property
    def delay(self) -> float:
        """The latency in force [s]: ``latency``, or one camera period."""
        return 1.0 / self.rate if self.latency is None else float(self.latency)

    def __post_init__(self) -> None:
        for name in FIELDS:
            problem = field_problem(name, getattr(self, name))
            if problem is not None:
                raise ValueError(f"camera {name} {problem}")


#: The settings, in order (the keys of the launch config's ``[camera]`` table besides ``enabled``).
FIELDS = ("width", "height", "rate", "fov", "shadows", "name", "latency")


def field_problem(name: str, value: object) -> str | None:
    """What is wrong with ``value`` for the setting ``name`` ("must be ..., got ..."), or None.

    One rule for both callers: ``CameraConfig`` says "camera width must be ...", the launch config
    says "robot.toml: [camera] width must be ...".
    """
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if name in ("width", "height"):
        if not (number and isinstance(value, int) and 16 <= value <= 4096):
            return f"must be an int in [16, 4096] px, got {value!r}"
    elif name == "rate":
        if not (number and 0 < value <= 1000):  # type: ignore[operator]
            return f"must be a number in (0, 1000] Hz, got {value!r}"
    elif name == "fov":
        if not (number and 0 < value < math.pi):  # type: ignore[operator]
            return f"must be a number in (0, π) rad, got {value!r}"
    elif name == "shadows":
        if not isinstance(value, bool):
            return f"must be a bool, got {value!r}"
    elif name == "name":
        if not isinstance(value, str) or not value:
            return f"must be the name of one of the scene's cameras, got {value!r}"
    elif name == "latency":
        if value is not None and not (number and 0 <= value <= 10):  # type: ignore[operator]
            return f"must be a number in [0, 10] s (or absent: one camera period), got {value!r}"
    else:
        raise KeyError(name)
    return None


_OFF = ("mjRND_SHADOW", "mjRND_REFLECTION", "mjRND_HAZE", "mjRND_FOG")

#: Shadow map size [px] used with ``shadows=True`` when the scene has none (``shadowsize="0"``, as
#: the embedded scene, to keep the default fast). MuJoCo reads it when the GL context is made, so
#: setting it on the compiled model before the renderer starts is enough.
SHADOW_SIZE = 2048
#: Most geoms a frame draws (MuJoCo's own default for an offscreen renderer).
MAX_GEOM = 10_000


class Renderer:
    """Offscreen renderer of one camera of ``model`` (one thread only; safe to close twice).

    It adjusts ``model`` for the camera (offscreen buffer size, no multisampling, the vertical
    field of view that keeps ``config.fov`` horizontal): give it a model nobody steps with, as the
    render workers do (``arm_async._core.render``). It draws with MuJoCo's public rendering calls
    (``mjv_updateScene``, ``mjr_render``, ``mjr_readPixels``) in a GL context of its own, so a
    render worker can take the image as OpenGL reads it (rows bottom-up) and leave the flip to the
    stepping task's copy (``render_raw_into``).
    """

    def __init__(self, model: mujoco.MjModel, config: CameraConfig, scene: str = "<model>") -> None:
        self._gl: Any = None
        self._context: mujoco.MjrContext | None = None
        camera = find_camera(model, config.name, scene)  # SceneError naming the scene's cameras
        if _mujoco.GL_ERROR is not None:  # mujoco was imported without OpenGL: see arm_async._mujoco
            raise RenderError(_mujoco.GL_ERROR)
        self.model = model
        vis = model.vis.global_
        vis.offwidth = max(vis.offwidth, config.width)
        vis.offheight = max(vis.offheight, config.height)
        model.vis.quality.offsamples = 0
        if config.shadows and model.vis.quality.shadowsize <= 0:
            model.vis.quality.shadowsize = SHADOW_SIZE
        # Keep the horizontal field of view whatever the aspect ratio: fovy follows from it.
        fovy = 2 * math.atan(math.tan(config.fov / 2) * config.height / config.width)
        model.cam_fovy[camera] = math.degrees(fovy)
        self.shape = (config.height, config.width, 3)
        """The image's shape (height, width, 3) [px]."""
        self._rect = mujoco.MjrRect(0, 0, config.width, config.height)
        self._scene = mujoco.MjvScene(model, maxgeom=MAX_GEOM)
        self._option = mujoco.MjvOption()
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._camera.fixedcamid = camera
        flags = self._scene.flags
        for flag in _OFF:
            flags[getattr(mujoco.mjtRndFlag, flag)] = False
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = config.shadows
        self._raw = np.empty(self.shape, np.uint8)
        try:
            self._gl = _mujoco.new_context(config.width, config.height)
            self._gl.make_current()
            self._context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100.value)
            mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._context)
        except Exception as exc:  # EGL/OpenGL failures surface as many exception types
            self.close()
            raise RenderError(_mujoco.backend_error(exc)) from exc

    @property
    def scene(self) -> mujoco.MjvScene:
        """What the last frame drew (its geoms, its render flags)."""
        return self._scene

    def render(self, data: mujoco.MjData) -> np.ndarray:
        """A new read-only RGB8 image of the camera's view of ``data``, shape (height, width, 3),
        top row first."""
        self.render_raw_into(data, self._raw)
        image = np.flipud(self._raw).copy()  # one pass: OpenGL reads the rows bottom-up
        image.setflags(write=False)
        return image

    def render_raw_into(self, data: mujoco.MjData, out: np.ndarray) -> None:
        """Draw the camera's view of ``data`` into ``out`` (uint8, C-contiguous, shape (height,
        width, 3)) as OpenGL reads it: bottom row first (``np.flipud(out)`` is the image)."""
        if self._context is None:
            raise RenderError("the camera renderer is closed")
        if out.shape != self.shape or out.dtype != np.uint8 or not out.flags.c_contiguous:
            raise ValueError(f"out must be a C-contiguous uint8 array of shape {self.shape}, "
                             f"got {out.dtype} {out.shape}")
        self._gl.make_current()
        mujoco.mjv_updateScene(self.model, data, self._option, None, self._camera,
                               mujoco.mjtCatBit.mjCAT_ALL.value, self._scene)
        mujoco.mjr_render(self._rect, self._scene, self._context)
        mujoco.mjr_readPixels(out, None, self._rect, self._context)

    def close(self) -> None:
        """Release the GL context (idempotent)."""
        context, self._context = self._context, None
        gl, self._gl = self._gl, None
        if context is not None:
            gl.make_current()
            context.free()
        if gl is not None:
            gl.free()
