"""AUTO's navigation commands, one small class per command family, chosen from
:data:`NAV_HANDLERS` by MAV_CMD (ArduCopter's mode_auto.cpp ``do_*`` / ``verify_*``).

A handler is built when its command starts: ``start()`` plans it from where the previous
one left the target (:class:`Carry`: a pass-through waypoint hands on its speed and
direction), ``update(dt)`` flies it and answers whether it is complete, ``on_landed()``
hears the land detector.  ``track_dir`` is the direction the path runs (for the nose,
see :mod:`.auto_yaw`); ``destination()`` is where it goes (CONDITION_DISTANCE, the
gimbal's next waypoint).
"""
from __future__ import annotations

import math

import numpy as np

from autopilot.io import Severity
from autopilot.mission import commands as C
from autopilot.copter.circle import CirclePath
from autopilot.copter.modes.guided import Guided
from autopilot.copter.modes.landing import Lander
from autopilot.copter.modes.liftoff import LiftoffRamp
from autopilot.copter.modes.nav_base import Carry, Nav
from autopilot.copter.modes.payload_place import PayloadPlace
from autopilot.copter.modes.rtl_land import RTL
from autopilot.copter.navigation import corner
from autopilot.copter.spline import SplineSegment

TAKEOFF_DONE_M = 0.5
CIRCLE_EDGE_M = 3.0             # ModeAuto::circle_movetoedge_start: fly to the edge when farther
CIRCLE_FACE_EDGE_M = 5.0        # ... facing it when also outside and this far from the centre
# the next commands a waypoint flies on through without stopping (ModeAuto::set_next_wp)
PASS_THROUGH = {C.NAV_WAYPOINT, C.NAV_SPLINE_WAYPOINT, C.NAV_LOITER_UNLIM, C.NAV_LOITER_TIME,
                C.NAV_PAYLOAD_PLACE}


class Takeoff(Nav):
    from_ground = True

    def start(self) -> None:
        ap, it = self.ap, self.item
        self._alt_d = ap.home_ned[2] - it.z if it.relative_alt else -(it.z - ap.origin.alt_m)
        self._climb_from_here()
        self.mode.yaw.hold()
        self._ramp = LiftoffRamp(ap) if ap.landed else None
        ap.start_flying(ramp=self._ramp is not None)

    def _climb_from_here(self) -> None:
        here = self.ap.position_ned
        self.seg = self.mode.make_leg(here, np.array([here[0], here[1], min(self._alt_d, here[2])]))

    def update(self, dt: float) -> bool:
        if self._ramp is not None:
            if not self._ramp.update(dt):
                return False
            self._ramp = None
            self._climb_from_here()              # the climb starts where the vehicle left the ground
        self.mode.nav_limits(self.mode.speed_xy())
        self.mode.fly_segment(self.seg, dt)
        return self.seg.done and self.ap.position_ned[2] <= self.seg.dest[2] + TAKEOFF_DONE_M


