"""Navigation tasks the plane modes fly (ArduPlane's do_/verify_ pairs of commands_logic):
takeoff, a waypoint leg, a loiter, a landing.  Each ``update()`` writes setpoints and
returns True when the task is done.  Positions NE m and heights m up, both from the EKF
origin."""
from __future__ import annotations

import math

import numpy as np

from autopilot.io import Severity
from autopilot.layout import M_IMU
from autopilot.plane.layout import (PP_BRAKE, PP_FLARE, PP_GROUND, PP_LAND_FRAC, PP_LANDING, PP_LEVEL,
                                    PP_PITCH_MIN_DEM, PP_ROLL_LIM, PP_SINK_DEM, PP_THR_MAX_DEM, PS_L1_DIST,
                                    SPD_TAKEOFF)

AIRBORNE_HEIGHT_M = 2.0           # a takeoff counts as airborne this high above its start
LEVEL_ROLL_LIMIT_RAD = math.radians(5.0)   # ArduPlane LEVEL_ROLL_LIMIT in the flare
TOUCHDOWN_HEIGHT_M = 0.8          # the flare's estimate this near the land height ...
TOUCHDOWN_SINK_M_S = 0.15         # ... and no longer sinking: on the wheels
STOPPED_SPEED_M_S = 1.0           # rollout over
LAND_EXTEND_M = 500.0             # the landing line goes on beyond the land point
LOITER_CAPTURE_M = 15.0           # a loiter counts its turns once this near the circle


def bearing(a, b) -> float:
    return math.atan2(b[1] - a[1], b[0] - a[0])


class NavTask:
    def __init__(self, mode) -> None:
        self.mode = mode
        self.ap = mode.ap
        self.sp = mode.sp
        self.params = mode.params

    def start(self) -> None:
        pass

    def update(self, dt: float) -> bool:
        raise NotImplementedError


class Takeoff(NavTask):
    """Ground roll on the start heading (wings level, the nose wheel steering, the nose
    held down until TKOFF_ROTATE_SPD), climb at no less than the takeoff pitch with full
    throttle and speed priority, wings level below TKOFF_LVL_ALT; done at the altitude.
    A launched aircraft (TKOFF_THR_MINACC > 0) keeps the throttle shut until a forward
    acceleration of TKOFF_THR_MINACC, then opens it TKOFF_THR_DELAY later."""

    def __init__(self, mode, height_m: float, pitch_deg: float) -> None:
        super().__init__(mode)
        self.height_m = height_m
        self.pitch_rad = math.radians(pitch_deg if pitch_deg > 0 else self.params["TKOFF_LVL_PITCH"])
        self.start_ne = self.mode.here_ne()
        self.start_hgt = self.ap.height_m
        self.heading = self.ap.euler[2]
        self.launched_at: float | None = None
        self.airborne = False

    def start(self) -> None:
        self.ap.text(f"Takeoff to {self.height_m - self.ap.home_height_m:.0f}m")
        if self.params["TKOFF_THR_MINACC"] <= 0:
            self.launched_at = self.ap.time_s - 1e3

    def _launch_detected(self) -> bool:
        if self.launched_at is not None:
            return self.ap.time_s - self.launched_at >= 0.1 * self.params["TKOFF_THR_DELAY"]
        xacc = float(self.ap.ms[M_IMU + 3])
        if xacc >= self.params["TKOFF_THR_MINACC"] and self.mode.ground_speed() >= self.params["TKOFF_THR_MINSPD"]:
            self.launched_at = self.ap.time_s
            self.ap.text(f"Triggered AUTO. GPS speed = {self.mode.ground_speed():.1f}")
        return False

    def update(self, dt: float) -> bool:
        sp = self.sp
        launch = self._launch_detected()
        up = self.ap.height_m - self.start_hgt
        if not self.airborne and up > AIRBORNE_HEIGHT_M:
            self.airborne = True
            self.ap.set_flying(True)
        rotate = self.ap.airspeed_m_s >= self.params["TKOFF_ROTATE_SPD"]
        sp.heading(self.heading)
        sp.tecs(self.height_m, self.mode.cruise_m_s, SPD_TAKEOFF)
        sp.set(PP_GROUND, 0.0 if self.airborne else 1.0)
        sp.set(PP_LEVEL, 1.0 if up < self.params["TKOFF_LVL_ALT"] else 0.0)
        sp.set(PP_PITCH_MIN_DEM, self.pitch_rad if (rotate or self.airborne) else 0.0)
        sp.set(PP_THR_MAX_DEM, 1.0 if launch else 1e-6)
        if self.ap.height_m >= self.height_m - 1.0:
            sp.set(PP_PITCH_MIN_DEM, 0.0)
            sp.set(PP_LEVEL, 0.0)
            sp.set(PP_GROUND, 0.0)
            sp.set(PP_THR_MAX_DEM, 0.0)
            self.ap.set_flying(True)
            return True
        return False


