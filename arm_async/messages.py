"""Messages the arm publishes: joint states and camera frames."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ("Frame", "JointState")


@dataclass(frozen=True, slots=True)
class JointState:
    """Measured state of the joints at one instant (the lesson's ``sensor_msgs/JointState``).

    Attributes:
        stamp: Sim time [s].
        name: Joint names, e.g. ``("joint_1", "joint_2")``.
        position: Joint angles [rad].
        velocity: Joint velocities [rad/s].
        effort: Actuator torque at each joint [N·m].
    """

    stamp: float
    name: tuple[str, ...]
    position: tuple[float, ...]
    velocity: tuple[float, ...]
    effort: tuple[float, ...]


@dataclass(frozen=True, slots=True, eq=False)
class Frame:
    """One camera image (the lesson's ``sensor_msgs/Image`` on ``/rgb_camera/image_raw``).

    Attributes:
        stamp: Sim time the image shows [s].
        seq: Index of the camera period, ``stamp * rate`` rounded; gaps mean skipped periods.
        image: Read-only RGB8 array, shape (height, width, 3), dtype uint8.
    """

    stamp: float
    seq: int
    image: np.ndarray

    @property
    def height(self) -> int:
        """Image height [px]."""
        return int(self.image.shape[0])

    @property
    def width(self) -> int:
        """Image width [px]."""
        return int(self.image.shape[1])

    def is_uniform(self, tolerance: int = 0) -> bool:
        """The lesson's ``uniform_image``: whether every byte of the image equals its first byte,
        within ``tolerance`` (0..255). A uniform grey is uniform; a uniform red is not (its bytes
        differ), exactly as in the lesson."""
        data = self.image.reshape(-1)
        first = data[0]
        if tolerance <= 0:
            return bool((data == first).all())
        return bool((np.abs(data.astype(np.int16) - int(first)) <= tolerance).all())