class Waypoint(Nav):
    """WAYPOINT and SPLINE_WAYPOINT, and LOITER_UNLIM / LOITER_TIME (a stop and a hold).
    A waypoint with no hold time followed by a waypoint, spline, loiter or payload place is
    flown through: straight legs round the corner with an arc, a spline leg passes the
    waypoint itself with the speed its curvature allows."""

    def start(self) -> None:
        m, it = self.mode, self.item
        carry = m.take_carry()
        start = carry.pos
        self.dest = m.destination(it, start)
        self.arc = None
        nxt = self.ap.runner.peek_next_nav()
        flies_on = it.command in (C.NAV_WAYPOINT, C.NAV_SPLINE_WAYPOINT) and it.param1 == 0
        self.next = nxt if flies_on and nxt is not None and nxt.command in PASS_THROUGH else None
        self.next_dest = m.destination(self.next, self.dest) if self.next is not None else None
        self._hold_until: float | None = None
        m.yaw.set_mode_to_default()
        if it.command == C.NAV_SPLINE_WAYPOINT:
            self._spline(start, carry)
        else:
            self._straight(start, carry)

    def _straight(self, start: np.ndarray, carry: Carry) -> None:
        m = self.mode
        speed, accel = m.speed_xy(), self.ap.param_m("WPNAV_ACCEL")
        end_speed = 0.0
        if self.next is not None and self.next.command != C.NAV_SPLINE_WAYPOINT:
            rounded = corner(start, self.dest, self.next_dest, speed, accel, m.radius(self.item))
            if rounded is not None:
                leg_end, self.arc = rounded
                self.seg = m.make_leg(start, leg_end, speed, self.arc.speed_m_s, carry.speed)
                self._face_leg()
                return
        elif self.next is not None:
            direction = self.dest - start
            end_speed = self._spline_start_limit(self.dest, direction)
        self.seg = m.make_leg(start, self.dest, speed, end_speed, carry.speed)
        self._face_leg()

    def _face_leg(self) -> None:
        horiz = self.seg.dest[0:2] - self.seg.origin[0:2]
        self.track_dir = self.seg.direction if float(np.hypot(*horiz)) > 2.0 else None

    def _spline_tangents(self, start: np.ndarray, carry: Carry) -> tuple[np.ndarray, np.ndarray]:
        chord = self.dest - start
        if carry.direction is not None and carry.speed > 0.0:
            t0 = carry.direction * float(np.linalg.norm(chord))
        else:
            t0 = chord
        if self.next is None:
            t1 = np.zeros(3)
        elif self.next.command == C.NAV_SPLINE_WAYPOINT:
            t1 = self.next_dest - start
        else:
            t1 = self.next_dest - self.dest
        return t0, t1

    def _spline_start_limit(self, origin: np.ndarray, incoming: np.ndarray) -> float:
        """Speed the next (spline) leg can be entered at, from its own curvature."""
        m, nxt = self.mode, self.next
        after = self.ap.runner.items[nxt.seq + 1:] if nxt.param1 == 0 else []
        following = next((it for it in after if it.is_nav), None)
        chord = self.next_dest - origin
        n = float(np.linalg.norm(incoming))
        t0 = incoming / n * float(np.linalg.norm(chord)) if n > 1e-9 else chord
        t1 = np.zeros(3)
        if following is not None and following.command in PASS_THROUGH:
            further = m.destination(following, self.next_dest)
            t1 = further - origin if following.command == C.NAV_SPLINE_WAYPOINT else further - self.next_dest
        probe = SplineSegment(origin, self.next_dest, t0, t1, m.speed_xy(), self.ap.param_m("WPNAV_SPEED_UP"),
                              self.ap.param_m("WPNAV_SPEED_DN"), self.ap.param_m("WPNAV_ACCEL"))
        return min(m.speed_xy(), probe.start_limit_m_s)

    def _spline(self, start: np.ndarray, carry: Carry) -> None:
        m, ap = self.mode, self.ap
        t0, t1 = self._spline_tangents(start, carry)
        end_speed = 0.0
        if self.next is not None:
            end_speed = m.speed_xy()
            if self.next.command == C.NAV_SPLINE_WAYPOINT:
                end_speed = self._spline_start_limit(self.dest, t1)
        self.seg = SplineSegment(start, self.dest, t0, t1, m.speed_xy(), ap.param_m("WPNAV_SPEED_UP"),
                                 ap.param_m("WPNAV_SPEED_DN"), ap.param_m("WPNAV_ACCEL"),
                                 carry.speed, end_speed)

    def update(self, dt: float) -> bool:
        m, ap, cmd = self.mode, self.ap, self.item.command
        m.nav_limits(m.speed_xy())
        if self.arc is not None and self.seg.done:
            m.fly_segment(self.arc, dt)
            vel = self.arc.target()[1]
            self.track_dir = vel if float(np.hypot(vel[0], vel[1])) > 1e-6 else None
            if self.arc.done:
                self.seg, self.arc = self.arc, None
                return True
            return False
        m.fly_segment(self.seg, dt)
        if cmd == C.NAV_SPLINE_WAYPOINT:
            vel = self.seg.target()[1]
            self.track_dir = vel if float(np.hypot(vel[0], vel[1])) > 0.5 else None
        if self.arc is not None or not self.seg.done:
            return False
        if self.seg.end_speed_m_s > 0.0:
            return True                         # flown through
        if cmd == C.NAV_LOITER_UNLIM:
            return False
        if cmd in (C.NAV_WAYPOINT, C.NAV_SPLINE_WAYPOINT) and \
                float(np.linalg.norm(ap.position_ned - self.dest)) > m.radius(self.item):
            return False
        if self._hold_until is None:
            self._hold_until = ap.time_s + self.item.param1
        return ap.time_s >= self._hold_until

    def destination(self) -> np.ndarray:
        return self.dest

    def carry(self) -> Carry:
        seg = self.seg
        pos = seg.target()[0]
        if seg.end_speed_m_s <= 0.0:
            return Carry(pos)
        if hasattr(seg, "tangent_at_end"):
            direction = seg.tangent_at_end()
        elif hasattr(seg, "d1"):                # the corner's arc: leaves along the next leg
            direction = self.next_dest - seg.dest
            direction = direction / max(float(np.linalg.norm(direction)), 1e-9)
        else:
            direction = seg.direction
        return Carry(pos, seg.v_m_s, direction)


