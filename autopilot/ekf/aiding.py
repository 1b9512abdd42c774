"""What the filter fuses on each step, and what it does when a sensor stops agreeing:
EKF3's ``SelectVelPosFusion`` / ``FuseVelPosNED`` timeouts and resets, ``SelectMagFusion``
and ``setAidingMode``.

GPS (AID_ABSOLUTE): velocity and position are gated separately.  A rejected position is
ridden out on the IMU and the GPS velocity; once nothing has passed for
``POS_RETRY_USE_VEL_S`` (10 s, or 7 s without velocity aiding) -- or as soon as the
position variance exceeds EK3_GLITCH_RAD squared -- the position is reset to the GPS,
its variance to (EK3_GLITCH_RAD / 2)^2, and the deltas are reported so the controllers
move their targets with it.  With no position or velocity aiding for 15 s the filter
stops aiding (AID_NONE) and holds its last known position.  Height: a baro rejected for
10 s (5 s without GPS vertical velocity) resets the height to the baro.

Magnetometer (EK3_MAG_CAL 3, Copter's default): heading fusion on the ground; the first
time the vehicle climbs 2.5 m above where it took off, the yaw and the earth field are
reset from the magnetometer ("in-flight yaw alignment") and 3-axis fusion learns the
field; on the ground again it goes back to heading fusion.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from autopilot.ekf.airdata import fuse_airspeed_nb, fuse_sideslip_nb, init_wind_nb
from autopilot.ekf.fusion import fuse_constant_position_nb, fuse_gps_nb, fuse_height_nb, gate_sq
from autopilot.ekf.layout import (AID_ABSOLUTE, AID_NONE, E_BG, E_P, E_TH, E_V, EV_HGT_RESET,
                                  EV_MAG_3D, EV_POS_RESET, EV_STOPPED_AIDING, EV_USING_GPS,
                                  EV_VEL_RESET, EV_WIND_START, EV_YAW_RESET, G_HACC, G_POS, G_SACC,
                                  G_VEL, MASK_ABIAS, MASK_ALL, MASK_GBIAS, MASK_MAG, N_E, N_IMU)
from autopilot.ekf.mag import (fuse_declination_nb, fuse_mag3_nb, fuse_yaw_nb, reset_mag_field_nb,
                               yaw_from_mag_nb)
from autopilot.ekf.quat import dcm, euler, from_euler, wrap_pi
from autopilot.layout import (G_EK3_ALT_M_NSE, G_EK3_BETA_MASK, G_EK3_EAS_I_GATE, G_EK3_EAS_M_NSE,
                              G_EK3_GLITCH_RAD, G_EK3_HGT_I_GATE, G_EK3_MAG_CAL, G_EK3_MAG_I_GATE,
                              G_EK3_MAG_M_NSE, G_EK3_NOAID_M_NSE, G_EK3_POS_I_GATE,
                              G_EK3_POSNE_M_NSE, G_EK3_VEL_I_GATE, G_EK3_VELD_M_NSE,
                              G_EK3_VELNE_M_NSE, G_EK3_YAW_I_GATE, G_EK3_YAW_M_NSE)

POS_RETRY_USE_VEL_S = 10.0           # posRetryTimeUseVel_ms
POS_RETRY_NO_VEL_S = 7.0             # posRetryTimeNoVel_ms
AID_USED_S = 7.0                     # a source counts as "used" if it passed this recently
TILT_DRIFT_MAX_S = 15.0              # tiltDriftTimeMax_ms: no aiding this long -> AID_NONE
HGT_RETRY_GPS_VZ_S = 10.0            # hgtRetryTimeMode0_ms
HGT_RETRY_S = 5.0                    # hgtRetryTimeMode12_ms
CONST_POS_PERIOD_S = 0.2             # AID_NONE pseudo-measurement rate
CONST_POS_NOISE_AT_REST_M = 0.5      # ... with this noise until armed
MAG_PERIOD_S = 0.05                  # at most one magnetometer sample per 50 ms
MAG_FINAL_RESET_ALT_M = 2.5          # EKF3_MAG_FINAL_RESET_ALT
MAG_RATE_NOISE_SCALE = 0.005         # magVarRateScale
YAW_RESET_RATE_MAX = 1.0             # rad/s: no yaw reset while turning faster (angRateOK)
YAW_INNOV_CLIP_RAD = 0.5
GPS_VEL_ACC_SCALE, GPS_DVEL_ACC_SCALE, GPS_POS_ACC_SCALE = 0.05, 0.07, 0.05
HGT_TEST_LIMIT_STATIC = 3.0          # hgtTestRatio limit on the ground without aiding
INNOV_FAIL_S, INNOV_RECOVER_S, INNOV_HIGH = 1.0, 10.0, 0.7   # gps_glitching hysteresis
WIND_START_SPEED_M_S = 5.0


@njit(cache=True)
def _due(ring, t_horizon: float) -> int:
    """Index of the newest entry measured at or before the horizon (older due entries
    are dropped), or -1 (EKF3's ``recall``)."""
    best, best_t = -1, -1.0
    for k in range(ring.shape[0]):
        t = ring[k, 0]
        if 0.0 <= t <= t_horizon + 1e-6:
            if t > best_t:
                if best >= 0:
                    ring[best, 0] = -1.0
                best, best_t = k, t
            else:
                ring[k, 0] = -1.0
    return best


@njit(cache=True)
def _zero_rows(e, first: int, count: int) -> None:
    for i in range(first, first + count):
        for j in range(N_E):
            e.P[i, j] = 0.0
            e.P[j, i] = 0.0


@njit(cache=True)
def _reset_ne_nb(e, state, out_state, integ, reset, col: int, row: int, a: float, b: float,
                 var: float) -> None:
    """A horizontal pair of states (``state``: e.pos or e.vel, with its output-predictor
    twin ``out_state``, its output history column ``col`` and covariance row ``row``)
    := (a, b) with variance ``var``; the step goes into the output history and is
    reported in ``reset``."""
    da, db = a - state[0], b - state[1]
    reset[0], reset[1] = da, db
    state[0], state[1] = a, b
    out_state[0] += da
    out_state[1] += db
    for j in range(N_IMU):
        e.out[j, col] += da
        e.out[j, col + 1] += db
    integ[0] = integ[1] = 0.0
    _zero_rows(e, np.int64(row), np.int64(2))
    e.P[row, row] = e.P[row + 1, row + 1] = var


@njit(cache=True)
def reset_position_nb(e, n: float, east: float, var: float) -> None:
    """Horizontal position := (n, east) with variance ``var``; the delta goes into the
    output history and is reported (EKF3 ResetPosition)."""
    _reset_ne_nb(e, e.pos, e.opos, e.pos_int, e.reset_pos_ne, 7, E_P, n, east, var)
    e.n_reset_pos += 1


@njit(cache=True)
def reset_velocity_nb(e, vn: float, ve: float, var: float) -> None:
    """Horizontal velocity := (vn, ve) (EKF3 ResetVelocity)."""
    _reset_ne_nb(e, e.vel, e.ovel, e.vel_int, e.reset_vel_ne, 4, E_V, vn, ve, var)
    e.n_reset_vel += 1


@njit(cache=True)
def reset_height_nb(e, down_m: float, var: float, vd: float, vd_var: float) -> None:
    """Height := ``down_m`` (EKF3 ResetHeight), vertical velocity := ``vd``."""
    d = down_m - e.pos[2]
    e.reset_pos_d = d
    e.pos[2] = down_m
    e.opos[2] += d
    dv = vd - e.vel[2]
    e.vel[2] = vd
    e.ovel[2] += dv
    for j in range(N_IMU):
        e.out[j, 9] += d
        e.out[j, 6] += dv
    e.pos_int[2] = e.vel_int[2] = 0.0
    _zero_rows(e, np.int64(E_P + 2), np.int64(1))
    _zero_rows(e, np.int64(E_V + 2), np.int64(1))
    e.P[E_P + 2, E_P + 2] = var
    e.P[E_V + 2, E_V + 2] = vd_var
    e.n_reset_hgt += 1


@njit(cache=True)
def reset_yaw_nb(e, yaw: float, yaw_var: float) -> None:
    """Yaw := ``yaw`` keeping roll and pitch; the output attitude turns with it; the
    attitude covariance from [tilt/2, tilt/2, yaw] (EKF3 resetQuatStateYawOnly)."""
    roll, pitch, old = euler(e.q[0], e.q[1], e.q[2], e.q[3])
    q = from_euler(roll, pitch, yaw)
    e.q[0], e.q[1], e.q[2], e.q[3] = q
    d = wrap_pi(yaw - old)
    e.reset_yaw = d
    oroll, opitch, oyaw = euler(e.oq[0], e.oq[1], e.oq[2], e.oq[3])
    oq = from_euler(oroll, opitch, oyaw + d)
    e.oq[0], e.oq[1], e.oq[2], e.oq[3] = oq
    for j in range(N_IMU):
        r0, p0, y0 = euler(e.out[j, 0], e.out[j, 1], e.out[j, 2], e.out[j, 3])
        qq = from_euler(r0, p0, y0 + d)
        e.out[j, 0], e.out[j, 1], e.out[j, 2], e.out[j, 3] = qq
    tilt = 0.5 * e.tilt_var
    _zero_rows(e, np.int64(E_TH), np.int64(3))
    r = dcm(q[0], q[1], q[2], q[3])
    diag = (tilt, tilt, yaw_var)
    for a in range(3):
        for b in range(3):
            s = 0.0
            for k in range(3):
                s += r[3 * k + a] * diag[k] * r[3 * k + b]
            e.P[E_TH + a, E_TH + b] = s
    e.n_reset_yaw += 1


@njit(cache=True)
def fuse_baro_nb(e, g) -> None:
    k = _due(e.baro, e.t_filter)
    if k < 0:
        return
    alt = e.baro[k, 1]
    e.baro[k, 0] = -1.0
    if not e.hgt_ref_set:
        e.hgt_ref = alt + e.pos[2]          # the datum: where down = 0
        e.hgt_ref_set = 1
    down = -(alt - e.hgt_ref)
    r = g[G_EK3_ALT_M_NSE] ** 2
    static = e.aiding == AID_NONE and e.on_ground
    passed = fuse_height_nb(e, down, r, g[G_EK3_HGT_I_GATE],
                            HGT_TEST_LIMIT_STATIC if static else 1.0)
    e.hgt_innov_filt += (e.innov_hgt - e.hgt_innov_filt) * min(1.0, e.dt_ekf / 2.0)
    if passed:
        e.last_hgt_pass_t = e.t_filter
        e.hgt_timeout = 0
        return
    vz_used = e.aiding == AID_ABSOLUTE and not e.vel_timeout
    if e.t_filter - e.last_hgt_pass_t > (HGT_RETRY_GPS_VZ_S if vz_used else HGT_RETRY_S):
        e.hgt_timeout = 1
        reset_height_nb(e, down, r, e.vel[2], e.P[E_V + 2, E_V + 2])
        e.last_hgt_pass_t = e.t_filter
        e.hgt_tr = 0.0
        e.hgt_timeout = 0
        e.events |= EV_HGT_RESET


@njit(cache=True)
def fuse_mag_nb(e, g) -> None:
    if e.t_filter - e.last_mag_fuse_t < MAG_PERIOD_S - 1e-6:
        return
    k = _due(e.mag, e.t_filter)
    if k < 0:
        return
    mx, my, mz = e.mag[k, 1], e.mag[k, 2], e.mag[k, 3]
    # measured up to one filter step before the horizon: turn the body-axis field by the
    # rotation since (dm/dt = m x w), or a spinning vehicle's heading would be fused
    # rate x age behind -- 1.8 deg on average at 5 rad/s, which the filter takes up as a
    # gyro bias (EKF3 fuses the sample as it is)
    age = e.t_filter - e.mag[k, 0]
    w0, w1, w2 = e.rate_b[0], e.rate_b[1], e.rate_b[2]
    mx, my, mz = (mx + (my * w2 - mz * w1) * age, my + (mz * w0 - mx * w2) * age,
                  mz + (mx * w1 - my * w0) * age)
    e.mag[k, 0] = -1.0
    e.last_mag_fuse_t = e.t_filter
    mode = int(g[G_EK3_MAG_CAL])
    r_mag = g[G_EK3_MAG_M_NSE] ** 2
    if e.on_ground:
        e.final_yaw_init = 0
    elif (not e.final_yaw_init and e.pos[2] - e.pos_d_takeoff < -MAG_FINAL_RESET_ALT_M
          and e.acc_dt_rate < YAW_RESET_RATE_MAX):
        reset_yaw_nb(e, yaw_from_mag_nb(e, mx, my, mz), g[G_EK3_YAW_M_NSE] ** 2)
        reset_mag_field_nb(e, mx, my, mz, r_mag)
        e.final_yaw_init = 1
        e.events |= EV_YAW_RESET
        if mode == 3:
            e.events |= EV_MAG_3D
    flying = e.in_flight and not e.on_ground
    want_3d = mode == 4 or (mode == 3 and e.final_yaw_init) or (mode <= 1 and flying)
    e.mag_3d = 1 if want_3d else 0
    if e.mag_3d:
        rate = 0.0 if e.dt_ekf <= 0.0 else e.acc_dt_rate
        r3 = r_mag + (MAG_RATE_NOISE_SCALE * rate) ** 2
        if fuse_mag3_nb(e, mx, my, mz, r3, g[G_EK3_MAG_I_GATE]):
            e.last_mag_pass_t = e.t_filter
        fuse_declination_nb(e, e.decl, MASK_ALL & ~MASK_MAG)
        return
    yaw = yaw_from_mag_nb(e, mx, my, mz)
    if fuse_yaw_nb(e, yaw, g[G_EK3_YAW_M_NSE] ** 2, g[G_EK3_YAW_I_GATE], not flying,
                   YAW_INNOV_CLIP_RAD):
        e.last_mag_pass_t = e.t_filter
    e.mag_tr[0] = e.mag_tr[1] = e.mag_tr[2] = e.yaw_tr


@njit(cache=True)
def _gps_noise(e, g, k: int) -> tuple:
    """Observation variances of GPS entry ``k`` (EKF3: at least the EK3_ noise
    parameters, the receiver's reported accuracy when worse, plus a share of the
    manoeuvre acceleration)."""
    gps = e.gps[k]
    sacc, hacc = gps[G_SACC], gps[G_HACC]
    a = e.acc_nav_mag
    vn = max(g[G_EK3_VELNE_M_NSE], min(sacc, 50.0))
    vd = max(g[G_EK3_VELD_M_NSE], min(1.5 * sacc, 50.0))
    pn = max(g[G_EK3_POSNE_M_NSE], min(hacc, 100.0))
    return (vn * vn + (GPS_VEL_ACC_SCALE * a) ** 2, vd * vd + (GPS_DVEL_ACC_SCALE * a) ** 2,
            pn * pn + (GPS_POS_ACC_SCALE * a) ** 2)


@njit(cache=True)
def fuse_gps_due_nb(e, g) -> None:
    k = _due(e.gps, e.t_filter)
    if k < 0:
        return
    e.gps[k, 0] = -1.0
    gps = e.gps[k]
    if e.aiding != AID_ABSOLUTE:
        if e.gps_origin and e.gps_good and e.tilt_aligned and e.yaw_aligned and e.bias_learned:
            rv, _, rp = _gps_noise(e, g, k)
            reset_velocity_nb(e, gps[G_VEL], gps[G_VEL + 1], rv)
            e.vel[2] = gps[G_VEL + 2]
            reset_position_nb(e, gps[G_POS], gps[G_POS + 1], rp)
            e.aiding = AID_ABSOLUTE
            e.aid_start_t = e.t_filter
            e.last_pos_pass_t = e.last_vel_pass_t = e.t_filter
            e.pos_timeout = e.vel_timeout = 0
            e.events |= EV_USING_GPS
        return
    rv, rvd, rp = _gps_noise(e, g, k)
    t = e.t_filter
    vel_ok, pos_ok = fuse_gps_nb(e, k, rv, rvd, rp, g[G_EK3_VEL_I_GATE], g[G_EK3_POS_I_GATE],
                                 e.aiding == AID_ABSOLUTE, e.pos_timeout == 0)   # vertical velocity too (EK3_SRC1_VELZ GPS)
    if vel_ok:
        e.last_vel_pass_t = t
        e.vel_timeout = 0
    radius = g[G_EK3_GLITCH_RAD]
    too_uncertain = radius > 0.0 and e.P[E_P, E_P] + e.P[E_P + 1, E_P + 1] > radius * radius
    vel_aiding = t - e.last_vel_pass_t <= AID_USED_S or t - e.last_tas_pass_t <= AID_USED_S
    if (pos_ok or e.pos_timeout) and (e.pos_timeout or too_uncertain) and (not vel_aiding or e.gps_good):
        half = 0.5 * radius if radius > 0.0 else g[G_EK3_POSNE_M_NSE]
        reset_position_nb(e, gps[G_POS], gps[G_POS + 1], half * half)
        e.pos_tr = 0.0
        e.events |= EV_POS_RESET
        if e.vel_timeout:
            reset_velocity_nb(e, gps[G_VEL], gps[G_VEL + 1], rv)
            e.vel_tr = 0.0
            e.events |= EV_VEL_RESET
        e.last_pos_pass_t = t
        e.pos_timeout = e.vel_timeout = 0
    elif pos_ok:
        e.last_pos_pass_t = t
    if e.vel_timeout:
        reset_velocity_nb(e, gps[G_VEL], gps[G_VEL + 1], rv)
        e.vel_tr = 0.0
        e.last_vel_pass_t = t
        e.vel_timeout = 0
        e.events |= EV_VEL_RESET
    # gps_glitching (EKF3 ekfInnovationsPass): false after 1 s without both passing, true
    # again after 10 s with neither above 0.7
    if vel_ok and pos_ok:
        e.last_innov_pass_t = t
    if e.vel_tr > INNOV_HIGH or e.pos_tr > INNOV_HIGH:
        e.last_innov_high_t = t
    if e.innov_good and t - e.last_innov_pass_t > INNOV_FAIL_S:
        e.innov_good = 0
    elif not e.innov_good and t - e.last_innov_high_t > INNOV_RECOVER_S:
        e.innov_good = 1
    e.gps_glitching = 0 if e.innov_good else 1


@njit(cache=True)
def fuse_air_nb(e, g) -> None:
    k = _due(e.tas, e.t_filter)
    if k < 0:
        return
    tas = e.tas[k, 1]
    e.tas[k, 0] = -1.0
    if e.on_ground or e.aiding == AID_NONE:
        return
    if not e.wind_active:
        if math.hypot(e.vel[0], e.vel[1]) < WIND_START_SPEED_M_S:
            return
        init_wind_nb(e, tas)
        e.wind_active = 1
        e.events |= EV_WIND_START
    r = max(g[G_EK3_EAS_M_NSE], 0.5) ** 2
    if fuse_airspeed_nb(e, tas, r, g[G_EK3_EAS_I_GATE]):
        e.last_tas_pass_t = e.t_filter


@njit(cache=True)
def fuse_beta_nb(e, g) -> None:
    """Synthetic sideslip for aircraft (vehicles that fly forward): wind states only,
    unless dead reckoning or EK3_BETA_MASK bit 0 asks for all states."""
    if not e.fly_forward or not e.wind_active or e.on_ground:
        return
    dead_reckoning = (e.t_filter - e.last_pos_pass_t > 1.0 and e.t_filter - e.last_vel_pass_t > 1.0)
    mask = 0 if (dead_reckoning or int(g[G_EK3_BETA_MASK]) & 1) else (MASK_ALL & ~(0b11 << 21))
    fuse_sideslip_nb(e, mask)


@njit(cache=True)
def update_aiding_nb(e, g) -> None:
    """Timeouts of absolute aiding, the constant-position mode without it."""
    t = e.t_filter
    if e.aiding == AID_NONE:
        if t - e.last_const_pos_t >= CONST_POS_PERIOD_S - 1e-6:
            noise = g[G_EK3_NOAID_M_NSE] if (e.tilt_aligned and e.armed) else CONST_POS_NOISE_AT_REST_M
            # EKF3: the pseudo-measurement teaches neither the accelerometer biases nor the
            # gyro bias of an axis near vertical
            r = dcm(e.q[0], e.q[1], e.q[2], e.q[3])
            mask = MASK_ABIAS
            for i in range(3):
                if abs(r[6 + i]) > math.sqrt(0.5):
                    mask |= 1 << (E_BG + i)
            fuse_constant_position_nb(e, noise * noise, np.int64(mask))
            e.last_const_pos_t = t
        return
    pos_used = t - e.last_pos_pass_t <= AID_USED_S
    vel_used = t - e.last_vel_pass_t <= AID_USED_S
    tas_used = t - e.last_tas_pass_t <= AID_USED_S
    vel_aiding = pos_used or vel_used or tas_used
    if not pos_used and t - e.last_pos_pass_t > (POS_RETRY_USE_VEL_S if vel_aiding else POS_RETRY_NO_VEL_S):
        e.pos_timeout = 1
        e.vel_timeout = 0 if vel_used else 1
    if (t - e.last_pos_pass_t > TILT_DRIFT_MAX_S and t - e.last_vel_pass_t > TILT_DRIFT_MAX_S
            and t - e.last_tas_pass_t > TILT_DRIFT_MAX_S):
        e.aiding = AID_NONE
        e.pos_timeout = e.vel_timeout = 1
        e.last_known_pos[0] = e.pos[0]
        e.last_known_pos[1] = e.pos[1]
        e.vel_tr = e.pos_tr = 0.0
        e.events |= EV_STOPPED_AIDING


@njit(cache=True)
def update_inhibit_nb(e) -> None:
    """Which error states the measurements may not correct this step (EKF3's state
    learning modes): wind until air data starts it, the magnetic field unless 3-axis
    fusion runs, the biases until tilt alignment, and on the ground the accelerometer
    bias axes more than ~37 deg from vertical (they are unobservable there)."""
    mask = 0
    if not e.wind_active:
        mask |= 0b11 << 21
    if not e.mag_3d:
        mask |= MASK_MAG
    if not e.tilt_aligned:
        mask |= MASK_ABIAS | MASK_GBIAS
    elif e.on_ground:
        r = dcm(e.q[0], e.q[1], e.q[2], e.q[3])
        for i in range(3):
            if abs(r[6 + i]) <= 0.8:
                mask |= 1 << (12 + i)
    e.inhibit = mask


@njit(cache=True)
def gate_ratio(innov: float, var: float, gate_cs: float) -> float:
    return innov * innov / (gate_sq(gate_cs) * var)
