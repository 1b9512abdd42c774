"""Pilot-flown modes: STABILIZE (angles + direct throttle) and ALT_HOLD (angles + climb rate)."""
from __future__ import annotations

from autopilot.copter.modes.base import FlightMode, Mode


class Stabilize(FlightMode):
    number = Mode.STABILIZE
    manual_throttle = True

    def update(self, dt: float) -> None:
        ap = self.ap
        roll, pitch = self.pilot_lean()
        self.t.angles(roll, pitch)
        self.t.yaw(None, self.pilot_yaw_rate())
        thr = ap.pilot.throttle
        hover = ap.hover_thrust
        # ArduPilot's throttle curve: mid-stick is the hover thrust
        thrust = thr / 0.5 * hover if thr < 0.5 else hover + (thr - 0.5) / 0.5 * (1.0 - hover)
        self.t.throttle(thrust)
        if ap.landed and thr <= 0.02:
            ap.ground_idle()
        else:
            ap.start_flying()


class AltHold(FlightMode):
    number = Mode.ALT_HOLD

    def enter(self) -> None:
        self._alt_target_d = self.ap.position_ned[2]

    def update(self, dt: float) -> None:
        ap = self.ap
        roll, pitch = self.pilot_lean()
        self.t.angles(roll, pitch)
        self.t.yaw(None, self.pilot_yaw_rate())
        self.t.limits(0.0, ap.param_m("PILOT_SPEED_UP"),
                      ap.param_m("PILOT_SPEED_DN") or ap.param_m("PILOT_SPEED_UP"), 0.0)
        climb = self.pilot_climb_rate()
        if ap.landed:
            self._alt_target_d = ap.position_ned[2]
            if climb < 0.0:
                ap.start_flying()
            else:
                ap.ground_idle()
                return
        self._alt_target_d += climb * dt
        self.t.altitude(self._alt_target_d, climb)
