"""Where AUTO points the nose (ArduCopter's AutoYaw): hold, the default of WP_YAW_BEHAVIOR
(face along the path), a region of interest, the next waypoint with an offset, a fixed
heading from CONDITION_YAW (slewed at its rate), or the centre of a circle.

Navigation commands pick the mode they start with (takeoff and landing hold, a circle
faces its centre, a waypoint resets a fixed heading to the default unless WP_YAW_BEHAVIOR
is 0); a region of interest stays until DO_SET_ROI_NONE.  ``heading()`` is asked every
update with the direction the path runs, and answers the heading to command, or None to
leave the yaw target as it is.
"""
from __future__ import annotations

import math
from enum import Enum

import numpy as np

DEFAULT_SLEW_DEG_S = 60.0      # ATC_SLEW_YAW default (6000 cdeg/s): CONDITION_YAW at rate 0
REACHED_DEG = 2.0              # AutoYaw::reached_fixed_yaw_target: within 2 degrees
ROI_MIN_DIST_M = 1.0           # closer than this to the ROI the heading is held
WPNEXT_NEAR_M = 5.0            # closer than this to the next waypoint its bearing swings round
                               # (a pass-through corner): the path's direction takes over
TRACK_MIN_SPEED_M_S = 0.5      # below this the path's direction is not trusted


def wrap_pi(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class YawMode(Enum):
    HOLD = "hold"
    DEFAULT = "default"
    ROI = "roi"
    WPNEXT = "wpnext"
    FIXED = "fixed"
    CIRCLE = "circle"


class AutoYaw:
    def __init__(self, ap) -> None:
        self.ap = ap
        self.mode = YawMode.DEFAULT
        self.roi_ned: np.ndarray | None = None
        self.offset_rad = 0.0                  # WPNEXT yaw offset
        self.center_ned: np.ndarray | None = None
        self.fixed_rad = 0.0                   # the heading a fixed target slews from ...
        self.fixed_left_rad = 0.0              # ... and how much of the turn is left
        self.fixed_rate_rad_s = math.radians(DEFAULT_SLEW_DEG_S)

    # -- choosing ----------------------------------------------------------------------------
    def set_mode_to_default(self) -> None:
        """What a new waypoint does: back to WP_YAW_BEHAVIOR, keeping an ROI (and a fixed
        heading when WP_YAW_BEHAVIOR is 0), as ModeAuto::wp_start."""
        if self.mode in (YawMode.ROI, YawMode.WPNEXT):
            return
        if self.mode == YawMode.FIXED and self.ap.params["WP_YAW_BEHAVIOR"] == 0:
            return
        self.mode = YawMode.DEFAULT

    def hold(self) -> None:
        if self.mode not in (YawMode.ROI, YawMode.WPNEXT):
            self.mode = YawMode.HOLD

    def face_center(self, center_ned) -> None:
        self.center_ned = np.asarray(center_ned, float)
        if self.mode not in (YawMode.ROI, YawMode.WPNEXT):
            self.mode = YawMode.CIRCLE

    def set_roi(self, roi_ned) -> None:
        if roi_ned is None:
            self.roi_ned = None
            if self.mode in (YawMode.ROI, YawMode.WPNEXT):
                self.mode = YawMode.DEFAULT
            return
        self.roi_ned = np.asarray(roi_ned, float)
        self.mode = YawMode.ROI

    def set_wpnext(self, offset_deg: float) -> None:
        self.offset_rad = math.radians(offset_deg)
        self.mode = YawMode.WPNEXT

    def set_fixed(self, angle_deg: float, rate_dps: float, direction: float, relative: bool) -> None:
        """AutoYaw::set_fixed_yaw: relative turns by the angle in ``direction`` (-1 ccw,
        else cw); absolute turns to it, the way ``direction`` says when it is given."""
        current = self.ap.euler[2] if self.mode != YawMode.FIXED else self.fixed_rad + self.fixed_left_rad
        angle = math.radians(angle_deg)
        if relative:
            left = angle * (-1.0 if direction < 0 else 1.0)
        else:
            left = wrap_pi(angle - current)
            if direction < 0 and left > 0:
                left -= 2 * math.pi
            elif direction > 0 and left < 0:
                left += 2 * math.pi
        self.fixed_rad, self.fixed_left_rad = current, left
        self.fixed_rate_rad_s = math.radians(rate_dps if rate_dps > 0 else DEFAULT_SLEW_DEG_S)
        self.mode = YawMode.FIXED

    def fixed_reached(self) -> bool:
        if self.mode != YawMode.FIXED:
            self.mode = YawMode.FIXED          # verify_yaw re-asserts it (a waypoint may have reset it)
        return self.fixed_left_rad == 0.0 and \
            abs(wrap_pi(self.ap.euler[2] - self.fixed_rad)) <= math.radians(REACHED_DEG)

    # -- every update -------------------------------------------------------------------------
    def heading(self, dt: float, track_dir, destination_ned=None) -> float | None:
        """The heading to command (rad) given the path's direction ``track_dir`` (NED vector
        or None) and the destination flown to; None leaves the yaw target alone."""
        here = self.ap.position_ned
        if self.mode == YawMode.FIXED:
            step = math.copysign(min(abs(self.fixed_left_rad), self.fixed_rate_rad_s * dt), self.fixed_left_rad)
            self.fixed_rad = wrap_pi(self.fixed_rad + step)
            self.fixed_left_rad -= step
            if abs(self.fixed_left_rad) < 1e-9:
                self.fixed_left_rad = 0.0
            return self.fixed_rad
        if self.mode == YawMode.ROI and self.roi_ned is not None:
            return _bearing(here, self.roi_ned)
        if self.mode == YawMode.WPNEXT and destination_ned is not None:
            far = float(np.hypot(*(np.asarray(destination_ned)[0:2] - here[0:2]))) > WPNEXT_NEAR_M
            b = _bearing(here, destination_ned) if far or track_dir is None else \
                math.atan2(track_dir[1], track_dir[0])
            return None if b is None else b + self.offset_rad
        if self.mode == YawMode.CIRCLE and self.center_ned is not None:
            return _bearing(here, self.center_ned)
        if self.mode == YawMode.DEFAULT and self.ap.params["WP_YAW_BEHAVIOR"] != 0 and track_dir is not None:
            return math.atan2(track_dir[1], track_dir[0])
        return None


def _bearing(here, there) -> float | None:
    d = np.asarray(there, float)[0:2] - np.asarray(here, float)[0:2]
    return math.atan2(d[1], d[0]) if float(np.hypot(*d)) > ROI_MIN_DIST_M else None