class Waypoint(NavTask):
    """A leg from ``prev`` to ``target`` at the target height: done within the turn
    distance (the smaller of WP_RADIUS and L1) or past the line through the target."""

    def __init__(self, mode, prev_ne, target_ne, height_m: float, radius_m: float = 0.0) -> None:
        super().__init__(mode)
        self.prev = np.asarray(prev_ne, dtype=float)
        self.target = np.asarray(target_ne, dtype=float)
        self.height_m = height_m
        self.radius_m = radius_m if radius_m > 0 else float(self.params["WP_RADIUS"])
        self.dist_m: float | None = None      # when done: how far from the target, m
        self.passed = False                   # done by flying past the target's line

    def update(self, dt: float) -> bool:
        self.sp.leg(self.prev, self.target)
        self.sp.tecs(self.height_m, self.mode.speed_m_s())
        here = self.mode.here_ne()
        dist = float(np.linalg.norm(self.target - here))
        turn = min(self.radius_m, max(5.0, float(self.ap.pst[PS_L1_DIST])))
        ab = self.target - self.prev
        past = float(np.dot(here - self.target, ab)) > 0.0 if np.linalg.norm(ab) > 1.0 else False
        if dist <= turn or past:
            self.dist_m, self.passed = dist, dist > turn
            return True
        return False


class Loiter(NavTask):
    """Circle ``centre``; ``turns`` (NAV_LOITER_TURNS), ``seconds`` (LOITER_TIME) or
    neither (LOITER_UNLIM, never done).  Turns and time count from reaching the circle."""

    def __init__(self, mode, centre_ne, height_m: float, radius_m: float, turns: float = 0.0,
                 seconds: float = 0.0) -> None:
        super().__init__(mode)
        self.centre = np.asarray(centre_ne, dtype=float)
        self.height_m = height_m
        self.radius = abs(radius_m) if radius_m else abs(mode.loiter_radius_m())
        self.direction = -1 if (radius_m < 0 or (not radius_m and mode.loiter_radius_m() < 0)) else 1
        self.turns = turns
        self.seconds = seconds
        self._angle = None
        self._swept = 0.0
        self._since: float | None = None

    def update(self, dt: float) -> bool:
        self.sp.loiter(self.centre, self.radius, self.direction)
        self.sp.tecs(self.height_m, self.mode.speed_m_s())
        here = self.mode.here_ne()
        d = here - self.centre
        on_circle = abs(float(np.linalg.norm(d)) - self.radius) < max(LOITER_CAPTURE_M, 0.25 * self.radius)
        if self._since is None and on_circle:
            self._since = self.ap.time_s
            self._angle = math.atan2(d[1], d[0])
        if self._since is None:
            return False
        a = math.atan2(d[1], d[0])
        self._swept += math.remainder(a - self._angle, 2 * math.pi) * self.direction
        self._angle = a
        if self.turns > 0:
            return self._swept >= 2 * math.pi * self.turns
        if self.seconds > 0:
            return self.ap.time_s - self._since >= self.seconds
        return False


