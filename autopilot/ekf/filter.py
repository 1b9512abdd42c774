"""The filter's entry point, once per IMU sample: :func:`ekf_update_nb`.

Each sample: validate it, stamp the new measurements with their measurement times into
their rings, propagate the output predictor, down-sample; when a filter step is due,
predict the delayed state with the horizon's IMU entry, fuse what was measured by then
(:mod:`autopilot.ekf.aiding`), correct the output predictor and update the health flags.

Start-up as EKF3's: the filter starts ``START_DELAY_S`` after boot (AP_AHRS's start-up
delay), averages the specific force for ``BOOTSTRAP_S`` and initialises the attitude from
it and the magnetometer heading ("EKF3 IMU0 initialised").  Tilt alignment completes
when the tilt error's standard deviation is below 5 deg, the initial yaw alignment
follows; the gyro bias counts as learnt below 0.15 deg/s.  Until GPS is usable the
filter is in AID_NONE, fusing its last known position; the Python side
(:mod:`autopilot.ekf.status`) runs the GPS quality checks, sets the origin and raises
``gps_good`` / ``gps_origin``; the first GPS fix on the horizon after that resets
position and velocity to it and absolute aiding starts ("EKF3 IMU0 is using GPS").

Everything the filter is told is checked: a non-finite or absurd sample of any sensor is
dropped and flagged (``faults``, ``EV_BAD_INPUT``); a non-finite state (which no input
can produce) restarts the filter.
"""
from __future__ import annotations

import math

from numba import njit

from autopilot.ekf.aiding import (fuse_air_nb, fuse_baro_nb, fuse_beta_nb, fuse_gps_due_nb,
                                  fuse_mag_nb, update_aiding_nb, update_inhibit_nb)
from autopilot.ekf.layout import (AID_NONE, E_BA, E_BG, E_P, E_TH, E_V, EKF_TARGET_DT_S,
                                  EV_BAD_INPUT, EV_FILTER_RESET, EV_INITIALISED,
                                  EV_TILT_ALIGNED, EV_YAW_ALIGNED, FAULT_BARO, FAULT_GPS,
                                  FAULT_IMU, FAULT_MAG, FAULT_STATE, FAULT_TAS, FLAG_POS_HORIZ_ABS,
                                  G_HACC, G_POS, G_SACC, G_T, G_VACC, G_VEL, MAX_DELAY_S, N_BARO,
                                  N_E, N_GPS, N_IMU, N_MAG, N_TAS)
from autopilot.ekf.mag import reset_mag_field_nb
from autopilot.ekf.output import output_correct_nb, output_predict_nb, output_reset_nb, output_store_nb
from autopilot.ekf.predict import (accumulate_imu_nb, delayed_index_nb, newest_index_nb,
                                   predict_covariance_nb, predict_states_nb, process_noise_nb,
                                   reset_downsampler_nb, tilt_variance_nb)
from autopilot.ekf.quat import from_euler, mag_heading
from autopilot.ekf.status_bits import compute_flags_nb
from autopilot.layout import (G_EK3_ABIAS_P_NSE, G_EK3_ACC_BIAS_LIM, G_EK3_ACC_P_NSE,
                              G_EK3_ALT_M_NSE, G_EK3_GBIAS_P_NSE, G_EK3_GYRO_P_NSE,
                              G_EK3_HGT_DELAY, G_EK3_MAG_M_NSE, G_EK3_MAGB_P_NSE,
                              G_EK3_MAGE_P_NSE, G_EK3_POSNE_M_NSE, G_EK3_TAU_OUTPUT,
                              G_EK3_VELD_M_NSE, G_EK3_VELNE_M_NSE, G_EK3_WIND_P_NSE,
                              G_EK3_WIND_PSCALE, G_GPS_DELAY, M_BARO_ALT, M_DECL, M_DT, M_FLAGS,
                              M_GPS_HACC, M_GPS_LAG, M_MAG_LAG, M_GPS_POS, M_GPS_SACC, M_GPS_VACC,
                              M_GPS_VEL, M_IMU, M_MAG, M_TAS, NEW_BARO, NEW_GPS, NEW_MAG,
                              NEW_TAS, S_ALIGN_T, S_BA, S_BG, S_EKF_FLAGS, S_VEL_INNOV, S_POS_INNOV, S_MAG_INNOV, S_TAS_INNOV,
                              S_GPS_OK, S_HGT_INNOV, S_HGT_TR, S_INIT, S_MAG_TR, S_POS,
                              S_POS_TR, S_Q, S_TAS_TR, S_TILT_SD, S_TIME, S_VEL, S_VEL_TR,
                              S_WIND, S_YAW_INNOV)

