"""AUTO's navigation commands about height and attitude (ArduCopter mode_auto.cpp):

* NAV_LOITER_TO_ALT: fly to the location, then climb or descend to the item's altitude;
  done once it is reached (within 5 cm, or crossed);
* NAV_ATTITUDE_TIME: hold param2 roll, param3 pitch, param4 yaw (deg) and x climb rate
  (m/s) for param1 seconds, the lean limited as ModeAuto::nav_attitude_time_run does.
"""
from __future__ import annotations

import math

import numpy as np

from autopilot.mission import commands as C
from autopilot.copter.modes.auto_nav import Waypoint
from autopilot.copter.modes.nav_base import Carry, Nav

ALT_REACHED_M = 0.05            # ModeAuto::loiter_to_alt_run
LEAN_MIN_DEG = 10.0             # nav_attitude_time_run: at least 10 deg of lean allowed


class LoiterToAlt(Waypoint):
    def start(self) -> None:
        super().start()
        self._error: float | None = None

    def update(self, dt: float) -> bool:
        super().update(dt)
        if not self.seg.done:
            return False
        error = float(self.ap.position_ned[2] - self.dest[2])
        crossed = self._error is not None and error * self._error < 0.0
        self._error = error
        return abs(error) < ALT_REACHED_M or crossed


class AttitudeTime(Nav):
    yaw_free = False

    def start(self) -> None:
        self.until_s = self.ap.time_s + max(0.0, self.item.param1)

    def update(self, dt: float) -> bool:
        ap, it, t = self.ap, self.item, self.mode.t
        limit = math.radians(max(LEAN_MIN_DEG, ap.params["ANGLE_MAX"] / 100.0))
        roll, pitch = math.radians(it.param2), math.radians(it.param3)
        norm = math.hypot(roll, pitch)
        if norm > limit:
            roll, pitch = roll * limit / norm, pitch * limit / norm
        climb = max(-ap.param_m("WPNAV_SPEED_UP"), min(ap.param_m("WPNAV_SPEED_DN"), -it.x))
        t.angles(roll, pitch)
        t.climb_rate(climb)
        t.yaw(math.radians(it.param4))
        return ap.time_s > self.until_s

    def carry(self) -> Carry:
        return Carry(np.asarray(self.ap.position_ned, float))


ALTITUDE_HANDLERS: dict[int, type[Nav]] = {C.NAV_LOITER_TO_ALT: LoiterToAlt, C.NAV_ATTITUDE_TIME: AttitudeTime}