def touchdown_text(along_m: float, across_m: float) -> str:
    """The touchdown STATUSTEXT: the signed offsets from the land point (along the
    approach, + past it; across, + right of the line) said as before/past, left/right."""
    return (f"Touchdown {abs(along_m):.1f}m {'past' if along_m >= 0 else 'before'} the land point, "
            f"{abs(across_m):.1f}m {'right' if across_m >= 0 else 'left'} of the line")


class Land(NavTask):
    """ArduPlane's slope landing: the glide slope from the approach start down the line to
    the land point; the flare at LAND_FLARE_ALT (or LAND_FLARE_SEC before touchdown at
    the present sink rate): throttle cut, wings within LEVEL_ROLL_LIMIT, the sink rate
    easing to TECS_LAND_SINK by TECS_FLARE_HGT, pitch at least LAND_PITCH_DEG; on the
    wheels: steer the line and brake; stopped: landed, disarmed LAND_DISARMDELAY later."""

    def __init__(self, mode, prev_ne, prev_height_m: float, land_ne, land_height_m: float) -> None:
        super().__init__(mode)
        self.prev = np.asarray(prev_ne, dtype=float)
        self.land = np.asarray(land_ne, dtype=float)
        self.prev_h = prev_height_m
        self.land_h = land_height_m
        vec = self.land - self.prev
        self.length = float(np.linalg.norm(vec))
        self.unit = vec / self.length if self.length > 1.0 else np.array([1.0, 0.0])
        self.far = self.land + self.unit * LAND_EXTEND_M
        self.phase = "approach"
        self.flare_sink = 0.0
        self.flare_h = 1.0
        self.touchdown_ne: np.ndarray | None = None
        self.stopped_at: float | None = None

    def slope_deg(self) -> float:
        """The glide slope from the approach start to the land point, deg."""
        return math.degrees(math.atan2(self.prev_h - self.land_h, max(self.length, 1.0)))

    def too_steep(self) -> bool:
        """True (and a STATUSTEXT saying why) when the approach is steeper than
        LAND_SLOPE_MAX: the runway ahead of the land point is too short for the height."""
        slope = self.slope_deg()
        if slope <= self.params["LAND_SLOPE_MAX"]:
            return False
        self.ap.text(f"Landing slope {slope:.1f} deg too steep (runway too short for "
                     f"LAND_SLOPE_MAX {self.params['LAND_SLOPE_MAX']:g})", Severity.WARNING)
        return True

    def _approach_speed(self) -> float:
        v = self.params["TECS_LAND_ARSPD"]
        return v if v > 0 else 0.5 * (self.params["AIRSPEED_MIN"] + self.params["AIRSPEED_CRUISE"])

    def update(self, dt: float) -> bool:
        sp, ap = self.sp, self.ap
        here = self.mode.here_ne()
        along = float(np.dot(here - self.prev, self.unit))
        to_go = max(0.0, self.length - along)
        h = ap.height_m - self.land_h
        sink = float(ap.velocity_ned[2])
        if self.phase != "rollout":
            sp.set(PP_LANDING, 1.0)            # TECS: the landing's time constant and speed weight
            sp.set(PP_LAND_FRAC, along / max(self.length, 1.0))
        if self.phase == "approach":
            sp.leg(self.prev, self.far)
            sp.tecs(self._slope_height(to_go), self._approach_speed())
            flare_alt = self.params["LAND_FLARE_ALT"]
            if h < flare_alt or (sink > 0.1 and h / sink < self.params["LAND_FLARE_SEC"] and h < 2 * flare_alt):
                self.phase = "flare"
                self.flare_h = max(h, 0.1)
                self.flare_sink = max(sink, self.params["TECS_LAND_SINK"])
                ap.text(f"Flare {h:.1f}m sink={sink:.2f} speed={ap.airspeed_m_s:.1f} dist={to_go:.1f}")
        if self.phase == "flare":
            sp.leg(self.prev, self.far)
            sp.tecs(self.land_h, self._approach_speed())
            sp.set(PP_FLARE, 1.0)
            sp.set(PP_ROLL_LIM, LEVEL_ROLL_LIMIT_RAD)
            # the pitch floor moves from the normal one to LAND_PITCH_DEG as the height
            # falls (AP_TECS: p = (h_flare - h) / h_flare)
            p = min(1.0, max(0.0, (self.flare_h - h) / self.flare_h))
            floor = self.params["TECS_PITCH_MIN"] or self.params["PTCH_LIM_MIN_DEG"]
            sp.set(PP_PITCH_MIN_DEM, math.radians((1.0 - p) * floor + p * self.params["LAND_PITCH_DEG"]))
            fh = self.params["TECS_FLARE_HGT"]
            k = min(1.0, max(0.0, (h - fh) / max(0.1, self.params["LAND_FLARE_ALT"] - fh)))
            sp.set(PP_SINK_DEM, self.params["TECS_LAND_SINK"] + k * (self.flare_sink - self.params["TECS_LAND_SINK"]))
            # on the wheels: low and no longer sinking, or the estimate at or below the
            # runway (the wheels stop the sink in a step the filter's sink rate lags by
            # seconds: 'no longer sinking' came ~5 s and ~85 m late)
            if h < TOUCHDOWN_HEIGHT_M and (sink < TOUCHDOWN_SINK_M_S or h <= 0.0):
                self.phase = "rollout"
                self.touchdown_ne = here.copy()
                ap.text(touchdown_text(*self.offset_from_land_point(here)))
        if self.phase == "rollout":
            sp.clear_phase()
            sp.angles(0.0, math.radians(self.params["LAND_PITCH_DEG"]), 0.0)
            sp.heading(math.atan2(self.unit[1], self.unit[0]) + self._line_correction(here))
            sp.set(PP_GROUND, 1.0)
            sp.set(PP_LEVEL, 1.0)
            sp.set(PP_BRAKE, 1.0)
            if self.mode.ground_speed() < STOPPED_SPEED_M_S:
                if self.stopped_at is None:
                    self.stopped_at = ap.time_s
                    ap.set_flying(False)
                    ap.text("Land complete")
                return True
        return False

    def _slope_height(self, to_go: float) -> float:
        """The glide slope's height at ``to_go`` m before the land point: the line from
        the approach start to an aim point ``flare_distance`` before the land point and
        ``aim_height`` above it (AP_Landing::type_slope_setup_landing_glide_slope: the aim
        height is LAND_FLARE_SEC at the slope's sink rate, at most twice LAND_FLARE_ALT;
        the flare from it at TECS_LAND_SINK takes aim_height / TECS_LAND_SINK seconds, the
        flare distance that at the ground speed, at most half the approach)."""
        gs = max(self.mode.ground_speed(), 0.5)
        sink_rate = (self.prev_h - self.land_h) / max(0.5, max(self.length, 1.0) / gs)
        flare_alt = self.params["LAND_FLARE_ALT"]
        aim_h = self.params["LAND_FLARE_SEC"] * sink_rate
        if aim_h <= 0.0:
            aim_h = flare_alt
        if flare_alt > 0.0:
            aim_h = min(aim_h, 2.0 * flare_alt)
        flare_d = min(gs * aim_h / max(self.params["TECS_LAND_SINK"], 0.1), self.length / 2.0)
        run = max(self.length - flare_d, 1.0)
        frac = (to_go - flare_d) / run
        return self.land_h + aim_h + frac * (self.prev_h - self.land_h - aim_h)

    def offset_from_land_point(self, here) -> tuple[float, float]:
        """Where ``here`` (NE, m) is from the land point: along the approach (m, + past
        it) and across it (m, + right of the line looking along the approach)."""
        d = np.asarray(here, dtype=float) - self.land
        return float(d @ self.unit), float(self.unit[0] * d[1] - self.unit[1] * d[0])

    def _line_correction(self, here) -> float:
        """Steer back onto the runway line (rad): the cross-track over a 30 m lookahead."""
        rel = here - self.prev
        xtrack = rel[0] * self.unit[1] - rel[1] * self.unit[0]
        return math.atan2(xtrack, 30.0)
