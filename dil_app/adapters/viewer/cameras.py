"""Cameras that follow the car: a registry of name -> pose function (pure numpy).

Each function takes the car's :class:`~dil_app.adapters.viewer.scene.CarPose`, the chase
heading (the car's yaw low-pass filtered by :class:`HeadingFilter`, so the view does not
jitter with every yaw oscillation) and the car geometry, and returns a :class:`CameraView`.
"free" leaves the browser's own orbit camera alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from dil_app.adapters.viewer.scene import CarGeometry, CarPose, rot_zyx


@dataclass(frozen=True)
class CameraView:
    """Where a camera stands and looks."""

    position: np.ndarray  # (3,) [m] world
    look_at: np.ndarray  # (3,) [m] world
    up: np.ndarray  # (3,) world
    fov: float  # [rad] vertical field of view


def chase(pose: CarPose, heading: float, geom: CarGeometry) -> CameraView:
    """Behind and above the car, looking a little ahead of it."""
    c, s = math.cos(heading), math.sin(heading)
    x, y = pose.body_position[0], pose.body_position[1]
    back, height, ahead = 6.0, 2.3, 4.0  # [m] framing, chosen by eye
    return CameraView(np.array([x - back * c, y - back * s, height]),
                      np.array([x + ahead * c, y + ahead * s, 0.4]),
                      np.array([0.0, 0.0, 1.0]), math.radians(55.0))


def cockpit(pose: CarPose, heading: float, geom: CarGeometry) -> CameraView:
    """The driver's eyes: moves with the body (roll, pitch, yaw)."""
    yaw, pitch, roll = _euler(pose.body_wxyz)
    R = rot_zyx(yaw, pitch, roll)
    eye_b = np.array([geom.rear_x + 0.92, geom.centre_y, -geom.z0 + 0.92])  # [m] helmet visor, estimated
    eye = pose.body_position + R @ eye_b
    look = eye + R @ np.array([10.0, 0.0, -0.9])
    return CameraView(eye, look, R @ np.array([0.0, 0.0, 1.0]), math.radians(80.0))


def overhead(pose: CarPose, heading: float, geom: CarGeometry) -> CameraView:
    """Straight down from 40 m, the car pointing up the screen."""
    x, y = pose.body_position[0], pose.body_position[1]
    c, s = math.cos(heading), math.sin(heading)
    return CameraView(np.array([x, y, 40.0]), np.array([x + 0.01 * c, y + 0.01 * s, 0.0]),
                      np.array([c, s, 0.0]), math.radians(50.0))


CAMERAS: dict[str, Callable[[CarPose, float, CarGeometry], CameraView] | None] = {
    "chase": chase,
    "cockpit": cockpit,
    "overhead": overhead,
    "free": None,
}


def _euler(wxyz: np.ndarray) -> tuple[float, float, float]:
    """(yaw, pitch, roll) of a ZYX quaternion."""
    w, x, y, z = (float(v) for v in wxyz)
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    return yaw, pitch, roll


class HeadingFilter:
    """First-order low pass of the yaw angle [rad] in simulation time (wraps at +-pi)."""

    def __init__(self, tau: float = 0.25) -> None:
        self.tau = float(tau)  # [s] time constant, chosen by eye
        self.value: float | None = None
        self._t: float | None = None

    def update(self, t: float, yaw: float) -> float:
        """Filter the yaw angle ``yaw`` [rad] at simulation time ``t`` [s]; return the filtered yaw [rad].

        Starts over at ``yaw`` on the first call, when time goes back or after a gap of more than 1 s.
        """
        if self.value is None or self._t is None or t < self._t or t - self._t > 1.0:
            self.value, self._t = yaw, t
            return yaw
        dt = t - self._t
        self._t = t
        err = (yaw - self.value + math.pi) % (2 * math.pi) - math.pi
        self.value += err * (1.0 - math.exp(-dt / self.tau))
        return self.value


__all__ = ["CAMERAS", "CameraView", "HeadingFilter", "chase", "cockpit", "overhead"]
