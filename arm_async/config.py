"""The launch file as configuration: what ``robot_spawn.launch`` held, in TOML.

Tables: ``[arm]`` (scene, realtime, start), ``[camera]`` (enabled, width, height, rate, fov, shadows),
``[arm_mover]`` (the parameters, see ``arm_async.params.PARAMS``), ``[nodes]`` (look_away,
simple_mover), ``[look_away]`` (target, tolerance) and any number of ``[[keep_out]]`` (center,
half_size: Safety rule 8's keep-out boxes, world frame [m]). Every key is optional; an unknown
table or key, or a value of the wrong type, raises ``ConfigError`` naming the file and the key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from importlib import resources
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ._toml import read_toml
from .camera import FIELDS as CAMERA_FIELDS
from .camera import CameraConfig, field_problem
from .errors import ConfigError, ParameterError, SceneError
from .keep_out import KeepOut
from .params import Params, Value, specs_for

if TYPE_CHECKING:
    from .scene import Scene

__all__ = ("DEFAULT_CONFIG", "LaunchConfig", "read_toml")

#: The config shipped with the package: the lesson's final launch (both max angles 1.57).
DEFAULT_CONFIG = "robot_spawn.toml"

_KEYS: dict[str, tuple[str, ...]] = {
    "arm": ("scene", "joints", "realtime", "start"),
    "camera": ("enabled", *CAMERA_FIELDS),
    "arm_mover": (),  # the scene's parameters (arm_async.params.specs_for): checked against the scene
    "nodes": ("look_away", "simple_mover"),
    "look_away": ("target", "tolerance"),
    "keep_out": ("center", "half_size"),  # an array of tables: [[keep_out]]
}


@dataclass(frozen=True)
class LaunchConfig:
    """A parsed launch config (defaults: the lesson's arm, camera on, look_away on)."""

    scene: str = "simple_arm"
    joints: tuple[str, ...] | None = None
    realtime: bool = False
    start: tuple[float, ...] | None = None
    camera: CameraConfig | None = field(default_factory=CameraConfig)
    params: dict[str, Value] = field(default_factory=dict)
    look_away: bool = True
    simple_mover: bool = False
    look_away_target: tuple[float, ...] | None = None
    look_away_tolerance: int = 0
    keep_out: tuple[KeepOut, ...] = ()
    source: str = "<defaults>"

    def with_scene(self, scene: str) -> LaunchConfig:
        """This config on another scene (``--scene``): its ``[arm_mover]``, start and look_away
        target are checked again against that scene's arm."""
        joints = _arm_of(scene, self.joints, f"{self.source}: [arm] scene")
        _checked(self, joints, scene)
        return replace(self, scene=scene)

    def with_params(self, values: dict[str, Value]) -> LaunchConfig:
        """This config with ``values`` set over its ``[arm_mover]`` (``--param``), checked together
        against its scene's parameters: ``ParameterError`` (nothing set) when one is invalid."""
        checked = Params(self.params, specs_for(_arm_of(self.scene, self.joints, f"{self.source}: [arm] scene")))
        checked.update(values)
        return replace(self, params={k: checked[k] for k in {**self.params, **values}})

    @classmethod
    def default(cls) -> LaunchConfig:
        """The config shipped with arm_async (``robot_spawn.toml``)."""
        ref = resources.files(__package__) / DEFAULT_CONFIG
        with resources.as_file(ref) as path:
            return cls.load(path)

    @classmethod
    def load(cls, path: str | PathLike[str]) -> LaunchConfig:
        """Read and validate a config file."""
        name = str(path)
        data = read_toml(path)
        for table, value in data.items():
            if table not in _KEYS:
                raise ConfigError(f"{name}: unknown table [{table}]; valid tables: {', '.join(_KEYS)}")
            if table == "keep_out":
                continue  # [[keep_out]]: checked below
            if not isinstance(value, dict):
                raise ConfigError(f"{name}: [{table}] must be a table")
            for key in value:
                if table != "arm_mover" and key not in _KEYS[table]:
                    raise ConfigError(
                        f"{name}: unknown key {key!r} in [{table}]; valid keys: {', '.join(_KEYS[table])}"
                    )

        def get(table: str, key: str, default: object) -> Any:  # a TOML value, as tomllib types it
            return data.get(table, {}).get(key, default)

        def where(table: str, key: str) -> str:
            return f"{name}: [{table}] {key}"

        arm_scene = get("arm", "scene", "simple_arm")
        if not isinstance(arm_scene, str) or not arm_scene:
            raise ConfigError(f"{where('arm', 'scene')} must be a scene name or MJCF path, got {arm_scene!r}")
        if arm_scene.endswith((".xml", ".mjb")) and not Path(arm_scene).is_absolute():
            arm_scene = str(Path(name).parent / arm_scene)  # relative to the config file

        camera: CameraConfig | None = None
        if _bool(get("camera", "enabled", True), where("camera", "enabled")):
            _bool(get("camera", "shadows", False), where("camera", "shadows"))
            settings = {key: value for key, value in data.get("camera", {}).items() if key in CAMERA_FIELDS}
            for key, value in settings.items():
                problem = field_problem(key, value)
                if problem is not None:
                    raise ConfigError(f"{where('camera', key)} {problem}")
            camera = CameraConfig(**settings)

        joints = get("arm", "joints", None)
        if joints is not None and (
            not isinstance(joints, list) or not joints or not all(isinstance(j, str) and j for j in joints)
        ):
            raise ConfigError(f"{where('arm', 'joints')} must be a list of joint names, got {joints!r}")
        config = cls(
            scene=arm_scene,
            joints=None if joints is None else tuple(joints),
            realtime=_bool(get("arm", "realtime", False), where("arm", "realtime")),
            start=_angles(get("arm", "start", None), where("arm", "start")),
            camera=camera,
            params=dict(data.get("arm_mover", {})),
            look_away=_bool(get("nodes", "look_away", True), where("nodes", "look_away")),
            simple_mover=_bool(get("nodes", "simple_mover", False), where("nodes", "simple_mover")),
            look_away_target=_angles(get("look_away", "target", None), where("look_away", "target")),
            look_away_tolerance=_tolerance(get("look_away", "tolerance", 0), where("look_away", "tolerance")),
            keep_out=_boxes(data.get("keep_out", []), name),
            source=name,
        )
        arm = _arm_of(arm_scene, config.joints, where("arm", "scene"))
        return replace(config, params=_checked(config, arm, arm_scene))


def _boxes(value: object, name: str) -> tuple[KeepOut, ...]:
    """The ``[[keep_out]]`` tables: each ``center = [x, y, z]`` and ``half_size = [hx, hy, hz]`` [m]."""
    if not isinstance(value, list):
        raise ConfigError(f"{name}: keep_out must be an array of tables [[keep_out]] with center and half_size, "
                          f"got {value!r}")
    boxes = []
    for i, table in enumerate(value, 1):
        where = f"{name}: [[keep_out]] #{i}"
        if not isinstance(table, dict):
            raise ConfigError(f"{where} must be a table with center and half_size, got {table!r}")
        for key in table:
            if key not in _KEYS["keep_out"]:
                raise ConfigError(f"{where}: unknown key {key!r}; valid keys: center, half_size")
        missing = [key for key in _KEYS["keep_out"] if key not in table]
        if missing:
            raise ConfigError(f"{where} needs {' and '.join(missing)} (three numbers [m] each)")
        try:
            boxes.append(KeepOut(center=table["center"], half_size=table["half_size"]))
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None
    return tuple(boxes)


def _bool(value: object, where: str) -> bool:
    if not isinstance(value, bool):
        raise ConfigError(f"{where} must be true or false, got {value!r}")
    return value


def _angles(value: object, where: str) -> tuple[float, ...] | None:
    if value is None:
        return None
    if not (
        isinstance(value, list)
        and value
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
    ):
        raise ConfigError(f"{where} must be a list of finite joint angles [rad] like [1.57, 1.57], got {value!r}")
    return tuple(float(v) for v in value)


def _arm_of(scene: str, joints: tuple[str, ...] | None, where: str) -> Scene:
    from .scene import load_scene

    try:
        return load_scene(scene, joints)
    except SceneError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def _checked(config: LaunchConfig, arm: Scene, scene: str) -> dict[str, Value]:
    """The config's ``[arm_mover]`` values checked against ``arm``'s parameters; the start and the
    look_away target checked for its number of joints."""
    name = config.source
    try:
        params = Params(config.params, specs_for(arm))
    except ParameterError as exc:
        raise ConfigError(f"{name}: [arm_mover] {exc}") from None
    for key, value in (("[arm] start", config.start), ("[look_away] target", config.look_away_target)):
        if value is not None and len(value) != arm.dofs:
            raise ConfigError(
                f"{name}: {key} must have {arm.dofs} angles, one per joint of {scene!r} "
                f"({', '.join(arm.joints)}), got {len(value)}"
            )
    return {k: params[k] for k in config.params}


def _tolerance(value: object, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 255:
        raise ConfigError(f"{where} must be an integer in [0, 255], got {value!r}")
    return value
