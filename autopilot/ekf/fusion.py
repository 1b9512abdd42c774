"""Measurement update: one scalar at a time (EKF3's sequential fusion), on the error state.

A measurement row is given sparse, as ``e.h_idx[:n]`` / ``e.h_val[:n]`` (the error states
it depends on and its partial derivatives).  :func:`fuse_scalar_nb` computes the Kalman
gain from the current covariance, updates ``P = P - K (H P)`` (kept symmetric and
positive by :func:`autopilot.ekf.predict.constrain_covariance_nb`) and injects the error
estimate into the nominal states (the attitude error as a rotation, the rest added), so
the next scalar sees the updated states -- innovations are always taken against the
current estimate.

Models here: GPS velocity NED and horizontal position, and height (barometer, or the
constant-position pseudo-measurement when no absolute aiding is available).  Gates are
in standard deviations (EKF3's ``*_I_GATE`` parameters / 100, at least 1).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from autopilot.ekf.layout import E_BA, E_BG, E_MB, E_ME, E_P, E_TH, E_V, E_W, N_E  # noqa: F401
from autopilot.ekf.predict import constrain_covariance_nb
from autopilot.ekf.quat import qexp, qmul, qnorm


@njit(cache=True)
def innovation_variance_nb(e, n: int, r_var: float) -> float:
    """H P H^T + R for the measurement row in ``e.h_idx[:n]``, ``e.h_val[:n]``."""
    s = r_var
    P = e.P
    for a in range(n):
        ia, va = e.h_idx[a], e.h_val[a]
        for b in range(n):
            s += va * P[ia, e.h_idx[b]] * e.h_val[b]
    return s


@njit(cache=True)
def inject_nb(e, dx) -> None:
    """Add an error-state estimate to the nominal states."""
    d = qexp(dx[E_TH], dx[E_TH + 1], dx[E_TH + 2])
    q = qnorm(*qmul(e.q[0], e.q[1], e.q[2], e.q[3], d[0], d[1], d[2], d[3]))
    e.q[0], e.q[1], e.q[2], e.q[3] = q
    for i in range(3):
        e.vel[i] += dx[E_V + i]
        e.pos[i] += dx[E_P + i]
        e.bg[i] += dx[E_BG + i]
        e.ba[i] += dx[E_BA + i]
        e.mag_e[i] += dx[E_ME + i]
        e.mag_b[i] += dx[E_MB + i]
    e.wind[0] += dx[E_W]
    e.wind[1] += dx[E_W + 1]


@njit(cache=True)
def fuse_scalar_nb(e, n: int, innov: float, r_var: float, extra_mask: int) -> bool:
    """Fuse one scalar with innovation ``innov`` = measured - predicted and noise variance
    ``r_var``.  States whose bit is set in ``e.inhibit | extra_mask`` are not corrected
    (inhibited wind or magnetic states, unobservable bias axes) but keep their
    correlations (a Schmidt "consider" update).  False (nothing changed) if the innovation
    variance is not larger than the noise, i.e. the covariance has lost positive
    definiteness, or the innovation is not finite."""
    P = e.P
    ph = e.ph
    for i in range(N_E):
        acc = 0.0
        for a in range(n):
            acc += P[i, e.h_idx[a]] * e.h_val[a]
        ph[i] = acc
    s = r_var
    for a in range(n):
        s += e.h_val[a] * ph[e.h_idx[a]]
    if not s > r_var or not math.isfinite(innov):
        return False
    mask = e.inhibit | extra_mask
    inv = 1.0 / s
    # P <- P - K H P - (K H P)^T + K S K^T with the gains of inhibited states zero:
    # P_ij -= ph_i ph_j / s unless both i and j are inhibited
    for i in range(N_E):
        ki = ph[i] * inv
        if ki == 0.0:
            continue
        i_off = (mask >> i) & 1
        for j in range(N_E):
            if i_off and (mask >> j) & 1:
                continue
            P[i, j] -= ki * ph[j]
    for i in range(N_E):
        ph[i] = 0.0 if (mask >> i) & 1 else ph[i] * inv * innov    # the correction K innov
    inject_nb(e, ph)
    constrain_covariance_nb(e)
    e.n_fused += 1
    return True


@njit(cache=True)
def set_row1_nb(e, idx: int, val: float) -> int:
    e.h_idx[0] = idx
    e.h_val[0] = val
    return 1


@njit(cache=True)
def gate_sq(gate_cs: float) -> float:
    """Square of a gate given in hundredths of a standard deviation (at least 1 SD)."""
    g = max(0.01 * gate_cs, 1.0)
    return g * g


@njit(cache=True)
def fuse_gps_nb(e, k: int, r_vel_ne: float, r_vel_d: float, r_pos: float,
                vel_gate_cs: float, pos_gate_cs: float, use_vel_d: bool, fuse_pos: bool) -> tuple:
    """Test and fuse GPS ring entry ``k``: velocity (N, E and optionally D) and horizontal
    position.  Returns (velocity passed, position passed); test ratios and innovations are
    left in the workspace.  The velocity components are gated together, the position
    components together (EKF3's velTestRatio / posTestRatio)."""
    gps = e.gps[k]
    P = e.P
    nv = 3 if use_vel_d else 2
    num = 0.0
    den = 0.0
    for i in range(3):
        innov = gps[4 + i] - e.vel[i]
        r = r_vel_ne if i < 2 else r_vel_d
        e.innov_vel[i] = innov
        e.var_vel[i] = P[E_V + i, E_V + i] + r
        if i < nv:
            num += innov * innov
            den += e.var_vel[i]
    e.vel_tr = num / (gate_sq(vel_gate_cs) * den)
    num = den = 0.0
    for i in range(2):
        innov = gps[1 + i] - e.pos[i]
        e.innov_pos[i] = innov
        e.var_pos[i] = P[E_P + i, E_P + i] + r_pos
        num += innov * innov
        den += e.var_pos[i]
    e.pos_tr = num / (gate_sq(pos_gate_cs) * den)
    vel_ok = e.vel_tr < 1.0
    pos_ok = e.pos_tr < 1.0
    if vel_ok:
        for i in range(nv):
            n = set_row1_nb(e, E_V + i, 1.0)
            fuse_scalar_nb(e, np.int64(n), gps[4 + i] - e.vel[i], r_vel_ne if i < 2 else r_vel_d, np.int64(0))
    if pos_ok and fuse_pos:
        for i in range(2):
            n = set_row1_nb(e, E_P + i, 1.0)
            fuse_scalar_nb(e, np.int64(n), gps[1 + i] - e.pos[i], r_pos, np.int64(0))
    return vel_ok, pos_ok


@njit(cache=True)
def fuse_height_nb(e, down_m: float, r_var: float, gate_cs: float, limit: float) -> bool:
    """Fuse a measurement of the down position (height below the datum, m); it passes
    with a test ratio below ``limit`` (1, or 3 at rest without aiding: EKF3)."""
    innov = down_m - e.pos[2]
    e.innov_hgt = innov
    e.var_hgt = e.P[E_P + 2, E_P + 2] + r_var
    e.hgt_tr = innov * innov / (gate_sq(gate_cs) * e.var_hgt)
    if e.hgt_tr >= limit:
        return False
    n = set_row1_nb(e, E_P + 2, 1.0)
    fuse_scalar_nb(e, np.int64(n), innov, r_var, np.int64(0))
    return True


@njit(cache=True)
def fuse_constant_position_nb(e, r_var: float, mask: int) -> None:
    """AID_NONE: the last known horizontal position as a measurement (EK3_NOAID_M_NSE
    when armed, 0.5 m at rest), which keeps velocity and tilt errors bounded without
    aiding; ``mask``: states it must not teach (EKF3: the accelerometer biases and the
    gyro bias axis near vertical)."""
    for i in range(2):
        innov = e.last_known_pos[i] - e.pos[i]
        e.innov_pos[i] = innov
        e.var_pos[i] = e.P[E_P + i, E_P + i] + r_var
        n = set_row1_nb(e, E_P + i, 1.0)
        fuse_scalar_nb(e, np.int64(n), innov, r_var, np.int64(mask))
