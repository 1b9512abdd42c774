"""AUTO: fly the stored mission (see :mod:`autopilot.mission` for the execution rules).

Each navigation command is flown by a handler from :data:`HANDLERS` (:mod:`.auto_nav`,
:mod:`.auto_nav_altitude`); a stored
navigation command without one is announced and skipped, as ArduCopter skips a command
its ``start_command`` refuses.  The do/condition commands run through the mission
runner's table and reach this mode through the vocabulary of
:class:`~autopilot.copter.modes.base.FlightMode` (speed, yaw, region of interest, distance
to go).  The nose follows :class:`.auto_yaw.AutoYaw`.  DO_PAUSE_CONTINUE (a command, not a
mission item) stops the target where it is and lets it go on.
"""
from __future__ import annotations

import math

import numpy as np

from autopilot.io import EventKind, Severity
from autopilot.location import Location
from autopilot.mission import MissionItem
from autopilot.copter.modes.auto_nav import NAV_HANDLERS
from autopilot.copter.modes.auto_nav_altitude import ALTITUDE_HANDLERS
from autopilot.copter.modes.auto_yaw import AutoYaw
from autopilot.copter.modes.base import FlightMode, Mode
from autopilot.copter.modes.nav_base import Carry, Nav


HANDLERS = {**NAV_HANDLERS, **ALTITUDE_HANDLERS}