class Circle(Nav):
    """LOITER_TURNS: to the edge of the circle (param3 radius, negative counter-clockwise;
    0: CIRCLE_RADIUS), param1 turns round it facing the centre, then on round to the point
    where the tangent heads for the next waypoint and out along it."""

    def start(self) -> None:
        m, ap, it = self.mode, self.ap, self.item
        carry = m.take_carry()
        here = ap.position_ned
        self.center = m.destination(it, here) if it.has_position else here.copy()
        if it.z == 0.0:
            self.center[2] = here[2]
        self.radius = abs(it.param3) if it.param3 != 0 else ap.params["CIRCLE_RADIUS"] / 100.0
        self.ccw = it.param3 < 0
        self.turns = max(0.0, it.param1)
        self.path: CirclePath | None = None
        self._announced = -1
        self._exit_side = None
        offset = carry.pos[0:2] - self.center[0:2]
        dist = float(np.hypot(*offset))
        bearing = math.atan2(offset[1], offset[0]) if dist > 1e-3 else ap.euler[2]
        edge = self.center + np.array([math.cos(bearing), math.sin(bearing), 0.0]) * self.radius
        self._angle0 = bearing
        if float(np.linalg.norm(edge - carry.pos)) > CIRCLE_EDGE_M:
            self.seg = m.make_leg(carry.pos, edge, m.speed_xy(), 0.0, carry.speed)
            if dist > self.radius and dist > CIRCLE_FACE_EDGE_M:
                m.yaw.set_mode_to_default()
                self.track_dir = self.seg.direction
            else:
                m.yaw.hold()
        else:
            self._start_circle()

    def _start_circle(self) -> None:
        ap = self.ap
        self.path = CirclePath(self.center, self.radius, self.ccw, self._angle0, self.mode.speed_xy(),
                               ap.param_m("WPNAV_ACCEL"), ap.params["CIRCLE_RATE"])
        self.seg = self.path
        self.mode.yaw.face_center(self.center)
        nxt = ap.runner.peek_next_nav()
        self.exit_to = None
        if nxt is not None and nxt.command in PASS_THROUGH and nxt.has_position:
            dest = self.mode.destination(nxt, self.center)
            if float(np.hypot(*(dest[0:2] - self.center[0:2]))) > self.radius * 1.05:
                self.exit_to = dest

    def update(self, dt: float) -> bool:
        m = self.mode
        m.nav_limits(m.speed_xy())
        if self.path is None:
            m.fly_segment(self.seg, dt)
            if self.seg.done:
                self._start_circle()
            return False
        m.fly_segment(self.path, dt)
        self.track_dir = self.path.tangent()
        done_turns = int(self.path.turns)
        if done_turns != self._announced and self.path.turns < self.turns:
            self._announced = done_turns
            self.ap.text(f"Mission: starting circle {done_turns + 1}/{max(1, math.ceil(self.turns))}")
        if self.path.turns < self.turns:
            return False
        if self.exit_to is None:
            return True
        return self._at_tangent()

    def _at_tangent(self) -> bool:
        """The tangent has just swept across the next waypoint (a sign change of the cross
        product of the direction of travel and the line of sight)."""
        pos = self.path.target()[0]
        to = self.exit_to[0:2] - pos[0:2]
        t = self.path.tangent()[0:2]
        side = self.path.direction * (t[0] * to[1] - t[1] * to[0])
        ahead = float(np.dot(t, to)) > 0.0
        crossed = self._exit_side is not None and self._exit_side > 0.0 >= side and ahead
        self._exit_side = side
        return crossed

    def destination(self) -> np.ndarray:
        return self.center if self.path is not None else self.seg.dest

    def carry(self) -> Carry:
        if self.path is None:
            return Carry(self.seg.target()[0])
        pos = self.path.target()[0]
        if self.exit_to is None:
            return Carry(pos)
        return Carry(pos, self.path.v_m_s, self.path.tangent())


