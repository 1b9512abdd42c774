"""Writing setpoints for the fast loop: the small vocabulary flight modes speak.

Each method sets one complete control configuration (horizontal, vertical and yaw
control with their targets) in the ``sp`` array, stamped with the estimator time so the
fast loop can move a position target along its velocity feed-forward between updates.
"""
from __future__ import annotations

import math

import numpy as np

from autopilot.layout import (H_ANGLE, H_POSITION, H_QUATERNION, H_VELOCITY, S_TIME, SP_ACC,
                              SP_ACCEL_XY, SP_H_MODE, SP_PITCH, SP_POS, SP_Q, SP_ROLL, SP_SPEED_DN,
                              SP_SPEED_UP, SP_SPEED_XY, SP_T, SP_THROTTLE, SP_V_MODE, SP_VEL,
                              SP_YAW, SP_YAW_MODE, SP_YAW_RATE, V_ALTITUDE, V_CLIMB_RATE,
                              V_THROTTLE, YAW_ANGLE, YAW_RATE)


class Targets:
    """Setpoint writer bound to the fast-loop arrays ``st`` (for time) and ``sp``."""

    def __init__(self, st: np.ndarray, sp: np.ndarray) -> None:
        self.st = st
        self.sp = sp

    def limits(self, speed_xy: float, speed_up: float, speed_dn: float, accel_xy: float) -> None:
        sp = self.sp
        sp[SP_SPEED_XY], sp[SP_SPEED_UP], sp[SP_SPEED_DN], sp[SP_ACCEL_XY] = speed_xy, speed_up, speed_dn, accel_xy

    def _stamp(self) -> None:
        self.sp[SP_T] = self.st[S_TIME]

    def yaw(self, heading_rad: float | None = None, rate_rad_s: float = 0.0) -> None:
        """Hold a heading (``heading_rad``) or turn at ``rate_rad_s``."""
        if heading_rad is None:
            self.sp[SP_YAW_MODE] = YAW_RATE
            self.sp[SP_YAW_RATE] = rate_rad_s
        else:
            self.sp[SP_YAW_MODE] = YAW_ANGLE
            self.sp[SP_YAW] = (heading_rad + math.pi) % (2 * math.pi) - math.pi

    def position(self, pos_ned, vel_ned=(0.0, 0.0, 0.0), acc_ned=(0.0, 0.0, 0.0)) -> None:
        """3-D position target with velocity/acceleration feed-forward."""
        sp = self.sp
        sp[SP_H_MODE] = H_POSITION
        sp[SP_V_MODE] = V_ALTITUDE
        sp[SP_POS:SP_POS + 3] = pos_ned
        sp[SP_VEL:SP_VEL + 3] = vel_ned
        sp[SP_ACC:SP_ACC + 3] = acc_ned
        self._stamp()

    def horizontal_position(self, pos_ne, vel_ne=(0.0, 0.0), acc_ne=(0.0, 0.0)) -> None:
        sp = self.sp
        sp[SP_H_MODE] = H_POSITION
        sp[SP_POS:SP_POS + 2] = pos_ne
        sp[SP_VEL:SP_VEL + 2] = vel_ne
        sp[SP_ACC:SP_ACC + 2] = acc_ne
        self._stamp()

    def horizontal_velocity(self, vel_ne, acc_ne=(0.0, 0.0)) -> None:
        sp = self.sp
        sp[SP_H_MODE] = H_VELOCITY
        sp[SP_VEL:SP_VEL + 2] = vel_ne
        sp[SP_ACC:SP_ACC + 2] = acc_ne

    def angles(self, roll_rad: float, pitch_rad: float) -> None:
        self.sp[SP_H_MODE] = H_ANGLE
        self.sp[SP_ROLL] = roll_rad
        self.sp[SP_PITCH] = pitch_rad

    def quaternion(self, q) -> None:
        self.sp[SP_H_MODE] = H_QUATERNION
        self.sp[SP_Q:SP_Q + 4] = q

    def altitude(self, pd_m: float, vd_m_s: float = 0.0) -> None:
        """Height target as NED down coordinate, with climb feed-forward (down +)."""
        sp = self.sp
        sp[SP_V_MODE] = V_ALTITUDE
        sp[SP_POS + 2] = pd_m
        sp[SP_VEL + 2] = vd_m_s
        self._stamp()

    def climb_rate(self, vd_m_s: float) -> None:
        self.sp[SP_V_MODE] = V_CLIMB_RATE
        self.sp[SP_VEL + 2] = vd_m_s

    def throttle(self, thrust_fraction: float) -> None:
        self.sp[SP_V_MODE] = V_THROTTLE
        self.sp[SP_THROTTLE] = thrust_fraction
