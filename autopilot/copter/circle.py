"""Circling a point (NAV_LOITER_TURNS), as ArduPilot's AC_Circle: the target runs round the
circle at an angular rate that builds up with a bounded angular acceleration to the
smallest of CIRCLE_RATE, the speed limit over the radius and what the acceleration limit
allows as centripetal acceleration (sqrt(a / r)); the altitude is the centre's.
"""
from __future__ import annotations

import math

import numpy as np

CENTRIPETAL_ACCEL = 0.5        # fraction of the acceleration limit the turn may use
ANGULAR_ACCEL = 0.5            # fraction of it the spin-up uses


class CirclePath:
    """A circle of ``radius_m`` round ``center`` (NED m), counter-clockwise seen from above
    when ``ccw``, starting at ``angle0_rad`` (bearing of the target from the centre)."""

    def __init__(self, center, radius_m: float, ccw: bool, angle0_rad: float, speed_max_m_s: float,
                 accel_m_s2: float, rate_deg_s: float) -> None:
        self.center = np.asarray(center, float)
        self.radius_m = max(radius_m, 0.1)
        self.direction = -1.0 if ccw else 1.0
        self.angle_rad = angle0_rad
        self.angle_total_rad = 0.0
        r = self.radius_m
        self.rate_max_rad_s = min(math.radians(abs(rate_deg_s)) if rate_deg_s else math.inf,
                                  speed_max_m_s / r, math.sqrt(CENTRIPETAL_ACCEL * accel_m_s2 / r))
        self.angular_accel = ANGULAR_ACCEL * accel_m_s2 / r
        self.rate_rad_s = 0.0
        self._spinning_up = True
        self.pace = 1.0
        self.end_speed_m_s = 0.0

    @property
    def v_m_s(self) -> float:
        return self.rate_rad_s * self.radius_m

    done = False                 # a circle never ends by itself: its command counts the turns

    @property
    def turns(self) -> float:
        return self.angle_total_rad / (2.0 * math.pi)

    def step(self, dt: float) -> None:
        w = min(self.rate_max_rad_s, self.rate_rad_s + self.angular_accel * dt)
        self._spinning_up = w < self.rate_max_rad_s
        self.angle_rad += self.direction * 0.5 * (self.rate_rad_s + w) * dt
        self.angle_total_rad += 0.5 * (self.rate_rad_s + w) * dt
        self.rate_rad_s = w

    def radial(self) -> np.ndarray:
        return np.array([math.cos(self.angle_rad), math.sin(self.angle_rad), 0.0])

    def tangent(self) -> np.ndarray:
        """Unit direction of travel."""
        return self.direction * np.array([-math.sin(self.angle_rad), math.cos(self.angle_rad), 0.0])

    def target(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        radial, tangent = self.radial(), self.tangent()
        w, r = self.rate_rad_s, self.radius_m
        acc = -radial * w * w * r + (tangent * self.angular_accel * r if self._spinning_up else 0.0)
        return self.center + radial * r, tangent * w * r, acc

    def target_ne(self) -> tuple[float, float, float, float]:
        c, s = math.cos(self.angle_rad), math.sin(self.angle_rad)
        v = self.direction * self.rate_rad_s * self.radius_m
        return (float(self.center[0] + self.radius_m * c), float(self.center[1] + self.radius_m * s),
                float(-v * s), float(v * c))

    def heads_for(self, point) -> bool:
        """Whether the direction of travel points at ``point`` (NE): the tangent exit."""
        pos, _, _ = self.target()
        to = np.asarray(point, float)[0:2] - pos[0:2]
        dist = float(np.hypot(*to))
        if dist < 1e-6:
            return True
        t = self.tangent()[0:2]
        cross = t[0] * to[1] - t[1] * to[0]
        # the point lies on the outer side of the turn once the tangent has swept past it
        return float(np.dot(t, to)) > 0.0 and self.direction * cross <= 0.0
