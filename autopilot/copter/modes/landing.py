"""Landing, shared by LAND, RTL and AUTO's NAV_LAND: hold position (when there is one),
descend at the land rate, and disarm once the land detector has fired."""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from autopilot.layout import SP_LANDING, SP_SOFTEN

if TYPE_CHECKING:
    from autopilot.copter.modes.base import FlightMode


BOUNCE_CLIMB_M_S = 0.5          # climbing faster than this after a touchdown: airborne again


class Lander:
    def __init__(self, mode: "FlightMode", target_ne=None) -> None:
        self.mode = mode
        ap = mode.ap
        self.target_ne = (np.asarray(target_ne, float) if target_ne is not None
                          else mode.stopping_point()[0:2])
        self.yaw = ap.euler[2]
        self.done = False
        self.touched = False        # touched down (maybe): level on its feet until landed

    def update(self, dt: float) -> None:
        mode = self.mode
        ap = mode.ap
        if ap.landed:
            ap.ground_idle()
            return
        mode.nav_limits()
        rate = mode.land_rate()
        if ap.land_maybe:
            self.touched = True
        elif self.touched and ap.velocity_ned[2] < -BOUNCE_CLIMB_M_S:
            self.touched = False              # it left the ground again: fly the landing
        if self.touched:
            # on its feet: level, the horizontal integrators let go of the wind (PX4 on
            # ground contact; ArduPilot's soften_for_landing), so a vehicle that touched
            # down leaning into the wind settles instead of balancing on two feet
            self.target_ne = ap.position_ned[0:2]
            mode.t.angles(0.0, 0.0)
            ap.sp[SP_SOFTEN] = 1.0
        elif ap.position_ok:
            mode.t.horizontal_position(self.target_ne)
        else:
            mode.t.angles(0.0, 0.0)
        mode.t.climb_rate(rate)
        mode.t.yaw(self.yaw)
        ap.sp[SP_LANDING] = 1.0 if rate > 0.0 else 0.0     # throttle mix at its minimum

    def on_landed(self) -> None:
        self.done = True
        self.mode.ap.disarm("landed")
