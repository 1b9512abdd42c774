"""AUTO: fly the stored mission (see :mod:`autopilot.mission` for the execution rules)."""
from __future__ import annotations

import math

import numpy as np

from autopilot.io import EventKind, Severity
from autopilot.location import Location
from autopilot.mission import (NAV_LAND, NAV_LOITER_TIME, NAV_LOITER_UNLIM, NAV_RETURN_TO_LAUNCH,
                               NAV_TAKEOFF, NAV_WAYPOINT, RELATIVE_FRAMES, MissionItem)
from autopilot.copter.modes.base import FlightMode, Mode
from autopilot.copter.modes.landing import Lander
from autopilot.copter.modes.rtl_land import RTL
from autopilot.copter.navigation import Leg, corner

TAKEOFF_DONE_M = 0.5


class Auto(FlightMode):
    number = Mode.AUTO
    requires_position = True

    def refusal(self) -> str:
        if not self.ap.mission.nav_items():
            return "mission has no navigation commands"
        return super().refusal()

    def allows_arming(self) -> bool:
        return int(self.params["AUTO_OPTIONS"]) & 1 == 1

    def enter(self) -> None:
        self.cmd: MissionItem | None = None
        self.leg: Leg | None = None
        self.arc = None
        self.lander: Lander | None = None
        self.rtl: RTL | None = None
        self._hold_until: float | None = None
        self._hold_pos: np.ndarray | None = None
        self._speed_xy: float | None = None
        self._done = False
        runner = self.ap.runner
        if runner.finished or runner.nav_seq == 0:
            runner.reset(runner.next_seq if not runner.finished else 1)
        else:
            runner.reset(runner.nav_seq)
        if self.ap.armed:
            self._next()

    # -- mission stepping ------------------------------------------------------
    def _next(self) -> None:
        ap = self.ap
        item = ap.runner.next_nav()
        if item is None:
            self.cmd = None
            self._done = True
            self._hold_pos = self.leg.target()[0] if self.leg is not None else self.stopping_point()
            ap.emit(EventKind.MISSION_DONE, "Mission complete", Severity.INFO)
            return
        self.cmd = item
        self._hold_until = None
        ap.emit(EventKind.MISSION_CURRENT, f"Mission: {item.seq} {item.name}", Severity.INFO,
                {"seq": item.seq})
        start = self.leg.target()[0] if self.leg is not None else self.stopping_point()
        start_speed = self.leg.v_m_s if self.leg is not None and self.leg.end_speed_m_s > 0 else 0.0
        if item.command == NAV_TAKEOFF:
            here = ap.position_ned
            alt_d = ap.home_ned[2] - item.z if item.frame in RELATIVE_FRAMES else \
                -(item.z - ap.origin.alt_m)
            self.leg = self.make_leg(here, np.array([here[0], here[1], min(alt_d, here[2])]))
            ap.start_flying()
        elif item.command in (NAV_WAYPOINT, NAV_LOITER_TIME, NAV_LOITER_UNLIM, NAV_LAND):
            dest = self._destination(item, start)
            self.arc = None
            nxt = ap.runner.peek_next_nav()
            rounded = None
            if item.command == NAV_WAYPOINT and item.param1 == 0 and nxt is not None \
                    and nxt.command == NAV_WAYPOINT:
                rounded = corner(start, dest, self._destination(nxt, dest), self._speed(),
                                 ap.param_m("WPNAV_ACCEL"), self._radius(item))
            if rounded is not None:
                leg_end, self.arc = rounded
                self.leg = self.make_leg(start, leg_end, self._speed(), self.arc.speed_m_s, start_speed)
            else:
                self.leg = self.make_leg(start, dest, self._speed(), 0.0, start_speed)
        elif item.command == NAV_RETURN_TO_LAUNCH:
            self.rtl = RTL(ap)
            self.rtl.enter()
        if item.command == NAV_LAND and not item.has_position:
            self.leg = None
            self.lander = Lander(self)

    def _destination(self, item: MissionItem, current: np.ndarray) -> np.ndarray:
        ap = self.ap
        if item.has_position:
            loc = Location(item.x, item.y, item.z)
            dest = ap.ned_of(loc, relative_alt=item.frame in RELATIVE_FRAMES)
        else:
            dest = current.copy()
            dest[2] = ap.home_ned[2] - item.z if item.frame in RELATIVE_FRAMES else dest[2]
        if item.command == NAV_LAND:
            dest[2] = current[2]
        return dest

    def _speed(self) -> float:
        return self._speed_xy or self.ap.param_m("WPNAV_SPEED")

    def _radius(self, item: MissionItem) -> float:
        return item.param2 if item.command == NAV_WAYPOINT and item.param2 > 0 else self.ap.param_m("WPNAV_RADIUS")

    def _complete(self) -> None:
        ap = self.ap
        ap.emit(EventKind.ITEM_REACHED, f"Reached command #{self.cmd.seq}", Severity.INFO,
                {"seq": self.cmd.seq})
        self._next()

    def change_speed(self, speed_type: float, speed_m_s: float) -> None:
        if speed_type in (0, 1) and speed_m_s > 0:
            self._speed_xy = speed_m_s
            if self.leg is not None:
                self.leg.speed_xy_m_s = speed_m_s

    # -- loop --------------------------------------------------------------------
    def update(self, dt: float) -> None:
        ap = self.ap
        if self.cmd is None and not self._done:
            self._next()
        if self._done:
            if ap.landed:
                ap.ground_idle()
                return
            self.nav_limits()
            self.t.position(self._hold_pos)
            return
        ap.runner.run_do_commands()
        cmd = self.cmd.command
        if cmd == NAV_RETURN_TO_LAUNCH:
            self.rtl.update(dt)
            return
        if self.lander is not None:
            self.lander.update(dt)
            return
        if ap.landed and cmd != NAV_TAKEOFF:
            ap.ground_idle()
            return
        self.nav_limits(self._speed())
        if self.arc is not None and self.leg.done:
            # the rounded corner: fly the arc, then the waypoint is passed
            self.arc.step(dt * self.track_scaler(self.arc, dt))
            pos, vel, acc = self.arc.target()
            self.t.position(pos, vel, acc)
            if self.params["WP_YAW_BEHAVIOR"] == 1:
                self.t.yaw(math.atan2(vel[1], vel[0]))
            if self.arc.done:
                self.leg = self.arc
                self.arc = None
                self._complete()
            return
        self.fly_leg(self.leg, dt, face_along=cmd != NAV_TAKEOFF)
        if self.arc is not None:
            return
        if cmd == NAV_TAKEOFF:
            if self.leg.done and ap.position_ned[2] <= self.leg.dest[2] + TAKEOFF_DONE_M:
                self._complete()
            return
        if not self.leg.done:
            return
        dist = float(np.linalg.norm(ap.position_ned - self.leg.dest))
        if cmd == NAV_LAND:
            self.lander = Lander(self, self.leg.dest[0:2])
            return
        if cmd == NAV_LOITER_UNLIM:
            return
        if cmd == NAV_WAYPOINT and dist > self._radius(self.cmd):
            return
        hold = self.cmd.param1 if cmd in (NAV_WAYPOINT, NAV_LOITER_TIME) else 0.0
        if self._hold_until is None:
            self._hold_until = ap.time_s + hold
        if ap.time_s >= self._hold_until:
            self._complete()

    def on_landed(self) -> None:
        if self.rtl is not None and self.cmd is not None and self.cmd.command == NAV_RETURN_TO_LAUNCH:
            self.rtl.on_landed()
        elif self.lander is not None:
            self.lander.on_landed()
        else:
            return
        if self.cmd is not None:
            self._complete()
