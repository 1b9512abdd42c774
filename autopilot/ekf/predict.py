"""Prediction: IMU samples down-sampled to the filter step, the strapdown equations on the
delayed horizon, and the error-state covariance prediction ``P <- F P F^T + Q``.

Down-sampling (EKF3's ``readIMUData``): delta angles are accumulated as a rotation,
delta velocities rotated into the attitude at the start of the accumulation, until the
accumulated interval reaches the filter step (``EKF_TARGET_DT_S`` less half an IMU
interval: 12.5 ms from 400 Hz samples).

Error-state transition over one step of length ``dt`` with bias-corrected delta angle
``dA`` and delta velocity ``dV`` (body) and the attitude ``R`` at the start of the step
(body-frame attitude error, so ``F = I + A`` with A non-zero in the first nine rows):

    dtheta' = (I - [dA]x) dtheta - dt dbg
    dv'     = dv - R [dV]x dtheta - dt R dba
    dp'     = dp + dt dv + dt/2 (- R [dV]x dtheta - dt R dba)

so ``F P F^T = P + A P + (A P)^T + A P A^T`` costs a few thousand multiply-adds instead
of two dense 23 x 23 products.  Process noise as EKF3's (``CovariancePrediction``): the
gyro and accelerometer noise enter as ``(dt N)^2`` on the attitude and velocity errors,
the bias, magnetic field and wind random walks as ``(dt N)^2`` per step.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from autopilot.ekf.layout import (E_BA, E_BG, E_ME, E_MB, E_P, E_TH, E_V, E_W,
                                  EKF_TARGET_DT_S, N_E, N_IMU)
from autopilot.ekf.quat import dcm, qexp, qlog, qmul, qnorm

GRAVITY = 9.80665
# variance limits (EKF3 ConstrainVariances, in our units)
VAR_MAX_ATT = 1.0                    # rad^2
VAR_MAX_VEL = 1.0e3                  # (m/s)^2
VAR_MAX_POS = 1.0e6                  # m^2
VAR_MAX_GBIAS = 0.175 ** 2           # (rad/s)^2: EKF3's sq(0.175 dt) on delta-angle bias
VAR_MAX_ABIAS = 10.0                 # (m/s^2)^2
VAR_MAX_MAG = 0.01                   # gauss^2
VAR_MAX_WIND = 400.0                 # (m/s)^2
VAR_MIN = 0.0


@njit(cache=True)
def reset_downsampler_nb(e) -> None:
    e.acc_q[0], e.acc_q[1], e.acc_q[2], e.acc_q[3] = 1.0, 0.0, 0.0, 0.0
    e.acc_dv[0] = e.acc_dv[1] = e.acc_dv[2] = 0.0
    e.acc_dt = 0.0


@njit(cache=True)
def accumulate_imu_nb(e, gx: float, gy: float, gz: float, ax: float, ay: float, az: float,
                      dt: float) -> bool:
    """Add one IMU sample (mean rate rad/s and specific force m/s^2 over ``dt``); when a
    filter step's worth is in, push it into the ring and return True."""
    r = dcm(e.acc_q[0], e.acc_q[1], e.acc_q[2], e.acc_q[3])
    dvx, dvy, dvz = ax * dt, ay * dt, az * dt
    e.acc_dv[0] += r[0] * dvx + r[1] * dvy + r[2] * dvz
    e.acc_dv[1] += r[3] * dvx + r[4] * dvy + r[5] * dvz
    e.acc_dv[2] += r[6] * dvx + r[7] * dvy + r[8] * dvz
    d = qexp(gx * dt, gy * dt, gz * dt)
    q = qnorm(*qmul(e.acc_q[0], e.acc_q[1], e.acc_q[2], e.acc_q[3], d[0], d[1], d[2], d[3]))
    e.acc_q[0], e.acc_q[1], e.acc_q[2], e.acc_q[3] = q
    e.acc_dt += dt
    if e.acc_dt < EKF_TARGET_DT_S - 0.5 * dt:
        return False
    k = e.imu_head
    da = qlog(q[0], q[1], q[2], q[3])
    e.imu[k, 0] = e.t_now
    for i in range(3):
        e.imu[k, 1 + i] = da[i]
        e.imu[k, 4 + i] = e.acc_dv[i]
    e.imu[k, 7] = e.acc_dt
    e.imu_head = (k + 1) % N_IMU
    e.imu_count += 1
    reset_downsampler_nb(e)
    return True


@njit(cache=True)
def delayed_index_nb(e) -> int:
    """Ring index of the sample on the fusion horizon (``delay_steps`` before the newest)."""
    return (e.imu_head - 1 - e.delay_steps) % N_IMU


