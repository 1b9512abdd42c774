"""Flight-mode interface and the helpers the modes share.

A mode is one class behind :class:`FlightMode`: ``refusal()`` says why it cannot be
entered now ('' if it can), ``enter()``/``exit()`` run on changes, ``update(dt)`` writes
setpoints at the slow-loop rate while armed.  Numbers follow ArduCopter's modes so ground
stations show the right names.
"""
from __future__ import annotations

import math
from enum import IntEnum

import numpy as np

from autopilot.copter.api import CopterApi
from autopilot.copter.navigation import Leg
from autopilot.layout import S_POS, S_VEL

STICK_DEADZONE = 0.1
TRACK_MIN_SPEED_M_S = 0.5  # below this target speed the track scaler leaves the target alone
TRACK_JERK_M_S3 = 2.0      # the legs' jerk limit (navigation.Leg), for the track scaler's time constant
STOP_ACCEL_M_S2 = 2.5


class Mode(IntEnum):
    """ArduCopter flight-mode numbers (custom_mode in HEARTBEAT)."""

    STABILIZE = 0
    ALT_HOLD = 2
    AUTO = 3
    GUIDED = 4
    LOITER = 5
    RTL = 6
    LAND = 9
    BRAKE = 17


class FlightMode:
    number: Mode = Mode.STABILIZE
    requires_position = False
    manual_throttle = False

    def __init__(self, ap: CopterApi) -> None:
        self.ap = ap
        self.t = ap.targets
        self.params = ap.params

    # -- interface -------------------------------------------------------
    def refusal(self) -> str:
        if self.requires_position and not self.ap.position_ok:
            return "requires position"          # Copter::set_mode's words
        return ""

    def refusal_text(self, reason: str) -> str:
        """How Copter::mode_change_failed words ``reason`` (a refusal of this mode)."""
        return reason

    def allows_arming(self) -> bool:
        return True

    def enter(self) -> None:
        pass

    def exit(self) -> None:
        pass

    def update(self, dt: float) -> None:
        raise NotImplementedError

    def update_disarmed(self, dt: float) -> None:
        """Keep targets sane while disarmed (so arming starts from a clean state)."""
        self.t.angles(0.0, 0.0)
        self.t.throttle(0.0)
        self.t.yaw(self.ap.euler[2])

    def on_landed(self) -> None:
        """The land detector fired while this mode flew."""

    def on_ekf_reset(self, delta_ned: np.ndarray) -> None:
        """The estimate jumped by ``delta_ned`` (m, an EKF position/height reset).  A
        point held where the vehicle is moves with it, so the vehicle stays where it is
        (as ArduPilot's position controller shifts its target); places -- waypoints,
        home, a commanded target -- stay where they are.  Here: a landing's hold point."""
        lander = getattr(self, "lander", None)
        if lander is not None:
            lander.target_ne = lander.target_ne + delta_ned[0:2]

    def change_speed(self, speed_type: float, speed_m_s: float) -> None:
        """DO_CHANGE_SPEED / MAV_CMD_DO_CHANGE_SPEED (only navigation modes act on it)."""

    def start_takeoff(self, alt_m: float) -> None:
        raise RuntimeError(f"{self.number.name} cannot take off")

    # -- what mission do/condition commands ask of a navigating mode (AUTO overrides) --
    is_auto = False

    def set_fixed_yaw(self, angle_deg: float, rate_dps: float, direction: float, relative: bool) -> None:
        """CONDITION_YAW: turn to a heading."""

    def fixed_yaw_reached(self) -> bool:
        return True

    def set_roi(self, loc, vehicle_yaws: bool) -> None:
        """Region of interest (None: off); ``vehicle_yaws`` when the gimbal cannot pan."""

    def set_roi_next_waypoint(self, yaw_offset_deg: float, vehicle_yaws: bool) -> None:
        """Look toward the next waypoint, turned by ``yaw_offset_deg``."""

    def wp_distance_m(self) -> float:
        """Horizontal distance to the navigation command's destination."""
        return 0.0

    def next_wp_location(self):
        """The destination being flown to (autopilot.location.Location), or None."""
        return None

    def pause(self) -> bool:
        """DO_PAUSE_CONTINUE: stop on the path (True if this mode can)."""
        return False

    def resume(self) -> bool:
        return False

    # -- pilot input -----------------------------------------------------
    def pilot_lean(self) -> tuple[float, float]:
        amax = math.radians(self.params["ANGLE_MAX"] / 100.0)
        return self.ap.pilot.roll * amax, self.ap.pilot.pitch * amax

    def pilot_yaw_rate(self) -> float:
        return self.ap.pilot.yaw * math.radians(self.params["ATC_RATE_Y_MAX"])

    def pilot_climb_rate(self) -> float:
        """Down-positive climb demand from the throttle stick (centre +-10 % holds)."""
        up = self.ap.param_m("PILOT_SPEED_UP")
        dn = self.ap.param_m("PILOT_SPEED_DN") or up
        thr = self.ap.pilot.throttle
        if thr > 0.5 + STICK_DEADZONE:
            return -up * (thr - 0.5 - STICK_DEADZONE) / (0.5 - STICK_DEADZONE)
        if thr < 0.5 - STICK_DEADZONE:
            return dn * (0.5 - STICK_DEADZONE - thr) / (0.5 - STICK_DEADZONE)
        return 0.0

    # -- shared helpers ------------------------------------------------------
    def nav_limits(self, speed_xy: float | None = None) -> None:
        ap = self.ap
        self.t.limits(speed_xy if speed_xy is not None else ap.param_m("WPNAV_SPEED"),
                      ap.param_m("WPNAV_SPEED_UP"), ap.param_m("WPNAV_SPEED_DN"),
                      ap.param_m("WPNAV_ACCEL"))

    def stopping_point(self) -> np.ndarray:
        """Where the vehicle stops if it decelerates now (horizontal), current height."""
        p = self.ap.position_ned
        v = self.ap.velocity_ned
        speed = math.hypot(v[0], v[1])
        if speed > 0.01:
            d = speed / (2.0 * STOP_ACCEL_M_S2)
            p[0:2] += v[0:2] / speed * d
        return p

    def make_leg(self, origin, dest, speed_xy: float | None = None, end_speed: float = 0.0,
                 start_speed: float = 0.0) -> Leg:
        ap = self.ap
        return Leg(np.asarray(origin, float), np.asarray(dest, float),
                   speed_xy if speed_xy is not None else ap.param_m("WPNAV_SPEED"),
                   ap.param_m("WPNAV_SPEED_UP"), ap.param_m("WPNAV_SPEED_DN"),
                   ap.param_m("WPNAV_ACCEL"), end_speed, start_speed)

    def climb_from_here(self, alt_d: float) -> Leg:
        """The takeoff climb from where the vehicle is, straight up to ``alt_d`` (NED down,
        m; never a descent), its target starting at the vehicle's present climb rate -- the
        vertical loop continues from what the ground ramp left it doing, as
        AC_PosControl::init_z_controller starts from the current velocity (a target starting
        at rest under a vehicle already rising would cut its thrust at the handover)."""
        here = self.ap.position_ned
        climb_m_s = max(0.0, -float(self.ap.velocity_ned[2]))
        return self.make_leg(here, np.array([here[0], here[1], min(alt_d, here[2])]),
                             start_speed=climb_m_s)

    def track_scaler(self, segment, dt: float) -> float:
        """How fast the target may move along ``segment`` (a Leg or an Arc), 0..1, as
        ArduPilot AC_WPNav's ``track_scaler_dt``: ``0.05 + (v_track - Kp e_track) / v_target``
        -- the vehicle's speed along the target's direction, less the position P term of
        how far the target is ahead, over the target's speed -- smoothed with the time
        constant accel / jerk.  A vehicle that falls behind (a headwind beyond its speed, a
        failed motor) is waited for instead of left behind while the target runs on to the
        waypoint.  It slows the target's time only; the velocity feed-forward stays.
        Horizontal, and only while the target moves faster than ``TRACK_MIN_SPEED_M_S``: a
        slow target cannot run away, and the ratio would amplify small errors at the ends
        of the legs (and on vertical legs, whose climb the altitude loop tracks)."""
        pn, pe, vn, ve = segment.target_ne()
        speed = math.hypot(vn, ve)
        raw = 1.0
        if speed > TRACK_MIN_SPEED_M_S:
            st = self.ap.st                       # the estimate (float reads: 50 Hz path)
            dn, de = vn / speed, ve / speed
            error = (pn - st[S_POS]) * dn + (pe - st[S_POS + 1]) * de
            along = st[S_VEL] * dn + st[S_VEL + 1] * de
            raw = min(1.0, max(0.0, 0.05 + (along - self.params["PSC_POSXY_P"] * error) / speed))
        tc = self.params["WPNAV_ACCEL"] * 0.01 / TRACK_JERK_M_S3
        segment.pace += (raw - segment.pace) * min(1.0, dt / tc)
        return segment.pace

    def fly_leg(self, leg: Leg, dt: float, face_along: bool = True) -> None:
        """Advance a leg's target (at the pace the vehicle keeps, :meth:`track_scaler`)
        and hand it to the position controller."""
        leg.step(dt * self.track_scaler(leg, dt))
        pos, vel, acc = leg.target()
        if leg.done and leg.end_speed_m_s == 0.0:
            vel = np.zeros(3)
            acc = np.zeros(3)
        self.t.position(pos, vel, acc)
        horiz = leg.dest[0:2] - leg.origin[0:2]
        if face_along and self.params["WP_YAW_BEHAVIOR"] == 1 and np.hypot(*horiz) > 2.0:
            self.t.yaw(math.atan2(horiz[1], horiz[0]))

    def land_rate(self) -> float:
        """Descent rate (down +): LAND_SPEED low, LAND_SPEED_HIGH/WPNAV_SPEED_DN above LAND_ALT_LOW."""
        ap = self.ap
        if ap.altitude_above_home_m > ap.param_m("LAND_ALT_LOW"):
            return ap.param_m("LAND_SPEED_HIGH") or ap.param_m("WPNAV_SPEED_DN")
        return ap.param_m("LAND_SPEED")
