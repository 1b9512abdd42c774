"""Air data fusion, which makes the wind states observable: true airspeed (an aircraft's
pitot) and the synthetic zero-sideslip measurement (a fixed wing flies coordinated).

Models, with ``v_rel = v - (w_N, w_E, 0)`` and ``v_b = R^T v_rel`` (body axes):

* airspeed ``|v_rel|``: ``d/dv = v_rel / |v_rel|``, ``d/dw = -v_rel[N, E] / |v_rel|``;
* sideslip ``beta = v_b,y / v_b,x`` (zero measured): ``dv_b/ddtheta = [v_b]x``,
  ``dv_b/dv = R^T``, ``dv_b/dw = -R^T[:, N E]``.

EKF3 inhibits the wind states until air data is available; :func:`init_wind_nb` starts
them from the ground velocity less the airspeed along the heading (zero sideslip).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from autopilot.ekf.fusion import fuse_scalar_nb, gate_sq, innovation_variance_nb
from autopilot.ekf.layout import E_TH, E_V, E_W, N_E
from autopilot.ekf.quat import dcm

WIND_INIT_VAR = 8.0                 # (m/s)^2 per axis when the wind states start
BETA_NOISE_VAR = 0.03               # EKF3 R_BETA (rad^2)
BETA_MIN_AIRSPEED_M_S = 5.0         # below this the sideslip is not fused
AIRSPEED_MIN_M_S = 1.0


@njit(cache=True)
def init_wind_nb(e, tas: float) -> None:
    r = dcm(e.q[0], e.q[1], e.q[2], e.q[3])
    hx, hy = r[0], r[3]                    # body x axis in NED, horizontal part
    n = math.hypot(hx, hy)
    if n > 1e-3:
        hx, hy = hx / n, hy / n
    e.wind[0] = e.vel[0] - tas * hx
    e.wind[1] = e.vel[1] - tas * hy
    for i in (E_W, E_W + 1):
        for j in range(N_E):
            e.P[i, j] = 0.0
            e.P[j, i] = 0.0
        e.P[i, i] = WIND_INIT_VAR


@njit(cache=True)
def fuse_airspeed_nb(e, tas: float, r_var: float, gate_cs: float) -> bool:
    vn, ve, vd = e.vel[0] - e.wind[0], e.vel[1] - e.wind[1], e.vel[2]
    h = math.sqrt(vn * vn + ve * ve + vd * vd)
    if h < AIRSPEED_MIN_M_S:
        return False
    e.h_idx[0], e.h_val[0] = E_V, vn / h
    e.h_idx[1], e.h_val[1] = E_V + 1, ve / h
    e.h_idx[2], e.h_val[2] = E_V + 2, vd / h
    e.h_idx[3], e.h_val[3] = E_W, -vn / h
    e.h_idx[4], e.h_val[4] = E_W + 1, -ve / h
    innov = tas - h
    e.innov_tas = innov
    e.var_tas = innovation_variance_nb(e, np.int64(5), r_var)
    e.tas_tr = innov * innov / (gate_sq(gate_cs) * e.var_tas)
    if e.tas_tr >= 1.0:
        return False
    return fuse_scalar_nb(e, np.int64(5), innov, r_var, np.int64(0))


@njit(cache=True)
def fuse_sideslip_nb(e, mask: int) -> bool:
    """Fuse zero sideslip (``mask``: states it must not correct)."""
    r = dcm(e.q[0], e.q[1], e.q[2], e.q[3])
    vn, ve, vd = e.vel[0] - e.wind[0], e.vel[1] - e.wind[1], e.vel[2]
    bx = r[0] * vn + r[3] * ve + r[6] * vd
    by = r[1] * vn + r[4] * ve + r[7] * vd
    bz = r[2] * vn + r[5] * ve + r[8] * vd
    if bx < BETA_MIN_AIRSPEED_M_S:
        return False
    inv = 1.0 / (bx * bx)
    # rows of dv_b: attitude [v_b]x, velocity R^T, wind -R^T (N, E columns)
    dx_th = (0.0, -bz, by)
    dy_th = (bz, 0.0, -bx)
    n = 0
    for j in range(3):
        e.h_idx[n] = E_TH + j
        e.h_val[n] = (dy_th[j] * bx - by * dx_th[j]) * inv
        n += 1
    for j in range(3):
        e.h_idx[n] = E_V + j
        e.h_val[n] = (r[3 * j + 1] * bx - by * r[3 * j]) * inv
        n += 1
    for j in range(2):
        e.h_idx[n] = E_W + j
        e.h_val[n] = -(r[3 * j + 1] * bx - by * r[3 * j]) * inv
        n += 1
    innov = -by / bx
    e.innov_beta = innov
    r_var = BETA_NOISE_VAR
    s = innovation_variance_nb(e, np.int64(n), r_var)
    e.beta_tr = innov * innov / (gate_sq(500.0) * s)
    innov = max(-0.5, min(0.5, innov))        # EKF3 clips the sideslip innovation
    return fuse_scalar_nb(e, np.int64(n), innov, r_var, np.int64(mask))