@njit(cache=True)
def newest_index_nb(e) -> int:
    return (e.imu_head - 1) % N_IMU


@njit(cache=True)
def predict_states_nb(e, k: int) -> tuple:
    """Strapdown step of the nominal states with IMU ring entry ``k``; returns what the
    covariance step needs: (dt, corrected dA (3), dV (3), R at the start (9))."""
    s = e.imu[k]
    dt = s[7]
    dax, day, daz = s[1] - e.bg[0] * dt, s[2] - e.bg[1] * dt, s[3] - e.bg[2] * dt
    dvx, dvy, dvz = s[4] - e.ba[0] * dt, s[5] - e.ba[1] * dt, s[6] - e.ba[2] * dt
    r = dcm(e.q[0], e.q[1], e.q[2], e.q[3])
    dvn = r[0] * dvx + r[1] * dvy + r[2] * dvz
    dve = r[3] * dvx + r[4] * dvy + r[5] * dvz
    dvd = r[6] * dvx + r[7] * dvy + r[8] * dvz + GRAVITY * dt
    d = qexp(dax, day, daz)
    q = qnorm(*qmul(e.q[0], e.q[1], e.q[2], e.q[3], d[0], d[1], d[2], d[3]))
    e.q[0], e.q[1], e.q[2], e.q[3] = q
    v0n, v0e, v0d = e.vel[0], e.vel[1], e.vel[2]
    e.vel[0] += dvn
    e.vel[1] += dve
    e.vel[2] += dvd
    e.pos[0] += 0.5 * (v0n + e.vel[0]) * dt
    e.pos[1] += 0.5 * (v0e + e.vel[1]) * dt
    e.pos[2] += 0.5 * (v0d + e.vel[2]) * dt
    e.t_filter = s[0]
    e.n_predict += 1
    return dt, (dax, day, daz), (dvx, dvy, dvz), r


@njit(cache=True)
def _a_rows(src, col: int, dt: float, da, m, nm, out, orow_off: int, ocol: int) -> None:
    """out[orow_off + r, ocol] = sum_k A[r, k] src(k, col) for the nine rows of A, where
    ``src`` is a 2-D array read as src[k, col].  ``m`` = -R [dV]x, ``nm`` = -dt R (3x3,
    row-major tuples)."""
    th0, th1, th2 = src[E_TH, col], src[E_TH + 1, col], src[E_TH + 2, col]
    b0, b1, b2 = src[E_BA, col], src[E_BA + 1, col], src[E_BA + 2, col]
    # rows theta: -[dA]x theta - dt bg
    out[orow_off + 0, ocol] = (da[2] * th1 - da[1] * th2) - dt * src[E_BG, col]
    out[orow_off + 1, ocol] = (da[0] * th2 - da[2] * th0) - dt * src[E_BG + 1, col]
    out[orow_off + 2, ocol] = (da[1] * th0 - da[0] * th1) - dt * src[E_BG + 2, col]
    for i in range(3):
        v = (m[3 * i] * th0 + m[3 * i + 1] * th1 + m[3 * i + 2] * th2
             + nm[3 * i] * b0 + nm[3 * i + 1] * b1 + nm[3 * i + 2] * b2)
        out[orow_off + 3 + i, ocol] = v
        out[orow_off + 6 + i, ocol] = dt * src[E_V + i, col] + 0.5 * dt * v


@njit(cache=True)
def predict_covariance_nb(e, g, dt: float, da, dv, r, q_var) -> None:
    """``P <- F P F^T + Q``; ``q_var``: the 23 process-noise variances of this step."""
    P = e.P
    # m = -R [dV]x ; nm = -dt R
    m = (-(r[1] * dv[2] - r[2] * dv[1]), -(r[2] * dv[0] - r[0] * dv[2]), -(r[0] * dv[1] - r[1] * dv[0]),
         -(r[4] * dv[2] - r[5] * dv[1]), -(r[5] * dv[0] - r[3] * dv[2]), -(r[3] * dv[1] - r[4] * dv[0]),
         -(r[7] * dv[2] - r[8] * dv[1]), -(r[8] * dv[0] - r[6] * dv[2]), -(r[6] * dv[1] - r[7] * dv[0]))
    nm = (-dt * r[0], -dt * r[1], -dt * r[2], -dt * r[3], -dt * r[4], -dt * r[5],
          -dt * r[6], -dt * r[7], -dt * r[8])
    B = e.work_b            # B = A P, 9 x 23
    for c in range(N_E):
        _a_rows(P, c, dt, da, m, nm, B, np.int64(0), c)
    Bt = e.work_bt          # (A P)^T as 23 x 9 for the second product
    for a in range(9):
        for c in range(N_E):
            Bt[c, a] = B[a, c]
    C = e.work_c            # C = A (A P)^T = A P A^T (symmetric), 9 x 9
    for a in range(9):
        _a_rows(Bt, a, dt, da, m, nm, C, np.int64(0), a)
    for a in range(9):
        for c in range(N_E):
            P[a, c] += B[a, c]
            P[c, a] += B[a, c]
    for a in range(9):
        for b in range(9):
            P[a, b] += C[a, b]
    for i in range(N_E):
        P[i, i] += q_var[i]
    decouple_inhibited_nb(e)
    constrain_covariance_nb(e)


