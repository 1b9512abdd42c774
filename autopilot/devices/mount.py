"""The gimbal controller (ArduPilot's AP_Mount, servo type): where the camera should look,
and the joint angles that make a stabilised gimbal look there.

Modes follow MAV_MOUNT_MODE: retract and neutral (fixed body-frame angles), MAVLink
targeting (angles or rates from DO_MOUNT_CONTROL / DO_GIMBAL_MANAGER_PITCHYAW), RC
targeting (no sticks are mapped here: level, straight ahead), GPS point (a region of
interest, or the next waypoint with offsets) and home.  Pitch and roll targets are earth
frame (the camera stays level while the vehicle leans); yaw is body frame unless locked
to the earth.  Each slow-loop update turns the target into body-relative joint angles
(roll, pitch, yaw) with the *estimated* attitude, clamped to the MNT1_* ranges: the
simulated gimbal (``vehicles.gimbal``) slews its joints toward them.  A gimbal whose yaw
range is empty cannot pan: the vehicle turns instead (ArduCopter's AutoYaw ROI).
"""
from __future__ import annotations

import math

import numpy as np

from autopilot.location import Location

DEG = math.pi / 180.0


def dcm_321(roll: float, pitch: float, yaw: float) -> tuple[tuple[float, ...], ...]:
    """Rotation body -> earth of 3-2-1 Euler angles (rad), rows (plain floats: this runs
    every slow-loop tick, where NumPy's per-call cost would dominate a 3x3)."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    return ((cp * cy, sr * sp * cy - cr * sy, cr * sp * cy + sr * sy),
            (cp * sy, sr * sp * sy + cr * cy, cr * sp * sy - sr * cy),
            (-sp, sr * cp, cr * cp))


def relative_euler_321(body: tuple, camera: tuple) -> tuple[float, float, float]:
    """(roll, pitch, yaw) rad of body^T camera: the camera's attitude seen from the body."""
    def element(i: int, j: int) -> float:
        return body[0][i] * camera[0][j] + body[1][i] * camera[1][j] + body[2][i] * camera[2][j]
    return (math.atan2(element(2, 1), element(2, 2)), -math.asin(max(-1.0, min(1.0, element(2, 0)))),
            math.atan2(element(1, 0), element(0, 0)))


def look_angles(here: Location, target: Location) -> tuple[float, float]:
    """(pitch, yaw) rad, earth frame, of the line of sight from ``here`` to ``target``."""
    n, e, d = here.offset_ned(target)
    return math.atan2(-d, max(math.hypot(n, e), 1e-6)), math.atan2(e, n)


class Mount:
    RETRACT, NEUTRAL, MAVLINK_TARGETING, RC_TARGETING, GPS_POINT, SYSID_TARGET, HOME_LOCATION = range(7)

    def __init__(self, ap) -> None:
        self.ap = ap
        self.params = ap.params
        self.mode = int(self.params["MNT1_DEFLT_MODE"])
        self.angle_target = (0.0, 0.0, 0.0)     # roll, pitch, yaw rad
        self.yaw_earth_frame = False
        self.rate_target: tuple[float, float] | None = None      # pitch, yaw rad/s
        self.roi: Location | None = None
        self.wpnext_offset: tuple[float, float, float] | None = None   # pitch, roll, yaw rad
        self.joint_target_rad = np.zeros(3)    # roll, pitch, yaw of the joints, body relative

    @property
    def present(self) -> bool:
        return self.params["MNT1_TYPE"] != 0

    @property
    def has_pan_control(self) -> bool:
        return self.present and self.params["MNT1_YAW_MAX"] > self.params["MNT1_YAW_MIN"]

    # -- commands ------------------------------------------------------------------------
    def set_mode(self, mode: int) -> None:
        self.mode = int(mode)

    def set_mode_to_default(self) -> None:
        self.mode = int(self.params["MNT1_DEFLT_MODE"])
        self.roi = None
        self.wpnext_offset = None

    def set_angle_target(self, roll_deg: float, pitch_deg: float, yaw_deg: float,
                         earth_frame_yaw: bool) -> None:
        self.angle_target = (roll_deg * DEG, pitch_deg * DEG, yaw_deg * DEG)
        self.yaw_earth_frame = earth_frame_yaw
        self.rate_target = None
        self.mode = self.MAVLINK_TARGETING

    def set_rate_target(self, pitch_dps: float, yaw_dps: float, earth_frame_yaw: bool) -> None:
        self.rate_target = (pitch_dps * DEG, yaw_dps * DEG)
        self.yaw_earth_frame = earth_frame_yaw
        self.mode = self.MAVLINK_TARGETING

    def set_roi_target(self, loc: Location | None) -> None:
        """Look at ``loc``; None clears the region of interest (back to the default mode)."""
        self.wpnext_offset = None
        if loc is None:
            if self.mode == self.GPS_POINT:
                self.set_mode_to_default()
            self.roi = None
            return
        self.roi = loc
        self.mode = self.GPS_POINT

    def set_roi_next_waypoint(self, pitch_deg: float, roll_deg: float, yaw_deg: float) -> None:
        self.roi = None
        self.wpnext_offset = (pitch_deg * DEG, roll_deg * DEG, yaw_deg * DEG)
        self.mode = self.GPS_POINT

    # -- loop ----------------------------------------------------------------------------
    def earth_target(self, dt: float) -> tuple[float, float, float | None, float]:
        """(roll, pitch, earth yaw or None, body yaw) the camera should have now."""
        ap = self.ap
        if self.mode in (self.RETRACT, self.NEUTRAL):
            return 0.0, 0.0, None, 0.0
        if self.mode == self.MAVLINK_TARGETING:
            if self.rate_target is not None:
                r, p, y = self.angle_target
                self.angle_target = (r, p + self.rate_target[0] * dt, y + self.rate_target[1] * dt)
            r, p, y = self.angle_target
            return r, p, (y if self.yaw_earth_frame else None), (0.0 if self.yaw_earth_frame else y)
        target = None
        if self.mode == self.GPS_POINT:
            target = self.roi if self.wpnext_offset is None else ap.mode_obj.next_wp_location()
        elif self.mode == self.HOME_LOCATION:
            target = ap.home
        here = ap.location if target is not None else None
        if here is None:
            return 0.0, 0.0, None, 0.0
        pitch, yaw = look_angles(here, target)
        if self.wpnext_offset is not None:
            dp, dr, dy = self.wpnext_offset
            return dr, pitch + dp, yaw + dy, 0.0
        return 0.0, pitch, yaw, 0.0

    def update(self, dt: float) -> None:
        if not self.present:
            return
        roll_ef, pitch_ef, yaw_ef, yaw_bf = self.earth_target(dt)
        v_roll, v_pitch, v_yaw = self.ap.euler
        cam_yaw = yaw_ef if yaw_ef is not None else v_yaw + yaw_bf
        j_roll, j_pitch, j_yaw = relative_euler_321(dcm_321(v_roll, v_pitch, v_yaw),
                                                    dcm_321(roll_ef, pitch_ef, cam_yaw))
        prm = self.params
        self.joint_target_rad[:] = (
            min(max(j_roll, prm["MNT1_ROLL_MIN"] * DEG), prm["MNT1_ROLL_MAX"] * DEG),
            min(max(j_pitch, prm["MNT1_PITCH_MIN"] * DEG), prm["MNT1_PITCH_MAX"] * DEG),
            min(max(j_yaw, prm["MNT1_YAW_MIN"] * DEG), prm["MNT1_YAW_MAX"] * DEG))