START_DELAY_S = 1.0                  # AP_AHRS: the EKF starts a second after boot
BOOTSTRAP_S = 1.0                    # EKF3 InitialiseFilterBootstrap: a second of data
TILT_ALIGN_VAR = math.radians(5.0) ** 2
BIAS_LEARNT_VAR = math.radians(0.15) ** 2   # delAngBiasLearned: 0.15 deg/s 1-sigma
INIT_ATT_SIGMA = 0.1                 # rad, EKF3 CovarianceInit rotation-vector sigma
INIT_GBIAS_SIGMA = math.radians(2.5)  # rad/s: EKF3 InitialGyroBiasUncertainty
ACCEL_BIAS_LIM_SCALER = 0.2          # initial accel bias sigma = 0.2 EK3_ACC_BIAS_LIM
DEFAULT_GPS_DELAY_S = 0.22           # the GPS library's lag before it knows the receiver
MAG_DELAY_S = 0.06                   # EKF3 magDelay_ms: its assumption for any compass
TAS_DELAY_S = 0.1                    # EKF3 tasDelay_ms
ACC_NAV_FILTER = 0.05                # velDotNEDfilt coefficient per filter step
IMU_GYRO_MAX = 35.0                  # rad/s: beyond any MEMS gyro's range (2000 deg/s)
IMU_ACCEL_MAX = 160.0                # m/s^2: 16 g
GPS_POS_MAX = 1.0e7                  # m from the origin
GPS_VEL_MAX = 500.0                  # m/s
BARO_ALT_RANGE = (-1000.0, 20000.0)  # m AMSL
MAG_MAX_T = 1.0e-3                   # tesla: 20x the earth's field
GAUSS_PER_TESLA = 1.0e4


@njit(cache=True)
def _free_row(ring) -> int:
    """An empty row of a measurement ring, else the oldest."""
    best, best_t = 0, 1e300
    for k in range(ring.shape[0]):
        t = ring[k, 0]
        if t < 0.0:
            return k
        if t < best_t:
            best, best_t = k, t
    return best


@njit(cache=True)
def ekf_reset_nb(w) -> None:
    """Back to 'nothing received yet' (boot); keeps the clock."""
    e = w[0]
    e.initialised = e.tilt_aligned = e.yaw_aligned = e.bias_learned = 0
    e.aiding = AID_NONE
    e.gps_origin = e.gps_good = e.mag_3d = e.wind_active = e.hgt_ref_set = 0
    e.final_yaw_init = 0
    e.innov_good = 1
    e.align_n = e.align_mag = 0
    e.imu_head = e.imu_count = 0
    e.t_filter = e.t_now
    for i in range(3):
        e.align_f[i] = 0.0
    for k in range(N_GPS):
        e.gps[k, 0] = -1.0
    for k in range(N_BARO):
        e.baro[k, 0] = -1.0
    for k in range(N_MAG):
        e.mag[k, 0] = -1.0
    for k in range(N_TAS):
        e.tas[k, 0] = -1.0
    reset_downsampler_nb(e)
    e.q[0], e.q[1], e.q[2], e.q[3] = 1.0, 0.0, 0.0, 0.0
    for i in range(3):
        e.vel[i] = e.pos[i] = e.bg[i] = e.ba[i] = 0.0
    e.wind[0] = e.wind[1] = 0.0
    output_reset_nb(e)
    e.on_ground = 1
    e.flags = 0