class Land(Nav):
    """LAND: to the location (if one) at the current altitude, then down."""

    def start(self) -> None:
        m = self.mode
        m.yaw.hold()
        self.lander = None
        carry = m.take_carry()
        if self.item.has_position:
            self.dest = m.destination(self.item, carry.pos)
            self.dest[2] = carry.pos[2]
            self.seg = m.make_leg(carry.pos, self.dest, m.speed_xy(), 0.0, carry.speed)
        else:
            self.lander = Lander(m)

    def update(self, dt: float) -> bool:
        if self.lander is not None:
            self.lander.update(dt)
            return False
        self.mode.nav_limits(self.mode.speed_xy())
        self.mode.fly_segment(self.seg, dt)
        if self.seg.done:
            self.lander = Lander(self.mode, self.seg.dest[0:2])
        return False

    def on_landed(self) -> bool:
        if self.lander is None:
            return False
        self.lander.on_landed()
        return True


class ReturnToLaunch(Nav):
    yaw_free = False

    def start(self) -> None:
        self.rtl = RTL(self.ap)
        self.rtl.enter()

    def update(self, dt: float) -> bool:
        self.rtl.update(dt)
        return False

    def on_landed(self) -> bool:
        self.rtl.on_landed()
        return True

    def carry(self) -> Carry:
        return Carry(self.rtl.leg.target()[0])


class Delay(Nav):
    """NAV_DELAY: hold for param1 s (a time of day in param2-4 needs a clock: without one,
    as ArduCopter without an RTC, no delay)."""

    from_ground = True

    def start(self) -> None:
        carry = self.mode.take_carry()
        self.hold_at = carry.pos
        self.delay_s = max(0.0, self.item.param1)
        self.until_s = self.ap.time_s + self.delay_s
        self.ap.text(f"Delaying {int(self.delay_s)} sec")

    def update(self, dt: float) -> bool:
        if self.ap.landed:
            self.ap.ground_idle()
            self.hold_at = self.ap.position_ned
        else:
            self.mode.nav_limits(self.mode.speed_xy())
            self.mode.t.position(self.hold_at)
        return self.ap.time_s > self.until_s

    def carry(self) -> Carry:
        return Carry(self.hold_at)


class GuidedEnable(Nav):
    """NAV_GUIDED_ENABLE: param1 > 0 hands the vehicle to an external computer's guided
    targets (SET_POSITION_TARGET_* while in AUTO) until a DO_GUIDED_LIMITS limit is met."""

    yaw_free = False

    def start(self) -> None:
        self.guided = None
        if self.item.param1 > 0:
            self.guided = Guided(self.ap)
            self.guided.enter()
            self.start_s = self.ap.time_s
            self.start_pos = self.ap.position_ned

    def update(self, dt: float) -> bool:
        if self.guided is None:
            return True
        self.guided.update(dt)
        return self._limit_breached()

    def _limit_breached(self) -> bool:
        ap, lim = self.ap, self.ap.runner.guided_limits
        alt = ap.altitude_above_home_m
        horiz = float(np.hypot(*(ap.position_ned[0:2] - self.start_pos[0:2])))
        why = ("time" if lim.timeout_s > 0 and ap.time_s - self.start_s > lim.timeout_s else
               "altitude" if (lim.alt_min_m != 0 and alt < lim.alt_min_m) or (lim.alt_max_m != 0 and alt > lim.alt_max_m) else
               "distance" if lim.horiz_max_m > 0 and horiz > lim.horiz_max_m else "")
        if why:
            ap.text(f"Guided limit: {why}", Severity.INFO)
        return bool(why)

    def carry(self) -> Carry:
        return Carry(self.ap.position_ned)


NAV_HANDLERS: dict[int, type[Nav]] = {
    C.NAV_TAKEOFF: Takeoff, C.NAV_VTOL_TAKEOFF: Takeoff,
    C.NAV_WAYPOINT: Waypoint, C.NAV_SPLINE_WAYPOINT: Waypoint,
    C.NAV_LOITER_UNLIM: Waypoint, C.NAV_LOITER_TIME: Waypoint,
    C.NAV_LOITER_TURNS: Circle, C.NAV_LAND: Land, C.NAV_VTOL_LAND: Land,
    C.NAV_RETURN_TO_LAUNCH: ReturnToLaunch, C.NAV_DELAY: Delay,
    C.NAV_GUIDED_ENABLE: GuidedEnable, C.NAV_PAYLOAD_PLACE: PayloadPlace,
}
