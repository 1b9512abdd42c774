"""Navigating modes: LOITER, CIRCLE, GUIDED ("fly to here": a loiter at the target),
RTL (climb to RTL_ALTITUDE, fly home, loiter; RTL_AUTOLAND lands by DO_LAND_START),
TAKEOFF (TKOFF_ALT, then a loiter TKOFF_DIST ahead) and AUTO (the mission)."""
from __future__ import annotations

import math

import numpy as np

from autopilot.io import EventKind, Result, Severity
from autopilot.location import Location
from autopilot.mission import (DO_LAND_START, NAV_LAND, NAV_LOITER_TIME, NAV_LOITER_TURNS,
                               NAV_LOITER_UNLIM, NAV_RETURN_TO_LAUNCH, NAV_TAKEOFF, NAV_WAYPOINT,
                               RELATIVE_FRAMES)
from autopilot.plane.modes.base import FlightMode, Mode
from autopilot.plane.modes.nav import Land, Loiter, Takeoff, Waypoint

TAKEOFF_ITEM_PITCH_DEG = 10.0     # NAV_TAKEOFF without a pitch


class LoiterMode(FlightMode):
    number = Mode.LOITER
    requires_position = True

    def enter(self) -> None:
        super().enter()
        self.task = Loiter(self, self.here_ne(), self.ap.height_m, self.loiter_radius_m())

    def update(self, dt: float) -> None:
        self.task.update(dt)


class Circle(LoiterMode):
    number = Mode.CIRCLE
    requires_position = False


class Guided(LoiterMode):
    number = Mode.GUIDED

    def set_target(self, loc: Location, relative_alt: bool = True) -> Result:
        ned = self.ap.ned_of(loc, relative_alt)
        self.goto(ned)
        return Result.accept()

    def goto(self, target_ned, yaw: float | None = None) -> bool:
        """Fly to ``target_ned`` (NED m from the EKF origin) and loiter there at its height
        (ArduPlane's set_guided_WP); an aircraft cannot hold a yaw, ``yaw`` is ignored."""
        self.task = Loiter(self, np.asarray(target_ned[0:2], dtype=float), float(-target_ned[2]),
                           self.loiter_radius_m())
        return True

    def set_position_target(self, pos_ned, vel_ned=(0.0, 0.0, 0.0), yaw: float | None = None) -> bool:
        """SET_POSITION_TARGET_*: the position as :meth:`goto` (velocity and yaw unused)."""
        return self.goto(pos_ned)


class RTL(FlightMode):
    number = Mode.RTL
    requires_position = True

    def enter(self) -> None:
        super().enter()
        alt = self.params["RTL_ALTITUDE"]
        self.height = self.ap.height_m if alt < 0 else self.ap.home_height_m + alt
        home = self.ap.home_ned[0:2]
        self.task = Waypoint(self, self.here_ne(), home, self.height)
        self.home_reached = False

    def update(self, dt: float) -> None:
        if self.task.update(dt) and not self.home_reached:
            self.home_reached = True
            radius = self.params["RTL_RADIUS"] or self.loiter_radius_m()
            self.task = Loiter(self, self.ap.home_ned[0:2], self.height, radius)
            if self.params["RTL_AUTOLAND"] in (1, 2) and self.ap.mission.items:
                seq = land_start_seq(self.ap.mission.items)
                if seq is not None and self.ap.runner.set_current(seq):
                    self.ap.set_mode(Mode.AUTO, "RTL_AUTOLAND")


def land_start_seq(items) -> int | None:
    """The mission's first DO_LAND_START, or None."""
    return next((it.seq for it in items if it.command == DO_LAND_START), None)


class TakeoffMode(FlightMode):
    """TKOFF_ALT above home, then loiter TKOFF_DIST ahead on the takeoff heading."""

    number = Mode.TAKEOFF
    requires_position = True

    def enter(self) -> None:
        super().enter()
        if self.ap.landed:
            self.task = Takeoff(self, self.ap.home_height_m + self.params["TKOFF_ALT"], 0.0)
            self.task.start()
        else:
            self._loiter_ahead()

    def _loiter_ahead(self) -> None:
        yaw = self.ap.euler[2]
        ahead = self.here_ne() + self.params["TKOFF_DIST"] * np.array([math.cos(yaw), math.sin(yaw)])
        self.task = Loiter(self, ahead, self.ap.home_height_m + self.params["TKOFF_ALT"], self.loiter_radius_m())

    def update(self, dt: float) -> None:
        if self.task.update(dt) and isinstance(self.task, Takeoff):
            self._loiter_ahead()