@njit(cache=True)
def _finite_in(v: float, lo: float, hi: float) -> bool:
    return math.isfinite(v) and lo < v < hi


@njit(cache=True)
def _store_measurements(e, g, ms, flags: int) -> None:
    """New baro, magnetometer, GPS and airspeed samples into their rings, stamped with
    the time they were measured; a bad sample is dropped and flagged."""
    t = e.t_now
    if flags & NEW_BARO:
        alt = ms[M_BARO_ALT]
        if _finite_in(alt, BARO_ALT_RANGE[0], BARO_ALT_RANGE[1]):
            k = _free_row(e.baro)
            e.baro[k, 0] = t - 0.001 * g[G_EK3_HGT_DELAY]
            e.baro[k, 1] = alt
            e.last_baro_rx_t = t
            e.faults &= ~FAULT_BARO
        else:
            e.faults |= FAULT_BARO
            e.events |= EV_BAD_INPUT
    if flags & NEW_MAG:
        mx, my, mz = ms[M_MAG], ms[M_MAG + 1], ms[M_MAG + 2]
        if (_finite_in(mx, -MAG_MAX_T, MAG_MAX_T) and _finite_in(my, -MAG_MAX_T, MAG_MAX_T)
                and _finite_in(mz, -MAG_MAX_T, MAG_MAX_T) and mx * mx + my * my + mz * mz > 0.0
                and _finite_in(ms[M_DECL], -4.0, 4.0) and _finite_in(ms[M_MAG_LAG], -1e-9, MAX_DELAY_S)):
            k = _free_row(e.mag)
            e.mag[k, 0] = max(t - ms[M_MAG_LAG], e.t_filter)
            e.mag[k, 1] = mx * GAUSS_PER_TESLA
            e.mag[k, 2] = my * GAUSS_PER_TESLA
            e.mag[k, 3] = mz * GAUSS_PER_TESLA
            e.decl = ms[M_DECL]
            e.last_mag_rx_t = t
            e.faults &= ~FAULT_MAG
        else:
            e.faults |= FAULT_MAG
            e.events |= EV_BAD_INPUT
    if flags & NEW_GPS:
        ok = _finite_in(ms[M_GPS_LAG], -1e-9, MAX_DELAY_S)
        for i in range(3):
            ok = ok and _finite_in(ms[M_GPS_POS + i], -GPS_POS_MAX, GPS_POS_MAX)
            ok = ok and _finite_in(ms[M_GPS_VEL + i], -GPS_VEL_MAX, GPS_VEL_MAX)
        if ok:
            k = _free_row(e.gps)
            lag = 0.001 * g[G_GPS_DELAY] if g[G_GPS_DELAY] > 0.0 else ms[M_GPS_LAG]
            e.gps[k, G_T] = max(t - lag, e.t_filter)
            for i in range(3):
                e.gps[k, G_POS + i] = ms[M_GPS_POS + i]
                e.gps[k, G_VEL + i] = ms[M_GPS_VEL + i]
            e.gps[k, G_HACC] = ms[M_GPS_HACC] if _finite_in(ms[M_GPS_HACC], 0.0, 1e4) else 0.0
            e.gps[k, G_VACC] = ms[M_GPS_VACC] if _finite_in(ms[M_GPS_VACC], 0.0, 1e4) else 0.0
            e.gps[k, G_SACC] = ms[M_GPS_SACC] if _finite_in(ms[M_GPS_SACC], 0.0, 1e4) else 0.0
            e.last_gps_rx_t = t
            e.faults &= ~FAULT_GPS
        else:
            e.faults |= FAULT_GPS
            e.events |= EV_BAD_INPUT
    if flags & NEW_TAS:
        tas = ms[M_TAS]
        if _finite_in(tas, -1e-9, 400.0):
            k = _free_row(e.tas)
            e.tas[k, 0] = t - TAS_DELAY_S
            e.tas[k, 1] = tas
            e.last_tas_rx_t = t
            e.faults &= ~FAULT_TAS
        else:
            e.faults |= FAULT_TAS
            e.events |= EV_BAD_INPUT


