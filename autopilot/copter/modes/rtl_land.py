"""LAND and RTL (climb to RTL_ALT, return, loiter RTL_LOIT_TIME, descend and land)."""
from __future__ import annotations

import math

from enum import Enum

import numpy as np

from autopilot.copter.modes.base import FlightMode, Mode
from autopilot.copter.modes.landing import Lander
from autopilot.copter.navigation import Leg


class Land(FlightMode):
    number = Mode.LAND

    def allows_arming(self) -> bool:
        return False

    def enter(self) -> None:
        self.lander = Lander(self)

    def update(self, dt: float) -> None:
        self.lander.update(dt)

    def on_landed(self) -> None:
        self.lander.on_landed()


NO_HOME = "home not set"


class Stage(Enum):
    CLIMB = "climb"
    RETURN = "return"
    LOITER = "loiter"
    FINAL = "final"
    LAND = "land"


class RTL(FlightMode):
    number = Mode.RTL
    requires_position = True

    def refusal(self) -> str:
        why = super().refusal()
        return NO_HOME if not why and self.ap.home is None else why

    def refusal_text(self, reason: str) -> str:
        return "init failed" if reason == NO_HOME else reason    # ModeRTL::init without home

    def allows_arming(self) -> bool:
        return False

    def enter(self) -> None:
        ap = self.ap
        here = self.stopping_point()
        rtl_alt_d = ap.home_ned[2] - ap.param_m("RTL_ALT")
        self._alt_d = min(rtl_alt_d, here[2])       # never descend to return
        self.stage = Stage.CLIMB
        self.leg: Leg = self.make_leg(here, np.array([here[0], here[1], self._alt_d]))
        self._loiter_start = 0.0
        self.lander: Lander | None = None
        ap.text("RTL: returning home")

    def _speed(self) -> float:
        return self.ap.param_m("RTL_SPEED") or self.ap.param_m("WPNAV_SPEED")

    def update(self, dt: float) -> None:
        ap = self.ap
        if self.stage == Stage.LAND:
            self.lander.update(dt)
            return
        if ap.landed:
            ap.ground_idle()
            return
        self.nav_limits(self._speed())
        self.fly_leg(self.leg, dt, face_along=self.stage == Stage.RETURN)
        home = ap.home_ned
        if not self.leg.done:
            return
        if self.stage == Stage.CLIMB:
            start = self.leg.target()[0]
            self.leg = self.make_leg(start, np.array([home[0], home[1], self._alt_d]), self._speed())
            self.stage = Stage.RETURN
        elif self.stage == Stage.RETURN:
            # home is a stop, not a pass-through point: reached once the vehicle (not only
            # its target) is within WPNAV_RADIUS of it, as AC_WPNav's reached_wp_destination
            here = ap.position_ned
            if math.hypot(here[0] - home[0], here[1] - home[1]) > ap.param_m("WPNAV_RADIUS"):
                return
            self.stage = Stage.LOITER
            self._loiter_start = ap.time_s
        elif self.stage == Stage.LOITER:
            if ap.time_s - self._loiter_start >= self.params["RTL_LOIT_TIME"] / 1000.0:
                final = ap.param_m("RTL_ALT_FINAL")
                if final > 0.0:
                    self.leg = self.make_leg(self.leg.target()[0],
                                             np.array([home[0], home[1], home[2] - final]))
                    self.stage = Stage.FINAL
                else:
                    self.stage = Stage.LAND
                    self.lander = Lander(self, home[0:2])

    def on_landed(self) -> None:
        if self.lander is not None:
            self.lander.on_landed()