class Auto(FlightMode):
    """The mission: one navigation task per NAV command, the do commands run by the
    shared cursor (autopilot.mission.MissionRunner)."""

    number = Mode.AUTO
    requires_position = True

    def refusal(self) -> str:
        base = super().refusal()
        if base:
            return base
        nav = self.ap.mission.nav_items() if self.ap.mission.items else []
        if not nav:
            return "no mission"
        for it in nav:
            if it.command == NAV_LAND and it.x == 0 and it.y == 0:
                return f"NAV_LAND #{it.seq} has no location"
        runner = self.ap.runner
        resume = runner.nav_item if not runner.finished and runner.nav_seq else None
        first = resume or nav[0]
        if self.ap.landed and first.command != NAV_TAKEOFF:
            return f"on the ground and mission item #{first.seq} is not NAV_TAKEOFF"
        return ""

    def arming_refusal(self) -> str:
        return ""

    def enter(self) -> None:
        super().enter()
        self.task = None
        self.item = None
        runner = self.ap.runner
        if runner.finished or runner.nav_seq == 0:
            if runner.finished:
                runner.reset()
        else:
            runner.next_seq = runner.nav_seq          # resume the interrupted command
        self._next()

    def _height_of(self, item) -> float:
        if item.x == 0 and item.y == 0 and item.command != NAV_TAKEOFF:
            return self.ap.height_m
        return -self.ap.ned_of(Location(item.x, item.y, item.z), item.frame in RELATIVE_FRAMES)[2]

    def _ne_of(self, item) -> np.ndarray:
        if item.x == 0 and item.y == 0:
            return self.here_ne()
        return self.ap.ned_of(Location(item.x, item.y, item.z), True)[0:2]

    def _next(self) -> None:
        ap = self.ap
        prev_ne = self.task.target if isinstance(self.task, Waypoint) else self.here_ne()
        prev_h = self.task.height_m if isinstance(self.task, (Waypoint, Loiter, Takeoff)) else ap.height_m
        item = ap.runner.next_nav()
        if item is None:
            ap.emit(EventKind.MISSION_DONE, "Mission complete", Severity.INFO)
            self.task = Loiter(self, self.here_ne(), ap.height_m, self.loiter_radius_m())
            self.item = None
            return
        self.item = item
        ap.emit(EventKind.MISSION_CURRENT, f"Mission: {item.seq} {item.name}", Severity.INFO,
                {"seq": item.seq})
        c = item.command
        if c == NAV_TAKEOFF:
            if not ap.landed:
                self._reached()
                return
            rel = item.z if item.frame in RELATIVE_FRAMES else item.z - (ap.home.alt_m if ap.home else 0.0)
            self.task = Takeoff(self, ap.home_height_m + rel, item.param1 or TAKEOFF_ITEM_PITCH_DEG)
        elif c == NAV_WAYPOINT:
            self.task = Waypoint(self, prev_ne, self._ne_of(item), self._height_of(item), item.param2)
        elif c in (NAV_LOITER_UNLIM, NAV_LOITER_TURNS, NAV_LOITER_TIME):
            turns = item.param1 if c == NAV_LOITER_TURNS else 0.0
            secs = item.param1 if c == NAV_LOITER_TIME else 0.0
            radius = item.param3 if c != NAV_LOITER_TIME else item.param3
            self.task = Loiter(self, self._ne_of(item), self._height_of(item), radius, turns, secs)
        elif c == NAV_LAND:
            land_h = self._height_of(item) if (item.x or item.y) else ap.home_height_m
            self.task = Land(self, prev_ne, prev_h, self._ne_of(item), land_h)
            if self.task.too_steep():
                # the runway is too short for the approach: no landing, loiter where the
                # approach starts (a new mission, or another mode, takes it from there)
                ap.text(f"Landing #{item.seq} refused: loitering at {prev_h - ap.home_height_m:.0f}m",
                        Severity.WARNING)
                self.task = Loiter(self, prev_ne, prev_h, self.loiter_radius_m())
        elif c == NAV_RETURN_TO_LAUNCH:
            alt = self.params["RTL_ALTITUDE"]
            self.task = Waypoint(self, prev_ne, ap.home_ned[0:2],
                                 ap.height_m if alt < 0 else ap.home_height_m + alt)
        else:
            ap.text(f"Skipping invalid cmd #{item.seq}", Severity.WARNING)
            self._reached()
            return
        self.task.start()

    def _reached(self) -> None:
        item = self.item
        if item is not None:
            task = self.task
            if isinstance(task, Waypoint) and task.dist_m is not None:
                # ArduPlane verify_nav_wp: reached within the turn distance, or flown past
                text = f"{'Passed' if task.passed else 'Reached'} waypoint #{item.seq} dist {task.dist_m:.0f}m"
            else:
                text = f"Reached waypoint #{item.seq}"
            self.ap.emit(EventKind.ITEM_REACHED, text, Severity.INFO, {"seq": item.seq})
        if item is not None and item.command == NAV_RETURN_TO_LAUNCH:
            self.task = Loiter(self, self.ap.home_ned[0:2], self.task.height_m, self.loiter_radius_m())
            self.item = None
            return
        self._next()

    def update(self, dt: float) -> None:
        if self.task is None:
            return
        self.ap.runner.run_do_commands()
        if getattr(self, "landed_at", None) is None and self.task.update(dt) and self.item is not None:
            if isinstance(self.task, Land):
                # on the runway: the mission is over, the aircraft stays on its wheels
                self.landed_at = self.ap.time_s
                self.ap.emit(EventKind.ITEM_REACHED, f"Reached waypoint #{self.item.seq}",
                             Severity.INFO, {"seq": self.item.seq})
                self.ap.emit(EventKind.MISSION_DONE, "Mission complete", Severity.INFO)
                self.ap.runner.finished = True
            else:
                self._reached()
        if getattr(self, "landed_at", None) is not None:
            self.task.update(dt)                     # rollout: brakes on, throttle shut
            delay = self.params["LAND_DISARMDELAY"]
            if delay > 0 and self.ap.time_s - self.landed_at >= delay:
                self.ap.disarm("landed")