@njit(cache=True)
def _initialise(e, g, gps_lag: float, mag_lag: float) -> None:
    """Attitude from the mean specific force and the magnetometer; states and covariance
    at their initial values (EKF3 CovarianceInit); the fusion horizon's delay from the
    sensor lags."""
    n = max(e.align_n, 1)
    fx, fy, fz = e.align_f[0] / n, e.align_f[1] / n, e.align_f[2] / n
    roll = math.atan2(-fy, -fz)
    pitch = math.atan2(fx, math.sqrt(fy * fy + fz * fz))
    mx, my, mz = e.align_m[0], e.align_m[1], e.align_m[2]
    q = from_euler(roll, pitch, mag_heading(mx, my, mz, roll, pitch, e.decl))
    e.q[0], e.q[1], e.q[2], e.q[3] = q
    for i in range(3):
        e.vel[i] = e.pos[i] = e.bg[i] = e.ba[i] = e.mag_b[i] = 0.0
    e.wind[0] = e.wind[1] = 0.0
    P = e.P
    for i in range(N_E):
        for j in range(N_E):
            P[i, j] = 0.0
    for i in range(3):
        P[E_TH + i, E_TH + i] = INIT_ATT_SIGMA ** 2
        P[E_BG + i, E_BG + i] = INIT_GBIAS_SIGMA ** 2
        P[E_BA + i, E_BA + i] = (ACCEL_BIAS_LIM_SCALER * g[G_EK3_ACC_BIAS_LIM]) ** 2
    P[E_V, E_V] = P[E_V + 1, E_V + 1] = g[G_EK3_VELNE_M_NSE] ** 2
    P[E_V + 2, E_V + 2] = g[G_EK3_VELD_M_NSE] ** 2
    P[E_P, E_P] = P[E_P + 1, E_P + 1] = g[G_EK3_POSNE_M_NSE] ** 2
    P[E_P + 2, E_P + 2] = g[G_EK3_ALT_M_NSE] ** 2
    reset_mag_field_nb(e, mx, my, mz, g[G_EK3_MAG_M_NSE] ** 2)
    nominal_dt = e.imu_dt * max(1.0, math.ceil((EKF_TARGET_DT_S - 0.5 * e.imu_dt) / e.imu_dt - 1e-9))
    e.dt_ekf = nominal_dt
    delay = max(0.001 * g[G_EK3_HGT_DELAY], gps_lag, mag_lag, TAS_DELAY_S if e.fly_forward else 0.0)
    e.delay_steps = min(int(math.ceil(delay / nominal_dt - 1e-6)), N_IMU - 2)
    e.imu_head = e.imu_count = 0
    reset_downsampler_nb(e)
    e.last_known_pos[0] = e.last_known_pos[1] = 0.0
    e.aiding = AID_NONE
    e.initialised = 1
    e.init_t = e.t_now
    e.t_filter = e.t_now
    t = e.t_now
    e.last_hgt_pass_t = e.last_pos_pass_t = e.last_vel_pass_t = e.last_mag_pass_t = t
    e.last_tas_pass_t = e.last_const_pos_t = e.last_innov_pass_t = e.last_innov_high_t = -1e9
    e.last_mag_fuse_t = -1e9
    e.pos_d_takeoff = 0.0
    output_reset_nb(e)
    e.events |= EV_INITIALISED


