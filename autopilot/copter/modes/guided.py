"""GUIDED: a ground station or script steers -- takeoff, go to a position, fly a
velocity, hold a heading or an attitude (ArduCopter's guided sub-modes)."""
from __future__ import annotations

from enum import Enum

import numpy as np

from autopilot.copter.fence import destination_within
from autopilot.copter.modes.base import FlightMode, Mode
from autopilot.copter.modes.liftoff import LiftoffRamp
from autopilot.copter.navigation import Leg
from autopilot.io import EventKind, Severity

VELOCITY_TIMEOUT_S = 3.0        # ArduCopter stops if velocity commands stop arriving
TAKEOFF_DONE_M = 0.3


class Sub(Enum):
    IDLE = "idle"
    TAKEOFF = "takeoff"
    POSITION = "position"
    TARGET = "target"
    VELOCITY = "velocity"
    ATTITUDE = "attitude"


class Guided(FlightMode):
    number = Mode.GUIDED
    requires_position = True

    def enter(self) -> None:
        self.sub = Sub.IDLE
        self.leg: Leg | None = None
        self._hold = self.stopping_point()
        self._yaw: float | None = self.ap.euler[2]
        self._yaw_rate = 0.0
        self._speed_xy: float | None = None
        self._vel = np.zeros(3)
        self._vel_time = 0.0
        self._att_q = np.array([1.0, 0.0, 0.0, 0.0])
        self._att_climb = 0.0
        self._takeoff_alt_d = 0.0
        self._ramp: LiftoffRamp | None = None

    # -- commands ------------------------------------------------------------
    def start_takeoff(self, alt_m: float) -> None:
        ap = self.ap
        self._takeoff_alt_d = ap.home_ned[2] - alt_m
        self.sub = Sub.TAKEOFF
        self._yaw = ap.euler[2]
        self._ramp = LiftoffRamp(ap) if ap.landed else None
        self._climb_from_here()
        ap.start_flying(ramp=self._ramp is not None)
        ap.text(f"Takeoff to {alt_m:.1f} m")

    def _climb_from_here(self) -> None:
        self._hold = self.ap.position_ned
        self.leg = self.make_leg(self._hold, np.array([self._hold[0], self._hold[1], self._takeoff_alt_d]))

    def _within_fence(self, pos_ned) -> bool:
        """ModeGuided::set_destination's fence check: a target outside an enabled fence is
        refused (ArduCopter logs DEST_OUTSIDE_FENCE and keeps the previous target)."""
        if destination_within(self.ap, self.ap.failsafe.regions, pos_ned):
            return True
        self.ap.emit(EventKind.TEXT, "Guided destination outside the fence: refused", Severity.DEBUG,
                     {"target_ned": [float(v) for v in pos_ned]})
        return False

    def goto(self, pos_ned, yaw_rad: float | None = None) -> bool:
        """Fly to a NED position (from the EKF origin) along a straight leg; False (and the
        previous target kept) when it lies outside an enabled fence."""
        if not self._within_fence(pos_ned):
            return False
        start = self.leg.target()[0] if self.leg is not None and self.sub in (Sub.POSITION, Sub.TAKEOFF) \
            else self.stopping_point()
        self.leg = self.make_leg(start, np.asarray(pos_ned, float), self._speed_xy)
        self.sub = Sub.POSITION
        self._yaw, self._yaw_rate = yaw_rad, 0.0     # None: face along the leg (WP_YAW_BEHAVIOR)
        return True

    def set_position_target(self, pos_ned, vel_ned=(0.0, 0.0, 0.0), yaw_rad: float | None = None) -> bool:
        """Hand a position (+ velocity feed-forward) straight to the position controller
        (SET_POSITION_TARGET_*): its speed and acceleration limits shape the approach.
        False (nothing changed) for a target outside an enabled fence."""
        if not self._within_fence(pos_ned):
            return False
        self._target = np.asarray(pos_ned, float)
        self._target_vel = np.asarray(vel_ned, float)
        self._target_time = self.ap.time_s
        self.sub = Sub.TARGET
        if yaw_rad is not None:
            self._yaw, self._yaw_rate = yaw_rad, 0.0
        elif self._yaw is None and self._yaw_rate == 0.0:
            self._yaw = self.ap.euler[2]
        return True

    def set_velocity(self, vel_ned, yaw_rad: float | None = None, yaw_rate: float | None = None) -> None:
        self._vel = np.asarray(vel_ned, float)
        self._vel_time = self.ap.time_s
        self.sub = Sub.VELOCITY
        if yaw_rate is not None:
            self._yaw, self._yaw_rate = None, yaw_rate
        elif yaw_rad is not None:
            self._yaw, self._yaw_rate = yaw_rad, 0.0
        elif self._yaw is None and self._yaw_rate == 0.0:
            self._yaw = self.ap.euler[2]

    def set_attitude(self, q, climb_rate_down_m_s: float) -> None:
        self._att_q = np.asarray(q, float)
        self._att_climb = climb_rate_down_m_s
        self._vel_time = self.ap.time_s
        self.sub = Sub.ATTITUDE

    def set_yaw(self, yaw_rad: float | None, rate_rad_s: float = 0.0) -> None:
        self._yaw = yaw_rad
        self._yaw_rate = rate_rad_s

    def change_speed(self, speed_type: float, speed_m_s: float) -> None:
        if speed_type in (0, 1) and speed_m_s > 0:
            self._speed_xy = speed_m_s
            if self.leg is not None:
                self.leg.speed_xy_m_s = speed_m_s

    # -- loop ------------------------------------------------------------------
    @property
    def takeoff_complete(self) -> bool:
        return self.sub != Sub.TAKEOFF

    def update(self, dt: float) -> None:
        ap = self.ap
        if ap.landed and self.sub != Sub.TAKEOFF:
            ap.ground_idle()
            self._hold = ap.position_ned
            return
        if self.sub == Sub.TAKEOFF and self._ramp is not None:
            if not self._ramp.update(dt):
                return
            self._ramp = None
            self._climb_from_here()          # the climb starts where the vehicle left the ground
        self.nav_limits(self._speed_xy)
        if self.sub in (Sub.TAKEOFF, Sub.POSITION) and self.leg is not None:
            face = self._yaw is None and self._yaw_rate == 0.0 and self.sub == Sub.POSITION
            self.fly_leg(self.leg, dt, face_along=face)
            if self.sub == Sub.TAKEOFF and self.leg.done and \
                    ap.position_ned[2] <= self._takeoff_alt_d + TAKEOFF_DONE_M:
                self.sub = Sub.POSITION
                ap.text("Takeoff complete")
        elif self.sub == Sub.TARGET:
            moved = self._target + self._target_vel * (ap.time_s - self._target_time)
            self.t.position(moved, self._target_vel)
        elif self.sub == Sub.VELOCITY:
            if ap.time_s - self._vel_time > VELOCITY_TIMEOUT_S:
                self._vel = np.zeros(3)
            self.t.horizontal_velocity(self._vel[0:2])
            self.t.climb_rate(self._vel[2])
        elif self.sub == Sub.ATTITUDE:
            self.t.quaternion(self._att_q)
            self.t.climb_rate(self._att_climb if ap.time_s - self._vel_time < VELOCITY_TIMEOUT_S else 0.0)
            return
        else:
            self.t.position(self._hold)
        if self._yaw is not None:
            self.t.yaw(self._yaw)
        elif self._yaw_rate != 0.0:
            self.t.yaw(None, self._yaw_rate)

    def on_ekf_reset(self, delta_ned: np.ndarray) -> None:
        super().on_ekf_reset(delta_ned)
        self._hold = self._hold + delta_ned          # holding still, not a commanded place

    def update_disarmed(self, dt: float) -> None:
        super().update_disarmed(dt)
        self._hold = self.ap.position_ned
        self.sub = Sub.IDLE
        self._yaw = self.ap.euler[2]
