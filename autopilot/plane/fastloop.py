"""The plane's 400 Hz fast loop: estimator -> navigation (L1) -> TECS -> roll/pitch/yaw
controllers -> servo pulses, one kernel.

Flight modes (Python, 50 Hz) write what they want into ``psp`` (autopilot.plane.layout):
a navigation target (leg, loiter circle, heading, or a bank angle), a height and airspeed
for TECS (or a pitch and throttle), and the phase flags (wings level, on the wheels,
flare).  The kernel writes the servo outputs into ``pst[PS_OUT:]`` (ArduPlane's sense)
and their pulses into ``pst[PS_PWM:]`` in ArduPlane's channel order: 1 aileron,
2 elevator, 3 throttle, 4 rudder.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from autopilot.ekf.filter import ekf_update_nb, write_estimate_nb
from autopilot.estimate import GRAVITY, euler_of_nb
from autopilot.layout import G_TRUTH, M_DT, M_IMU, S_BG, S_BA, S_POS, S_VEL
from autopilot.plane.attitude import (ground_steer_nb, pitch_control_nb, roll_control_nb,
                                      speed_scaler_nb, yaw_damper_nb)
from autopilot.plane.l1 import bank_of_nb, l1_loiter_nb, l1_waypoint_nb
from autopilot.plane.layout import (NAV_HEADING, NAV_LOITER, NAV_WAYPOINT, PG_PTCH_MAX,
                                    PG_PTCH_MIN, PG_PTCH_TRIM, PG_ROLL_LIMIT, PG_SERVO1_REV,
                                    PG_THR_SLEWRATE, PP_ARMED, PP_GROUND, PP_HEADING,
                                    PP_LEVEL, PP_LOITER_DIR, PP_MANUAL, PP_NAV, PP_NEXT, PP_PITCH, PP_PREV,
                                    PP_RADIUS, PP_RESET, PP_ROLL, PP_ROLL_LIM, PP_SPD, PP_THROTTLE, PP_YAW,
                                    PS_EAS, PS_NAV_BEARING, PS_NAV_PITCH, PS_NAV_ROLL, PS_OUT,
                                    PS_PITCH_DEM, PS_PTCH_I, PS_PWM, PS_RLL_I, PS_ROLL_DEM,
                                    PS_STEER_OUT, PS_T_INIT, PS_T_PITCH_DEM, PS_T_THR,
                                    PS_THR_SLEW, PS_XTRACK_I, PS_YAW_HP, SPD_NONE)
from autopilot.plane.tecs import tecs_reset_nb, tecs_update_nb

PWM_MID_US, PWM_HALF_US, PWM_MIN_US, PWM_RANGE_US = 1500.0, 500.0, 1000.0, 1000.0
CH_AILERON, CH_ELEVATOR, CH_THROTTLE, CH_RUDDER = 0, 1, 2, 3


@njit(cache=True)
def reset_plane_controllers_nb(pst: np.ndarray) -> None:
    pst[PS_RLL_I] = 0.0
    pst[PS_PTCH_I] = 0.0
    pst[PS_YAW_HP] = 0.0
    pst[PS_XTRACK_I] = 0.0
    pst[PS_T_INIT] = 0.0


@njit(cache=True)
def _heading_err(target: float, yaw: float) -> float:
    return (target - yaw + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def _navigate_nb(st, pst, pg, psp, pitch, yaw, dt) -> float:
    """The bank demand of the navigation target (rad)."""
    nav = int(psp[PP_NAV])
    pn, pe = st[S_POS], st[S_POS + 1]
    vn, ve = st[S_VEL], st[S_VEL + 1]
    if nav == NAV_WAYPOINT:
        acc = l1_waypoint_nb(pst, pg, pn, pe, vn, ve, psp[PP_PREV], psp[PP_PREV + 1],
                             psp[PP_NEXT], psp[PP_NEXT + 1], dt)
        return bank_of_nb(pg, acc, pitch)
    if nav == NAV_LOITER:
        acc = l1_loiter_nb(pst, pg, pn, pe, vn, ve, psp[PP_NEXT], psp[PP_NEXT + 1],
                           psp[PP_RADIUS], psp[PP_LOITER_DIR])
        return bank_of_nb(pg, acc, pitch)
    if nav == NAV_HEADING:
        pst[PS_NAV_BEARING] = psp[PP_HEADING]
        err = _heading_err(psp[PP_HEADING], yaw)
        speed = max(5.0, math.hypot(vn, ve))
        # a turn onto the heading at the L1 rate: a = 2 V^2 / L1 sin(err)
        return bank_of_nb(pg, speed * math.sin(max(-0.5 * math.pi, min(0.5 * math.pi, err))), pitch)
    lim = pg[PG_ROLL_LIMIT]
    return min(lim, max(-lim, psp[PP_ROLL]))


@njit(cache=True)
def _servo_pwm_nb(pst: np.ndarray, pg: np.ndarray) -> None:
    for ch in range(4):
        out = pst[PS_OUT + ch]
        rev = pg[PG_SERVO1_REV + ch] != 0.0
        if ch == CH_THROTTLE:
            pst[PS_PWM + ch] = PWM_MIN_US + PWM_RANGE_US * min(1.0, max(0.0, out))
        else:
            pst[PS_PWM + ch] = PWM_MID_US + PWM_HALF_US * (-out if rev else out)


@njit(cache=True)
def plane_fast_loop_nb(st: np.ndarray, g: np.ndarray, ms: np.ndarray, ekf: np.ndarray,
                       pst: np.ndarray, pg: np.ndarray, psp: np.ndarray) -> None:
    """One tick on the IMU sample in ``ms``; the estimator's arrays as the copter's."""
    dt = ms[M_DT]
    if g[G_TRUTH] == 0.0:
        ekf_update_nb(ekf, g, ms)
        write_estimate_nb(ekf, st)
    roll, pitch, yaw = euler_of_nb(st)
    p = ms[M_IMU] - st[S_BG]
    q = ms[M_IMU + 1] - st[S_BG + 1]
    r = ms[M_IMU + 2] - st[S_BG + 2]
    if psp[PP_RESET] != 0.0:
        reset_plane_controllers_nb(pst)
        psp[PP_RESET] = 0.0
    eas = pst[PS_EAS]
    scaler = speed_scaler_nb(pg, eas)
    # navigation
    roll_dem = _navigate_nb(st, pst, pg, psp, pitch, yaw, dt)
    if psp[PP_LEVEL] != 0.0:
        roll_dem = 0.0
    elif psp[PP_ROLL_LIM] > 0.0:
        roll_dem = min(psp[PP_ROLL_LIM], max(-psp[PP_ROLL_LIM], roll_dem))
    pst[PS_NAV_ROLL] = roll_dem
    # height and speed
    armed = psp[PP_ARMED] != 0.0
    if int(psp[PP_SPD]) != SPD_NONE:
        if pst[PS_T_INIT] == 0.0:
            tecs_reset_nb(pst, -st[S_POS + 2], eas, pitch, psp[PP_THROTTLE])
        accel_x = ms[M_IMU + 3] - st[S_BA] - GRAVITY * math.sin(pitch)
        tecs_update_nb(pst, pg, psp, -st[S_POS + 2], -st[S_VEL + 2], eas, accel_x, pitch, roll, dt)
        pitch_dem = pst[PS_T_PITCH_DEM]
        thr = pst[PS_T_THR]
    else:
        pst[PS_T_INIT] = 0.0
        pitch_dem = psp[PP_PITCH]
        thr = psp[PP_THROTTLE]
    pitch_dem = min(pg[PG_PTCH_MAX], max(pg[PG_PTCH_MIN], pitch_dem + pg[PG_PTCH_TRIM]))
    pst[PS_NAV_PITCH] = pitch_dem
    pst[PS_ROLL_DEM], pst[PS_PITCH_DEM] = roll_dem, pitch_dem
    # throttle slew (THR_SLEWRATE, %/s of full range)
    slew = pg[PG_THR_SLEWRATE] * dt
    if not armed:
        thr = 0.0
    elif slew > 0.0:
        thr = min(pst[PS_THR_SLEW] + slew, max(pst[PS_THR_SLEW] - slew, thr))
    pst[PS_THR_SLEW] = thr
    # attitude
    ail = roll_control_nb(pst, pg, roll_dem, roll, p, scaler, eas, dt, armed)
    elev = pitch_control_nb(pst, pg, pitch_dem, pitch, roll, q, r, scaler, eas, dt, armed)
    rud = yaw_damper_nb(pst, pg, roll, r, ail, scaler, eas, dt)
    if psp[PP_GROUND] != 0.0:
        gs = math.hypot(st[S_VEL], st[S_VEL + 1])
        rud = ground_steer_nb(pg, _heading_err(psp[PP_HEADING], yaw), r, gs)
    rud = min(1.0, max(-1.0, rud + psp[PP_YAW]))
    pst[PS_STEER_OUT] = rud
    if psp[PP_MANUAL] != 0.0:
        ail, elev, rud = psp[PP_ROLL], psp[PP_PITCH], psp[PP_YAW]
        reset_plane_controllers_nb(pst)
    pst[PS_OUT + CH_AILERON] = ail
    pst[PS_OUT + CH_ELEVATOR] = elev
    pst[PS_OUT + CH_THROTTLE] = thr
    pst[PS_OUT + CH_RUDDER] = rud
    _servo_pwm_nb(pst, pg)