@njit(cache=True)
def _filter_step(e, g, k_new: int) -> None:
    k = delayed_index_nb(e)
    dt, da, dv, r = predict_states_nb(e, k)
    e.acc_dt_rate = math.sqrt(da[0] ** 2 + da[1] ** 2 + da[2] ** 2) / max(dt, 1e-6)
    for i in range(3):
        e.rate_b[i] = da[i] / max(dt, 1e-6)
    for i in range(3):   # filtered NED acceleration (EKF3 velDotNEDfilt), for the GPS noise
        a = (r[3 * i] * dv[0] + r[3 * i + 1] * dv[1] + r[3 * i + 2] * dv[2]) / max(dt, 1e-6)
        if i == 2:
            a += 9.80665
        e.acc_nav[i] += (a - e.acc_nav[i]) * ACC_NAV_FILTER
    e.acc_nav_mag = math.sqrt(e.acc_nav[0] ** 2 + e.acc_nav[1] ** 2 + e.acc_nav[2] ** 2)
    update_inhibit_nb(e)
    process_noise_nb(e, dt, g[G_EK3_GYRO_P_NSE], g[G_EK3_ACC_P_NSE], g[G_EK3_GBIAS_P_NSE],
                     g[G_EK3_ABIAS_P_NSE], g[G_EK3_MAGE_P_NSE], g[G_EK3_MAGB_P_NSE],
                     g[G_EK3_WIND_P_NSE], g[G_EK3_WIND_PSCALE], e.q_var)
    predict_covariance_nb(e, g, dt, da, dv, r, e.q_var)
    fuse_mag_nb(e, g)
    fuse_gps_due_nb(e, g)
    fuse_baro_nb(e, g)
    fuse_air_nb(e, g)
    fuse_beta_nb(e, g)
    update_aiding_nb(e, g)
    e.tilt_var = tilt_variance_nb(e)
    if not e.tilt_aligned and e.tilt_var < TILT_ALIGN_VAR:
        e.tilt_aligned = 1
        e.events |= EV_TILT_ALIGNED
    elif e.tilt_aligned and not e.yaw_aligned:
        e.yaw_aligned = 1
        e.events |= EV_YAW_ALIGNED
    if not e.bias_learned and e.tilt_aligned:
        P = e.P
        if max(P[E_BG, E_BG], P[E_BG + 1, E_BG + 1], P[E_BG + 2, E_BG + 2]) <= BIAS_LEARNT_VAR:
            e.bias_learned = 1
    output_correct_nb(e, k, k_new, g[G_EK3_TAU_OUTPUT])


@njit(cache=True)
def _states_finite(e) -> bool:
    for i in range(4):
        if not math.isfinite(e.q[i]) or not math.isfinite(e.oq[i]):
            return False
    for i in range(3):
        if not (math.isfinite(e.vel[i]) and math.isfinite(e.pos[i]) and math.isfinite(e.bg[i])
                and math.isfinite(e.ba[i]) and math.isfinite(e.mag_e[i])
                and math.isfinite(e.ovel[i]) and math.isfinite(e.opos[i])):
            return False
    for i in range(N_E):
        if not math.isfinite(e.P[i, i]):
            return False
    return True


@njit(cache=True)
def _bootstrap(e, g, ms, ax: float, ay: float, az: float) -> None:
    """Before initialisation: wait START_DELAY_S, then average the specific force over
    BOOTSTRAP_S with a magnetometer sample in hand."""
    km = -1
    for k in range(N_MAG):
        if e.mag[k, 0] >= 0.0:
            km = k
    if km >= 0:
        e.align_m[0], e.align_m[1], e.align_m[2] = e.mag[km, 1], e.mag[km, 2], e.mag[km, 3]
        e.align_mag = 1
    for k in range(N_MAG):
        e.mag[k, 0] = -1.0
    for k in range(N_BARO):
        e.baro[k, 0] = -1.0
    for k in range(N_GPS):
        e.gps[k, 0] = -1.0
    if e.t_now < START_DELAY_S:
        return
    e.align_f[0] += ax
    e.align_f[1] += ay
    e.align_f[2] += az
    e.align_n += 1
    if e.align_n * e.imu_dt >= BOOTSTRAP_S - 1e-9 and e.align_mag:
        lag = DEFAULT_GPS_DELAY_S if e.last_gps_rx_t <= 0.0 else ms[M_GPS_LAG]
        if g[G_GPS_DELAY] > 0.0:
            lag = 0.001 * g[G_GPS_DELAY]
        mag_lag = ms[M_MAG_LAG] if _finite_in(ms[M_MAG_LAG], -1e-9, MAX_DELAY_S) else MAG_DELAY_S
        _initialise(e, g, lag, mag_lag)


