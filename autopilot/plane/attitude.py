"""Roll, pitch and yaw controllers (ArduPlane's APM_Control: AP_RollController,
AP_PitchController, AP_YawController), and ground steering.

Angle error -> rate demand (``err / TCONST``, limited by RMAX) -> rate PID with
feed-forward, in ArduPlane's units: the output is in degrees of a +-45 deg servo throw,
``scaler^2 (P e + I int e + D de/dt) + FF rate_dem scaler`` with ``e`` in deg/s and the
airspeed scaler ``SCALING_SPEED / EAS`` (clipped 0.5..2), so the loop gain stays put as
the dynamic pressure changes.  Turn coordination adds the pitch rate a level turn needs,
``cos(theta) (g/V) tan(phi) sin(phi) PTCH2SRV_RLL``; the yaw damper holds the yaw rate a
coordinated turn has, ``(g/V) sin(phi)``, and mixes KFF_RDDRMIX of the aileron into the
rudder.  Outputs are normalised -1..1 in ArduPlane's sense (right roll, nose up, nose
right positive).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from autopilot.estimate import GRAVITY
from autopilot.plane.layout import (PG_PTCH_D, PG_PTCH_FF, PG_PTCH_I, PG_PTCH_IMAX, PG_PTCH_P,
                                    PG_PTCH_RLL, PG_PTCH_RMAX_DN, PG_PTCH_RMAX_UP, PG_PTCH_TCONST,
                                    PG_RDDRMIX, PG_RLL_D, PG_RLL_FF, PG_RLL_I, PG_RLL_IMAX,
                                    PG_RLL_P, PG_RLL_RMAX, PG_RLL_TCONST, PG_SCALING_SPEED,
                                    PG_STEER_P, PG_STEER_TCONST, PG_YAW_DAMP, PG_YAW_RLL,
                                    PS_PTCH_DPREV, PS_PTCH_I, PS_RATE_DEM, PS_RLL_DPREV, PS_RLL_I,
                                    PS_YAW_HP, PS_YAW_RPREV)

RAD2DEG = 180.0 / math.pi
SERVO_THROW_DEG = 45.0          # ArduPilot's +-4500 centidegree servo range
SCALER_MIN, SCALER_MAX = 0.5, 2.0
MIN_INTEGRATE_SPEED_M_S = 5.0   # below this the rate integrators hold (on the ground)
YAW_HP_TC_S = 5.0               # the yaw damper's washout (AP_YawController's 0.2 Hz)
COORD_ROLL_MAX = math.radians(80.0)


@njit(cache=True)
def speed_scaler_nb(pg: np.ndarray, eas: float) -> float:
    """ArduPlane's get_speed_scaler: SCALING_SPEED / airspeed, clipped to 0.5..2."""
    if eas < 1.0:
        return SCALER_MAX
    return min(SCALER_MAX, max(SCALER_MIN, pg[PG_SCALING_SPEED] / eas))


@njit(cache=True)
def _rate_pid_nb(pst, i_slot, d_slot, desired, actual, scaler, kp, ki, kd, kff, imax, dt, integrate):
    """One rate loop in ArduPlane's units; returns the normalised output -1..1."""
    err = (desired - actual) * RAD2DEG
    derr = 0.0 if dt <= 0.0 else (err - pst[d_slot]) / dt
    pst[d_slot] = err
    s2 = scaler * scaler
    if integrate and ki > 0.0:
        i_new = pst[i_slot] + ki * err * s2 * dt
        lim = imax * SERVO_THROW_DEG
        pst[i_slot] = min(lim, max(-lim, i_new))
    out = s2 * (kp * err + kd * derr) + pst[i_slot] + kff * desired * RAD2DEG * scaler
    return min(1.0, max(-1.0, out / SERVO_THROW_DEG))


