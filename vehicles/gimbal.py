"""A camera on a stabilised gimbal: the joints' slew-rate and mechanical limits, and the
camera's optics (for the ground footprint of a photo).

The gimbal is commanded body-relative joint angles (roll, pitch, yaw, the order of a
yaw-outer gimbal's axes) by its controller; each joint turns toward its command at most at
``rate_max_rad_s`` and stops at its mechanical range.  The camera looks along its body x
axis: its attitude is the vehicle's (truth) turned by the joints, so the photo shows where
the camera truly pointed, errors of the controller's attitude estimate included.
Pure geometry on NumPy; nothing here feeds back into the vehicle's motion.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vehicles.rotation import dcm_ned_from_frd

DEG = math.pi / 180.0


@dataclass(frozen=True)
class GimbalSpec:
    """Joint limits (rad) and the largest joint rate (rad/s) of a small brushless gimbal."""

    rate_max_rad_s: float = 90.0 * DEG
    roll_range_rad: tuple[float, float] = (-45.0 * DEG, 45.0 * DEG)
    pitch_range_rad: tuple[float, float] = (-120.0 * DEG, 45.0 * DEG)
    yaw_range_rad: tuple[float, float] = (-math.pi, math.pi)


@dataclass(frozen=True)
class CameraSpec:
    """Optics: a 1-inch 20 MP survey camera with an 8.8 mm lens, landscape, by default."""

    sensor_width_mm: float = 13.2
    sensor_height_mm: float = 8.8
    focal_length_mm: float = 8.8
    image_width_px: int = 5472
    image_height_px: int = 3648

    @property
    def hfov_rad(self) -> float:
        return 2.0 * math.atan(self.sensor_width_mm / (2.0 * self.focal_length_mm))

    @property
    def vfov_rad(self) -> float:
        return 2.0 * math.atan(self.sensor_height_mm / (2.0 * self.focal_length_mm))


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def joint_rotation(joints_rad) -> np.ndarray:
    """Camera -> body rotation of joint angles (roll, pitch, yaw): yaw, then pitch, then roll
    (3-2-1, as the controller's targets are computed)."""
    roll, pitch, yaw = joints_rad
    return _rz(yaw) @ _ry(pitch) @ _rx(roll)


@dataclass
class Gimbal:
    spec: GimbalSpec = field(default_factory=GimbalSpec)
    joints_rad: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def step(self, dt: float, target_rad) -> None:
        """Turn each joint toward its target at most ``rate_max_rad_s``, within its range."""
        s = self.spec
        step = s.rate_max_rad_s * dt
        joints = self.joints_rad
        for i, (lo, hi) in enumerate((s.roll_range_rad, s.pitch_range_rad, s.yaw_range_rad)):
            goal = min(max(float(target_rad[i]), lo), hi)
            now = float(joints[i])
            if goal != now:
                joints[i] = now + max(-step, min(step, goal - now))

    def camera_dcm(self, body_q) -> np.ndarray:
        """Camera -> NED rotation given the vehicle's attitude quaternion [w, x, y, z]."""
        return dcm_ned_from_frd(np.asarray(body_q, float)) @ joint_rotation(self.joints_rad)


def euler_of_dcm(r: np.ndarray) -> tuple[float, float, float]:
    """3-2-1 (roll, pitch, yaw) rad of a rotation matrix."""
    return (math.atan2(r[2, 1], r[2, 2]), -math.asin(max(-1.0, min(1.0, r[2, 0]))),
            math.atan2(r[1, 0], r[0, 0]))


def ground_footprint(camera_dcm: np.ndarray, position_ned, ground_down_m: float,
                     optics: CameraSpec) -> np.ndarray | None:
    """NE corners (4 x 2, m) where the image's corner rays meet flat ground at NED down
    ``ground_down_m``, or None when a ray misses it (the camera looks at the horizon)."""
    tx, ty = math.tan(optics.hfov_rad / 2.0), math.tan(optics.vfov_rad / 2.0)
    pos = np.asarray(position_ned, float)
    height = ground_down_m - pos[2]
    if height <= 0.0:
        return None
    corners = []
    # camera frame: x along the view, y right (image width), z down (image height)
    for sy, sz in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
        ray = camera_dcm @ np.array([1.0, sy * tx, sz * ty])
        if ray[2] <= 1e-6:
            return None
        t = height / ray[2]
        corners.append(pos[0:2] + ray[0:2] * t)
    return np.array(corners)