@njit(cache=True)
def ekf_update_nb(w, g, ms) -> None:
    """One IMU sample of the filter (see the module docstring); ``w``: the workspace
    (a one-element record array), ``g``: the gains, ``ms``: the measurement slots."""
    e = w[0]
    dt = ms[M_DT]
    if not (dt > 0.0 and dt < 0.1):
        e.faults |= FAULT_IMU
        return
    e.t_now += dt
    gx, gy, gz = ms[M_IMU], ms[M_IMU + 1], ms[M_IMU + 2]
    ax, ay, az = ms[M_IMU + 3], ms[M_IMU + 4], ms[M_IMU + 5]
    imu_ok = True
    for v in (gx, gy, gz):
        imu_ok = imu_ok and _finite_in(v, -IMU_GYRO_MAX, IMU_GYRO_MAX)
    for v in (ax, ay, az):
        imu_ok = imu_ok and _finite_in(v, -IMU_ACCEL_MAX, IMU_ACCEL_MAX)
    _store_measurements(e, g, ms, int(ms[M_FLAGS]))
    if not imu_ok:
        e.faults |= FAULT_IMU
        e.events |= EV_BAD_INPUT
        compute_flags_nb(e)
        return
    e.faults &= ~FAULT_IMU
    e.imu_dt = dt
    if not e.initialised:
        _bootstrap(e, g, ms, ax, ay, az)
        compute_flags_nb(e)
        return
    output_predict_nb(e, gx, gy, gz, ax, ay, az, dt)
    if accumulate_imu_nb(e, gx, gy, gz, ax, ay, az, dt):
        k_new = newest_index_nb(e)
        output_store_nb(e, k_new)
        if e.imu_count > e.delay_steps:
            _filter_step(e, g, k_new)
        if not _states_finite(e):
            ekf_reset_nb(w)
            e.faults |= FAULT_STATE
            e.events |= EV_FILTER_RESET
    compute_flags_nb(e)


@njit(cache=True)
def write_estimate_nb(w, st) -> None:
    """The filter's outputs into the fast loop's state slots (autopilot.layout): the
    output predictor's present-time attitude, position and velocity, the filter's IMU
    biases and wind, and its health figures."""
    e = w[0]
    for i in range(4):
        st[S_Q + i] = e.oq[i]
    for i in range(3):
        st[S_POS + i] = e.opos[i]
        st[S_VEL + i] = e.ovel[i]
        st[S_BG + i] = e.bg[i]
        st[S_BA + i] = e.ba[i]
    st[S_WIND] = e.wind[0]
    st[S_WIND + 1] = e.wind[1]
    st[S_TIME] = e.t_now
    st[S_INIT] = 1.0 if e.initialised and e.tilt_aligned and e.yaw_aligned else 0.0
    st[S_ALIGN_T] = e.t_now - e.init_t if e.initialised else 0.0
    st[S_GPS_OK] = 1.0 if e.flags & FLAG_POS_HORIZ_ABS else 0.0
    st[S_TILT_SD] = math.sqrt(max(e.tilt_var, 0.0))
    for i in range(3):
        st[S_VEL_INNOV + i] = e.innov_vel[i]
        st[S_MAG_INNOV + i] = e.innov_mag[i]
    st[S_POS_INNOV] = e.innov_pos[0]
    st[S_POS_INNOV + 1] = e.innov_pos[1]
    st[S_HGT_INNOV] = e.innov_hgt
    st[S_YAW_INNOV] = e.innov_yaw
    st[S_TAS_INNOV] = e.innov_tas
    st[S_VEL_TR] = e.vel_tr
    st[S_POS_TR] = e.pos_tr
    st[S_HGT_TR] = e.hgt_tr
    st[S_MAG_TR] = max(e.mag_tr[0], e.mag_tr[1], e.mag_tr[2], e.yaw_tr, 0.0)   # EKF3's compass ratio
    st[S_TAS_TR] = e.tas_tr
    st[S_EKF_FLAGS] = float(e.flags)