@njit(cache=True)
def roll_control_nb(pst, pg, roll_dem, roll, p, scaler, eas, dt, integrate) -> float:
    """Aileron (normalised) for a bank demand (rad); ``p`` the body roll rate."""
    rate = (roll_dem - roll) / pg[PG_RLL_TCONST]
    rmax = pg[PG_RLL_RMAX]
    if rmax > 0.0:
        rate = min(rmax, max(-rmax, rate))
    pst[PS_RATE_DEM] = rate
    return _rate_pid_nb(pst, PS_RLL_I, PS_RLL_DPREV, rate, p, scaler, pg[PG_RLL_P], pg[PG_RLL_I],
                        pg[PG_RLL_D], pg[PG_RLL_FF], pg[PG_RLL_IMAX], dt,
                        integrate and eas > MIN_INTEGRATE_SPEED_M_S)


@njit(cache=True)
def pitch_control_nb(pst, pg, pitch_dem, pitch, roll, q, r, scaler, eas, dt, integrate) -> float:
    """Elevator (normalised, nose up positive) for a pitch demand (rad), with the turn
    coordination rate; ``q``, ``r`` body pitch and yaw rates."""
    v = max(eas, 5.0)
    phi = min(COORD_ROLL_MAX, max(-COORD_ROLL_MAX, roll))
    offset = math.cos(pitch) * abs(GRAVITY / v * math.tan(phi) * math.sin(phi)) * pg[PG_PTCH_RLL]
    rate = (pitch_dem - pitch) / pg[PG_PTCH_TCONST]
    up, dn = pg[PG_PTCH_RMAX_UP], pg[PG_PTCH_RMAX_DN]
    if up > 0.0 and rate > up:
        rate = up
    if dn > 0.0 and rate < -dn:
        rate = -dn
    rate += offset
    pst[PS_RATE_DEM + 1] = rate
    # the body pitch rate of a banked turn is q cos(phi) + r sin(phi) about the level axis
    actual = q * math.cos(roll) + r * math.sin(roll)
    return _rate_pid_nb(pst, PS_PTCH_I, PS_PTCH_DPREV, rate, actual, scaler, pg[PG_PTCH_P],
                        pg[PG_PTCH_I], pg[PG_PTCH_D], pg[PG_PTCH_FF], pg[PG_PTCH_IMAX], dt,
                        integrate and eas > MIN_INTEGRATE_SPEED_M_S)


@njit(cache=True)
def yaw_damper_nb(pst, pg, roll, r, aileron, scaler, eas, dt) -> float:
    """Rudder (normalised, nose right positive): the aileron mix plus a washed-out damper
    on the yaw rate beyond a coordinated turn's."""
    v = max(eas, 5.0)
    coord = GRAVITY / v * math.sin(roll) * pg[PG_YAW_RLL]
    e = r - coord
    k = dt / (dt + YAW_HP_TC_S)
    pst[PS_YAW_HP] += e - pst[PS_YAW_RPREV] - k * pst[PS_YAW_HP]
    pst[PS_YAW_RPREV] = e
    pst[PS_RATE_DEM + 2] = coord
    out = pg[PG_RDDRMIX] * aileron - pg[PG_YAW_DAMP] * pst[PS_YAW_HP] * scaler * scaler
    return min(1.0, max(-1.0, out))


@njit(cache=True)
def ground_steer_nb(pg, heading_err, r, ground_speed) -> float:
    """Rudder/nose wheel (normalised, nose right positive) rolling on the runway: a yaw
    rate demand ``heading_err / STEER2SRV_TCONST`` tracked with a gain falling with speed
    (the wheel's yaw rate grows with it, AP_SteerController's speed scaling)."""
    rate_dem = heading_err / pg[PG_STEER_TCONST]
    rate_dem = min(0.5, max(-0.5, rate_dem))
    out = pg[PG_STEER_P] * (rate_dem - r) / max(ground_speed, 2.0)
    return min(1.0, max(-1.0, out))