class Auto(FlightMode):
    number = Mode.AUTO
    requires_position = True
    is_auto = True

    def refusal(self) -> str:
        if not self.ap.mission.nav_items():
            return "mission has no navigation commands"
        return super().refusal()

    def allows_arming(self) -> bool:
        return int(self.params["AUTO_OPTIONS"]) & 1 == 1

    def enter(self) -> None:
        self.nav: Nav | None = None
        self.yaw = AutoYaw(self.ap)
        self._carry: Carry | None = None
        self._hold_pos: np.ndarray | None = None
        self._speed_xy: float | None = None
        self._paused_at: np.ndarray | None = None
        self._done = False
        runner = self.ap.runner
        if runner.finished or runner.nav_seq == 0:
            runner.reset(runner.next_seq if not runner.finished else 1)
        else:
            runner.reset(runner.nav_seq)
        if self.ap.armed:
            self._next()

    def exit(self) -> None:
        self.ap.mount.set_mode_to_default()        # ModeAuto::exit: the ROI does not carry over

    # -- mission stepping ------------------------------------------------------
    def _next(self) -> None:
        ap = self.ap
        while True:
            item = ap.runner.next_nav()
            if item is None:
                self.nav = None
                self._done = True
                self._hold_pos = self.take_carry().pos
                ap.emit(EventKind.MISSION_DONE, "Mission complete", Severity.INFO)
                return
            ap.emit(EventKind.MISSION_CURRENT, f"Mission: {item.seq} {item.name}", Severity.INFO,
                    {"seq": item.seq})
            handler = HANDLERS.get(item.command)
            if handler is not None:
                self.nav = handler(self, item)
                self.nav.start()
                return

    def _complete(self) -> None:
        ap, nav = self.ap, self.nav
        ap.emit(EventKind.ITEM_REACHED, f"Reached command #{nav.item.seq}", Severity.INFO,
                {"seq": nav.item.seq})
        self._carry = nav.carry()
        self._next()

    # -- what the handlers use ----------------------------------------------------
    def take_carry(self) -> Carry:
        """Where the next command starts: the previous one's hand-over, else the point the
        vehicle would stop at."""
        carry, self._carry = self._carry, None
        if carry is None:
            carry = Carry(self.stopping_point())
        return carry

    def destination(self, item: MissionItem, current: np.ndarray) -> np.ndarray:
        """NED of an item's location; lat = lon = 0 keeps ``current`` horizontally and z = 0
        its altitude (ModeAuto::loc_from_cmd)."""
        ap = self.ap
        if item.has_position:
            dest = ap.ned_of(Location(item.x, item.y, item.z), relative_alt=item.relative_alt)
        else:
            dest = np.asarray(current, float).copy()
            if item.z != 0.0:
                dest[2] = ap.home_ned[2] - item.z if item.relative_alt else -(item.z - ap.origin.alt_m)
        if item.z == 0.0 and item.has_position:
            dest[2] = current[2]
        return dest

    def speed_xy(self) -> float:
        return self._speed_xy or self.ap.param_m("WPNAV_SPEED")

    def radius(self, item: MissionItem) -> float:
        return item.param2 if item.command == 16 and item.param2 > 0 else self.ap.param_m("WPNAV_RADIUS")

    def fly_segment(self, seg, dt: float) -> None:
        """Advance a leg, arc, spline or circle at the pace the vehicle keeps and hand its
        target to the position controller."""
        seg.step(dt * self.track_scaler(seg, dt))
        pos, vel, acc = seg.target()
        if seg.done and seg.end_speed_m_s == 0.0:
            vel, acc = np.zeros(3), np.zeros(3)
        self.t.position(pos, vel, acc)

    # -- the do/condition commands' vocabulary ---------------------------------------
    def change_speed(self, speed_type: float, speed_m_s: float) -> None:
        if speed_type in (0, 1) and speed_m_s > 0:
            self._speed_xy = speed_m_s
            seg = self.nav.seg if self.nav is not None else None
            if seg is not None and hasattr(seg, "speed_xy_m_s"):
                seg.speed_xy_m_s = speed_m_s

    def set_fixed_yaw(self, angle_deg: float, rate_dps: float, direction: float, relative: bool) -> None:
        self.yaw.set_fixed(angle_deg, rate_dps, direction, relative)

    def fixed_yaw_reached(self) -> bool:
        return self.yaw.fixed_reached()

    def set_roi(self, loc: Location | None, vehicle_yaws: bool) -> None:
        if loc is None:
            self.yaw.set_roi(None)
        elif vehicle_yaws:
            self.yaw.set_roi(self.ap.ned_of(loc, relative_alt=False))

    def set_roi_next_waypoint(self, yaw_offset_deg: float, vehicle_yaws: bool) -> None:
        self.yaw.set_wpnext(yaw_offset_deg if vehicle_yaws else 0.0)
        if not vehicle_yaws:
            self.yaw.set_mode_to_default()

    def wp_distance_m(self) -> float:
        dest = self.nav.destination() if self.nav is not None else None
        if dest is None:
            return 0.0
        return float(math.hypot(*(self.ap.position_ned[0:2] - dest[0:2])))

    def next_wp_location(self) -> Location | None:
        dest = self.nav.destination() if self.nav is not None else None
        if dest is None or self.ap.origin is None:
            return None
        return self.ap.origin.moved(float(dest[0]), float(dest[1]), float(dest[2]))

    def pause(self) -> bool:
        """DO_PAUSE_CONTINUE 0: hold where the vehicle would stop (not while taking off,
        landing or already holding: ModeAuto::pause refuses outside a waypoint leg)."""
        if self.nav is None or self._paused_at is not None or not self.nav.yaw_free or self.nav.from_ground:
            return False
        self._paused_at = self.stopping_point()
        return True

    def resume(self) -> bool:
        if self._paused_at is None:
            return False
        self._paused_at = None
        return True

    # -- guided targets while NAV_GUIDED_ENABLE hands the vehicle over ---------------------
    @property
    def guided(self):
        """The guided controller a NAV_GUIDED_ENABLE runs, else None."""
        return getattr(self.nav, "guided", None)

    # -- loop --------------------------------------------------------------------
    def update(self, dt: float) -> None:
        ap = self.ap
        if self.nav is None and not self._done:
            self._next()
        if self._done:
            if ap.landed:
                ap.ground_idle()
                return
            self.nav_limits()
            self.t.position(self._hold_pos)
            return
        ap.runner.run_do_commands()
        nav = self.nav
        if ap.landed and not nav.from_ground:
            ap.ground_idle()
            return
        if self._paused_at is not None:
            self.nav_limits(self.speed_xy())
            self.t.position(self._paused_at)
            return
        complete = nav.update(dt)
        if nav.yaw_free and not ap.landed:
            heading = self.yaw.heading(dt, nav.track_dir, nav.destination())
            if heading is not None:
                self.t.yaw(heading)
        if complete:
            self._complete()

    def on_landed(self) -> None:
        if self.nav is not None and self.nav.on_landed():
            self._complete()
