"""Pilot modes: MANUAL (sticks to the surfaces), STABILIZE and FBWA (sticks to bank and
pitch angles within ROLL_LIMIT_DEG / PTCH_LIM_*, throttle from the stick), FBWB and
CRUISE (bank from the stick, TECS holds the height the pitch stick moves and the
airspeed the throttle stick sets between AIRSPEED_MIN and MAX)."""
from __future__ import annotations

import math

from autopilot.plane.layout import PP_MANUAL, PP_YAW
from autopilot.plane.modes.base import FlightMode, Mode

FBWB_CLIMB_M_S = 2.0        # FBWB_CLIMB_RATE default, m/s at full stick


class Manual(FlightMode):
    number = Mode.MANUAL

    def update(self, dt: float) -> None:
        p = self.ap.pilot
        self.sp.angles(p.roll, p.pitch, p.throttle)
        self.sp.set(PP_YAW, p.yaw)
        self.sp.set(PP_MANUAL, 1.0)

    def update_disarmed(self, dt: float) -> None:
        self.update(dt)


class FlyByWireA(FlightMode):
    number = Mode.FBWA

    def update(self, dt: float) -> None:
        p = self.ap.pilot
        roll = p.roll * math.radians(self.params["ROLL_LIMIT_DEG"])
        lim = self.params["PTCH_LIM_MAX_DEG"] if p.pitch >= 0 else -self.params["PTCH_LIM_MIN_DEG"]
        self.sp.angles(roll, math.radians(p.pitch * lim), p.throttle)
        self.sp.set(PP_YAW, p.yaw)


class Stabilize(FlyByWireA):
    number = Mode.STABILIZE


class FlyByWireB(FlightMode):
    number = Mode.FBWB
    requires_position = True

    def enter(self) -> None:
        super().enter()
        self.height = self.ap.height_m

    def update(self, dt: float) -> None:
        p = self.ap.pilot
        self.height += p.pitch * FBWB_CLIMB_M_S * dt
        lo, hi = self.params["AIRSPEED_MIN"], self.params["AIRSPEED_MAX"]
        self.sp.angles(p.roll * math.radians(self.params["ROLL_LIMIT_DEG"]), 0.0, p.throttle)
        self.sp.tecs(self.height, lo + (hi - lo) * p.throttle)


class Cruise(FlyByWireB):
    number = Mode.CRUISE
