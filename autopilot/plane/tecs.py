"""Total energy control (ArduPilot's AP_TECS): throttle from the total specific energy
error, pitch from the energy balance.

Specific energies: potential ``SPE = g h``, kinetic ``SKE = V^2/2`` (V the airspeed).

* Throttle: ``(STE_err + THR_DAMP STE_dot_err) K + ff + integrator``, with
  ``K = 1 / (TIME_CONST (STE_dot_max - STE_dot_min) / (THR_MAX - THR_MIN))``,
  ``STE_dot_max = CLMB_MAX g``, ``STE_dot_min = -SINK_MIN g``, and the feed-forward
  ``TRIM_THROTTLE + STE_dot_dem / K_thr2STE + RLL2THR (1/cos^2 phi - 1)``.  Underspeed
  (below 90 % of AIRSPEED_MIN at full throttle) forces full throttle and speed priority.
* Pitch (AP_TECS::_update_pitch of ArduPlane 4.5): ``SEB = SPE w_h - SKE w_v``
  (``w_v = SPDWEIGHT``, ``w_h = 2 - w_v``, each at most 1; speed priority ``w_v = 2`` in a
  takeoff or underspeed; in a landing LAND_SPDWGT, or SPDWEIGHT sliding to 0 over the
  approach; height priority ``w_v = 0`` in the flare); ``SEB_dot_dem = h_dot_dem g w_h +
  SEB_err / tau`` (within -SINK_MAX g .. CLMB_MAX g), ``theta = (SEB_dot_dem + PTCH_DAMP
  SEB_dot_err + I_SEB_dot + I_KE) / (V g)`` -- the integrator of the balance-rate error is
  in energy-rate units, so a change of the time constant (TECS_LAND_TCONST for the whole
  landing, ArduPlane's is_doing_auto_land) does not step the pitch; its rate limited by
  VERT_ACC / V and the result by the pitch limits.
* Demands: the height demand moves at most CLMB_MAX up and SINK_MAX down; the airspeed
  demand at most ``0.5 VERT_ACC`` (AP_TECS's speed-demand slew); the flare follows a
  sink-rate demand with LAND_TCONST.

The airspeed estimate is a complementary filter of the measured airspeed with the
longitudinal acceleration (SPD_OMEGA), as AP_TECS::_update_speed.  SI units throughout.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from autopilot.estimate import GRAVITY
from autopilot.plane.layout import (PG_ARSPD_MAX, PG_ARSPD_MIN, PG_CLMB_MAX, PG_INTEG_GAIN,
                                    PG_LAND_SPDWGT, PG_LAND_TCONST, PG_PTCH_DAMP, PG_PTCH_MAX, PG_PTCH_MIN,
                                    PG_RLL2THR, PG_SINK_MAX, PG_SINK_MIN, PG_SPD_OMEGA,
                                    PG_SPDWEIGHT, PG_TCONST, PG_TECS_PITCH_MAX,
                                    PG_TECS_PITCH_MIN, PG_THR_DAMP, PG_THR_MAX, PG_THR_MIN,
                                    PG_TRIM_THROTTLE, PG_VERT_ACC, PP_FLARE, PP_HGT_DEM, PP_LAND_FRAC, PP_LANDING,
                                    PP_PITCH_MIN_DEM, PP_SINK_DEM, PP_SPD, PP_SPD_DEM,
                                    PP_THR_MAX_DEM, PP_THR_MIN_DEM, PS_SEB_ERR, PS_SKE,
                                    PS_SKE_DEM, PS_SPE, PS_SPE_DEM, PS_STE_ERR, PS_T_HGT_DEM,
                                    PS_T_HGT_RATE_FF,
                                    PS_T_INIT, PS_T_KE_I, PS_T_PIT_I, PS_T_PITCH_DEM, PS_T_SPD,
                                    PS_T_SPD_DEM, PS_T_SPD_RATE, PS_T_THR, PS_T_THR_I,
                                    PS_T_UNDERSPEED, SPD_TAKEOFF)

UNDERSPEED_FRACTION = 0.9      # AP_TECS: underspeed below 0.9 AIRSPEED_MIN at full throttle
SPEED_SLEW_FRACTION = 0.5      # AP_TECS: the speed demand moves at most 0.5 VERT_ACC
MIN_SPEED_M_S = 3.0
HGT_RATE_FF_TAU_S = 0.1       # low-pass of the height demand's rate (5 mode periods)
INTEG_MARGIN_RAD = math.radians(5.0)   # AP_TECS: the pitch integrator may saturate by 5 deg


@njit(cache=True)
def tecs_reset_nb(pst: np.ndarray, hgt: float, eas: float, pitch: float, thr: float) -> None:
    """Start TECS from the present state (a mode change into it, a takeoff)."""
    pst[PS_T_HGT_DEM] = hgt
    pst[PS_T_SPD] = eas
    pst[PS_T_SPD_DEM] = eas
    pst[PS_T_SPD_RATE] = 0.0
    pst[PS_T_PIT_I] = 0.0
    pst[PS_T_KE_I] = 0.0
    pst[PS_T_HGT_RATE_FF] = 0.0
    pst[PS_T_THR_I] = 0.0
    pst[PS_T_PITCH_DEM] = pitch
    pst[PS_T_THR] = thr
    pst[PS_T_INIT] = 1.0


@njit(cache=True)
def _pitch_limits(pg):
    hi = pg[PG_TECS_PITCH_MAX] if pg[PG_TECS_PITCH_MAX] > 0.0 else pg[PG_PTCH_MAX]
    lo = pg[PG_TECS_PITCH_MIN] if pg[PG_TECS_PITCH_MIN] < 0.0 else pg[PG_PTCH_MIN]
    return min(hi, pg[PG_PTCH_MAX]), max(lo, pg[PG_PTCH_MIN])


@njit(cache=True)
def tecs_update_nb(pst: np.ndarray, pg: np.ndarray, psp: np.ndarray, hgt: float, climb: float,
                   eas: float, accel_x: float, pitch: float, roll: float, dt: float) -> None:
    """One TECS step: ``hgt`` height (m up), ``climb`` its rate (m/s up), ``eas`` the
    measured airspeed, ``accel_x`` the body-x kinematic acceleration (m/s^2); writes the
    pitch and throttle demands (PS_T_PITCH_DEM, PS_T_THR)."""
    tau = pg[PG_TCONST]
    # speed: complementary filter of the airspeed with the acceleration
    err = eas - pst[PS_T_SPD]
    w = pg[PG_SPD_OMEGA]
    pst[PS_T_SPD_RATE] += err * w * w * dt
    pst[PS_T_SPD_RATE] = min(10.0, max(-10.0, pst[PS_T_SPD_RATE]))
    pst[PS_T_SPD] += (pst[PS_T_SPD_RATE] + accel_x + err * w * 1.4142) * dt
    spd = max(MIN_SPEED_M_S, pst[PS_T_SPD])
    spd_dot = accel_x + pst[PS_T_SPD_RATE]
    # demands
    flare = psp[PP_FLARE] != 0.0
    landing = psp[PP_LANDING] != 0.0
    if landing:
        tau = pg[PG_LAND_TCONST]
    if flare:
        # the flare: follow a sink rate, LAND_TCONST, from the present height
        rate_dem = -psp[PP_SINK_DEM]
        pst[PS_T_HGT_DEM] += rate_dem * dt
        pst[PS_T_HGT_DEM] = min(pst[PS_T_HGT_DEM], hgt)
        hgt_rate_dem = rate_dem + (pst[PS_T_HGT_DEM] - hgt) / pg[PG_LAND_TCONST]
        tau = pg[PG_LAND_TCONST]
        hgt_rate_ff = rate_dem
        pst[PS_T_HGT_RATE_FF] = rate_dem
    else:
        step = psp[PP_HGT_DEM] - pst[PS_T_HGT_DEM]
        step = min(pg[PG_CLMB_MAX] * dt, max(-pg[PG_SINK_MAX] * dt, step))
        pst[PS_T_HGT_DEM] += step
        # the demand moves in 50 Hz steps (the modes' rate) while TECS runs at the IMU
        # rate: its rate, low-passed, is the feed-forward (unfiltered, the one-tick spikes
        # would be clipped by the rate limits below and a descent lose a third of its
        # feed-forward -- made good by the integrator, then given back at the flare)
        ff = step / dt if dt > 0.0 else 0.0
        a = dt / (dt + HGT_RATE_FF_TAU_S)
        pst[PS_T_HGT_RATE_FF] += a * (ff - pst[PS_T_HGT_RATE_FF])
        hgt_rate_ff = pst[PS_T_HGT_RATE_FF]
        hgt_rate_dem = hgt_rate_ff + (pst[PS_T_HGT_DEM] - hgt) / tau
        hgt_rate_dem = min(pg[PG_CLMB_MAX], max(-pg[PG_SINK_MAX], hgt_rate_dem))
    spd_dem = min(pg[PG_ARSPD_MAX], max(pg[PG_ARSPD_MIN], psp[PP_SPD_DEM]))
    slew = SPEED_SLEW_FRACTION * pg[PG_VERT_ACC] * dt
    pst[PS_T_SPD_DEM] += min(slew, max(-slew, spd_dem - pst[PS_T_SPD_DEM]))
    v_dem = pst[PS_T_SPD_DEM]
    spd_rate_dem = (v_dem - spd) / tau
    spd_rate_dem = min(0.5 * pg[PG_VERT_ACC], max(-0.5 * pg[PG_VERT_ACC], spd_rate_dem))
    # energies
    spe_dem, ske_dem = pst[PS_T_HGT_DEM] * GRAVITY, 0.5 * v_dem * v_dem
    spe, ske = hgt * GRAVITY, 0.5 * spd * spd
    spe_dot_dem, ske_dot_dem = hgt_rate_dem * GRAVITY, spd * spd_rate_dem
    spe_dot, ske_dot = climb * GRAVITY, spd * spd_dot
    pst[PS_SPE], pst[PS_SKE], pst[PS_SPE_DEM], pst[PS_SKE_DEM] = spe, ske, spe_dem, ske_dem
    # underspeed
    thr_max = min(pg[PG_THR_MAX], psp[PP_THR_MAX_DEM]) if psp[PP_THR_MAX_DEM] > 0.0 else pg[PG_THR_MAX]
    thr_min = max(pg[PG_THR_MIN], psp[PP_THR_MIN_DEM])
    under = (not flare and spd < UNDERSPEED_FRACTION * pg[PG_ARSPD_MIN]
             and pst[PS_T_THR] >= 0.95 * thr_max and psp[PP_SPD] != SPD_TAKEOFF)
    pst[PS_T_UNDERSPEED] = 1.0 if under else 0.0
    # throttle
    ste_dot_max, ste_dot_min = pg[PG_CLMB_MAX] * GRAVITY, -pg[PG_SINK_MIN] * GRAVITY
    ste_err = spe_dem - spe + ske_dem - ske
    ste_dot_dem = min(ste_dot_max, max(ste_dot_min, spe_dot_dem + ske_dot_dem))
    ste_dot_err = ste_dot_dem - spe_dot - ske_dot
    pst[PS_STE_ERR] = ste_err
    k_thr2ste = (ste_dot_max - ste_dot_min) / max(0.01, pg[PG_THR_MAX] - pg[PG_THR_MIN])
    k_ste2thr = 1.0 / (tau * k_thr2ste)
    c = math.cos(roll)
    roll_comp = pg[PG_RLL2THR] * (1.0 / max(0.1, c * c) - 1.0) * 0.01
    ff_thr = pg[PG_TRIM_THROTTLE] + ste_dot_dem / k_thr2ste + roll_comp
    if flare or psp[PP_SPD] == SPD_TAKEOFF or under:
        thr = thr_min if flare else thr_max
        pst[PS_T_THR_I] = 0.0
    else:
        thr_p = (ste_err + ste_dot_err * pg[PG_THR_DAMP]) * k_ste2thr + ff_thr
        i_new = pst[PS_T_THR_I] + ste_err * pg[PG_INTEG_GAIN] * dt * k_ste2thr
        i_hi, i_lo = max(0.0, thr_max - thr_p), min(0.0, thr_min - thr_p)
        pst[PS_T_THR_I] = min(i_hi, max(i_lo, i_new))
        thr = min(thr_max, max(thr_min, thr_p + pst[PS_T_THR_I]))
    pst[PS_T_THR] = thr
    # pitch (AP_TECS 4.5: the balance-rate law, its integrator in energy-rate units)
    w_v = pg[PG_SPDWEIGHT]
    if psp[PP_SPD] == SPD_TAKEOFF or under:
        w_v = 2.0
    elif flare:
        w_v = 0.0
    elif landing:
        if pg[PG_LAND_SPDWGT] < 0.0:
            w_v = pg[PG_SPDWEIGHT] * (1.0 - min(1.0, max(0.0, psp[PP_LAND_FRAC])))
        else:
            w_v = pg[PG_LAND_SPDWGT]
    w_h = min(1.0, 2.0 - w_v)
    w_v = min(1.0, w_v)
    seb_dem = spe_dem * w_h - ske_dem * w_v
    seb_err = seb_dem - (spe * w_h - ske * w_v)
    pst[PS_SEB_ERR] = seb_err
    seb_dot_dem = hgt_rate_ff * GRAVITY * w_h + seb_err / tau
    seb_dot_dem = min(pg[PG_CLMB_MAX] * GRAVITY, max(-pg[PG_SINK_MAX] * GRAVITY, seb_dot_dem))
    seb_dot_err = seb_dot_dem - (spe_dot * w_h - ske_dot * w_v)
    total = seb_dot_dem + seb_dot_err * pg[PG_PTCH_DAMP]
    gain_inv = spd * GRAVITY
    hi, lo = _pitch_limits(pg)
    # the speed-trim integrator may reach a quarter of the normal pitch range (AP_TECS);
    # from the normal limits, so the flare's raised pitch floor does not cut the trim
    # it holds and drop the nose at the flare
    ke_lim = 0.25 * (hi - lo) * gain_inv
    if psp[PP_SPD] == SPD_TAKEOFF:
        lo = max(lo, psp[PP_PITCH_MIN_DEM])
        total += lo * gain_inv          # zero speed error: the takeoff's pitch
    if flare:
        lo = max(lo, psp[PP_PITCH_MIN_DEM])
    i_min = gain_inv * (lo - INTEG_MARGIN_RAD) - total
    i_max = gain_inv * (hi + INTEG_MARGIN_RAD) - total
    i_range = i_max - i_min
    delta = min(0.1 * i_range, max(-0.1 * i_range, seb_dot_err * pg[PG_INTEG_GAIN] * dt))
    unc = (total + pst[PS_T_PIT_I] + delta + pst[PS_T_KE_I]) / gain_inv
    if (unc > hi and delta > 0.0) or (unc < lo and delta < 0.0):
        coef = 1.0 - dt / (dt + tau)    # saturated: the integrators fade
        pst[PS_T_PIT_I] *= coef
        pst[PS_T_KE_I] *= coef
    else:
        pst[PS_T_PIT_I] += delta
        pst[PS_T_KE_I] += (ske - ske_dem) * w_v * dt / tau
    pst[PS_T_PIT_I] = min(i_max, max(i_min, pst[PS_T_PIT_I]))
    pst[PS_T_KE_I] = min(ke_lim, max(-ke_lim, pst[PS_T_KE_I]))
    theta = (total + pst[PS_T_PIT_I] + pst[PS_T_KE_I]) / gain_inv
    theta = min(hi, max(lo, theta))
    dmax = pg[PG_VERT_ACC] / spd * dt
    prev = pst[PS_T_PITCH_DEM]
    pst[PS_T_PITCH_DEM] = min(prev + dmax, max(prev - dmax, theta))
