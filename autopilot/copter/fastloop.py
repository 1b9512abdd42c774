"""The 400 Hz fast loop: estimator -> position -> attitude -> rate -> mixer, one kernel.

Flight modes (Python, slower) write setpoints into ``sp``; this kernel runs every IMU
sample and produces motor commands in ``st[S_MOTOR:]``.  Like ArduPilot's fast loop it
does not depend on anything outside the arrays it is given.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from autopilot.copter.control import (attitude_control_nb, position_xy_nb, position_z_nb,
                               rate_control_nb)
from autopilot.estimator import estimator_update_nb, euler_of_nb
from autopilot.layout import (G_GYRO_FILTER, G_THR_MIX_MIN, G_TRUTH, H_POSITION, H_QUATERNION,
                              H_VELOCITY, M_BATT_V, M_DT, M_IMU, S_BG, S_EUL_TGT, S_GYROF,
                              S_RATE_DF, S_RATE_EPREV,
                              S_RATE_I, S_SH_EUL, S_SH_RATE, S_THRUST, S_TORQUE, S_VEL_I,
                              S_VOLT_F, SP_H_MODE, SP_PITCH, SP_Q, SP_RESET, SP_ROLL, SP_SPOOL,
                              SP_LANDING, SP_V_MODE, SP_YAW, SP_YAW_MODE, SP_YAW_RATE,
                              SPOOL_THROTTLE_UNLIMITED)
from autopilot.copter.mixer import mix_nb

LAND_ANGLE_ERROR_RAD = math.radians(30.0)    # Copter's LAND_CHECK_ANGLE_ERROR_DEG


@njit(cache=True)
def reset_controllers_nb(st: np.ndarray) -> None:
    """Zero integrators and align the shaped attitude target with the estimate."""
    roll, pitch, yaw = euler_of_nb(st)
    for a in range(3):
        st[S_RATE_I + a] = 0.0
        st[S_RATE_DF + a] = 0.0
        st[S_RATE_EPREV + a] = 0.0
        st[S_VEL_I + a] = 0.0
        st[S_SH_RATE + a] = 0.0
        st[S_TORQUE + a] = 0.0
    st[S_SH_EUL], st[S_SH_EUL + 1], st[S_SH_EUL + 2] = roll, pitch, yaw


@njit(cache=True)
def fast_loop_nb(st: np.ndarray, g: np.ndarray, sp: np.ndarray, ms: np.ndarray,
                 hist: np.ndarray, mix: np.ndarray) -> None:
    """One autopilot tick on the IMU sample in ``ms`` (see autopilot.layout)."""
    dt = ms[M_DT]
    if st[S_VOLT_F] <= 0.0:
        st[S_VOLT_F] = ms[M_BATT_V]
    st[S_VOLT_F] += (ms[M_BATT_V] - st[S_VOLT_F]) * min(1.0, dt / 0.5)
    if g[G_TRUTH] == 0.0:
        estimator_update_nb(st, g, ms, hist)
    fc = g[G_GYRO_FILTER]
    alpha = 1.0 if fc <= 0.0 else dt / (dt + 1.0 / (2.0 * math.pi * fc))
    for a in range(3):
        st[S_GYROF + a] += alpha * (ms[M_IMU + a] - st[S_BG + a] - st[S_GYROF + a])
    spool = int(sp[SP_SPOOL])
    if sp[SP_RESET] != 0.0 or spool != SPOOL_THROTTLE_UNLIMITED:
        reset_controllers_nb(st)
        sp[SP_RESET] = 0.0
    if spool != SPOOL_THROTTLE_UNLIMITED:
        mix_nb(st, g, mix, 0.0, 0.0, 0.0, 0.0, spool, dt, 1.0)      # all arguments: one signature, one compile
        return
    h_mode = int(sp[SP_H_MODE])
    if h_mode == H_POSITION or h_mode == H_VELOCITY:
        roll_t, pitch_t = position_xy_nb(st, g, sp, h_mode, dt)
    elif h_mode == H_QUATERNION:
        w, x, y, z = sp[SP_Q], sp[SP_Q + 1], sp[SP_Q + 2], sp[SP_Q + 3]
        roll_t = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
        pitch_t = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - x * z))))
        sp[SP_YAW] = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    else:
        roll_t, pitch_t = sp[SP_ROLL], sp[SP_PITCH]
    position_z_nb(st, g, sp, int(sp[SP_V_MODE]), dt)
    attitude_control_nb(st, g, roll_t, pitch_t, sp[SP_YAW], sp[SP_YAW_RATE], int(sp[SP_YAW_MODE]),
                        h_mode != H_POSITION and h_mode != H_VELOCITY, dt)
    rate_control_nb(st, g, dt)
    # throttle mix (Copter::update_throttle_mix): at its minimum while landing, unless the
    # attitude is far (> 30 deg) from its target -- attitude first then, as in flight
    thr_mix = 1.0
    if sp[SP_LANDING] != 0.0:
        r_e, p_e, _ = euler_of_nb(st)
        if max(abs(r_e - st[S_EUL_TGT]), abs(p_e - st[S_EUL_TGT + 1])) < LAND_ANGLE_ERROR_RAD:
            thr_mix = g[G_THR_MIX_MIN]
    mix_nb(st, g, mix, st[S_THRUST], st[S_TORQUE], st[S_TORQUE + 1], st[S_TORQUE + 2], spool, dt,
           thr_mix)