@njit(cache=True)
def decouple_inhibited_nb(e) -> None:
    """Inhibited states (``e.inhibit``) take no part in the filter: their covariance
    rows and columns are zero but for the variance, which is kept for when they are
    learnt again (EKF3 excludes them from the state, freezing an unobservable
    accelerometer-bias axis the same way)."""
    mask = e.inhibit
    if mask == 0:
        return
    P = e.P
    for i in range(N_E):
        if (mask >> i) & 1:
            v = P[i, i]
            for j in range(N_E):
                P[i, j] = 0.0
                P[j, i] = 0.0
            P[i, i] = v


@njit(cache=True)
def constrain_covariance_nb(e) -> None:
    """Symmetric, with every variance inside its physical range (a variance driven below
    zero by rounding is reset to zero with its row and column)."""
    P = e.P
    for i in range(N_E):
        for j in range(i + 1, N_E):
            v = 0.5 * (P[i, j] + P[j, i])
            P[i, j] = v
            P[j, i] = v
    for i in range(N_E):
        if i < E_V:
            hi = VAR_MAX_ATT
        elif i < E_P:
            hi = VAR_MAX_VEL
        elif i < E_BG:
            hi = VAR_MAX_POS
        elif i < E_BA:
            hi = VAR_MAX_GBIAS
        elif i < E_ME:
            hi = VAR_MAX_ABIAS
        elif i < E_W:
            hi = VAR_MAX_MAG
        else:
            hi = VAR_MAX_WIND
        if not P[i, i] > VAR_MIN:           # also catches NaN
            for j in range(N_E):
                P[i, j] = 0.0
                P[j, i] = 0.0
            P[i, i] = 0.0
        elif P[i, i] > hi:
            P[i, i] = hi


@njit(cache=True)
def process_noise_nb(e, dt: float, gyro_nse: float, acc_nse: float, gbias_nse: float,
                     abias_nse: float, mage_nse: float, magb_nse: float, wind_nse: float,
                     wind_pscale: float, q_var) -> None:
    """The process-noise variances of one step into ``q_var`` (EKF3's forms; none for
    the inhibited states)."""
    for i in range(3):
        q_var[E_TH + i] = (dt * gyro_nse) ** 2
        q_var[E_V + i] = (dt * acc_nse) ** 2
        q_var[E_P + i] = 0.0
        q_var[E_BG + i] = (dt * gbias_nse) ** 2
        q_var[E_BA + i] = (dt * abias_nse) ** 2
        q_var[E_ME + i] = (dt * mage_nse) ** 2
        q_var[E_MB + i] = (dt * magb_nse) ** 2
    w = dt * wind_nse * (1.0 + wind_pscale * abs(e.vel[2]))
    q_var[E_W] = q_var[E_W + 1] = w * w
    for i in range(N_E):                      # inhibited states do not random-walk
        if (e.inhibit >> i) & 1:
            q_var[i] = 0.0


@njit(cache=True)
def tilt_variance_nb(e) -> float:
    """Variance of the tilt (roll/pitch) error: the attitude-error covariance projected on
    the earth's horizontal axes, rad^2 (EKF3's tiltErrorVariance)."""
    r = dcm(e.q[0], e.q[1], e.q[2], e.q[3])
    P = e.P
    total = 0.0
    for row in range(2):          # earth N and E components of R dtheta
        a0, a1, a2 = r[3 * row], r[3 * row + 1], r[3 * row + 2]
        v = (a0 * (a0 * P[0, 0] + a1 * P[1, 0] + a2 * P[2, 0])
             + a1 * (a0 * P[0, 1] + a1 * P[1, 1] + a2 * P[2, 1])
             + a2 * (a0 * P[0, 2] + a1 * P[1, 2] + a2 * P[2, 2]))
        total += v
    return total


@njit(cache=True)
def finite3(a: float, b: float, c: float) -> bool:
    return math.isfinite(a) and math.isfinite(b) and math.isfinite(c)
