"""Position-holding modes: LOITER (pilot moves the held point) and BRAKE (stop, then hold)."""
from __future__ import annotations

import math

import numpy as np

from autopilot.copter.modes.base import FlightMode, Mode

BRAKE_ACCEL_M_S2 = 8.0


class Loiter(FlightMode):
    number = Mode.LOITER
    requires_position = True

    def enter(self) -> None:
        self._target = self.stopping_point()
        self._yaw = self.ap.euler[2]

    def update(self, dt: float) -> None:
        ap = self.ap
        speed = ap.param_m("LOIT_SPEED")
        self.t.limits(speed, ap.param_m("PILOT_SPEED_UP"),
                      ap.param_m("PILOT_SPEED_DN") or ap.param_m("PILOT_SPEED_UP"), ap.param_m("WPNAV_ACCEL"))
        climb = self.pilot_climb_rate()
        if ap.landed:
            self._target = ap.position_ned
            if climb < 0.0:
                ap.start_flying()
            else:
                ap.ground_idle()
                return
        yaw = ap.euler[2]
        fwd, right = ap.pilot.pitch * -1.0, ap.pilot.roll
        vn = (fwd * math.cos(yaw) - right * math.sin(yaw)) * speed
        ve = (fwd * math.sin(yaw) + right * math.cos(yaw)) * speed
        self._target[0] += vn * dt
        self._target[1] += ve * dt
        self._target[2] += climb * dt
        self.t.position(self._target, (vn, ve, climb))
        rate = self.pilot_yaw_rate()
        if rate != 0.0:
            self._yaw = yaw
            self.t.yaw(None, rate)
        else:
            self.t.yaw(self._yaw)

    def on_ekf_reset(self, delta_ned: np.ndarray) -> None:
        self._target = self._target + delta_ned


class Brake(FlightMode):
    number = Mode.BRAKE
    requires_position = True

    def enter(self) -> None:
        self._hold: np.ndarray | None = None
        self._yaw = self.ap.euler[2]

    def allows_arming(self) -> bool:
        return False

    def update(self, dt: float) -> None:
        ap = self.ap
        if ap.landed:
            ap.ground_idle()
            return
        self.t.limits(ap.param_m("WPNAV_SPEED"), ap.param_m("WPNAV_SPEED_UP"),
                      ap.param_m("WPNAV_SPEED_DN"), BRAKE_ACCEL_M_S2)
        self.t.yaw(self._yaw)
        v = ap.velocity_ned
        if self._hold is None:
            if math.hypot(v[0], v[1]) > 0.2:
                self.t.horizontal_velocity((0.0, 0.0))
                self.t.climb_rate(0.0)
                return
            self._hold = ap.position_ned
        self.t.position(self._hold)

    def on_ekf_reset(self, delta_ned: np.ndarray) -> None:
        if self._hold is not None:
            self._hold = self._hold + delta_ned
