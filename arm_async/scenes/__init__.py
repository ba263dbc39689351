"""MJCF scenes shipped with arm_async (package data of ``arm_async.scenes``), loaded through
``importlib.resources``.

Each scene is a folder holding ``scene.xml`` (sky, floor, light, props) which includes the robot
file, following MuJoCo Menagerie's layout. ``simple_arm`` is the lesson's arm and world.
"""

from __future__ import annotations

from importlib import resources

__all__ = ("DEFAULT", "available")

#: The scene ``open_arm`` loads when none is given.
DEFAULT = "simple_arm"


def available() -> tuple[str, ...]:
    """Names of the embedded scenes."""
    root = resources.files(__name__)
    return tuple(sorted(p.name for p in root.iterdir() if p.is_dir() and (p / "scene.xml").is_file()))
