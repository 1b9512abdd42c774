"""Magnetometer fusion: heading (on the ground, before the field is learnt), the 3-axis
field (in flight, learning the earth field and the body's hard-iron bias), and the
declination (which keeps the learnt earth field pointing where the world model says).

Measurement models (body-frame attitude error ``dtheta``, so the true attitude is
``R (I + [dtheta]x)``):

* 3-axis: ``m = R^T m_e + m_b``; ``dm/ddtheta = [R^T m_e]x``, ``dm/dm_e = R^T``,
  ``dm/dm_b = I``;
* heading (3-2-1 yaw): for an earth-frame rotation error ``phi = R dtheta``,
  ``dyaw/dphi = (-r00 r20, -r10 r20, r00^2 + r10^2) / (r00^2 + r10^2)``;
* declination: ``atan2(m_e,E, m_e,N)``.

Units: gauss (the autopilot receives tesla; 1 T = 10^4 gauss), rad.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from autopilot.ekf.fusion import fuse_scalar_nb, gate_sq, innovation_variance_nb
from autopilot.ekf.layout import E_MB, E_ME, E_TH, E_W
from autopilot.ekf.quat import dcm, euler, mag_heading, wrap_pi

DECLINATION_NOISE_RAD = 0.34        # EKF3 FuseDeclination(0.34f)


@njit(cache=True)
def _mag_row(e, a: int, r, mb0: float, mb1: float, mb2: float) -> int:
    """Jacobian row of body axis ``a`` into e.h_idx/h_val; (mb0, mb1, mb2) = R^T m_e."""
    if a == 0:
        hth = (0.0, -mb2, mb1)
    elif a == 1:
        hth = (mb2, 0.0, -mb0)
    else:
        hth = (-mb1, mb0, 0.0)
    n = 0
    for j in range(3):
        e.h_idx[n] = E_TH + j
        e.h_val[n] = hth[j]
        n += 1
    for j in range(3):
        e.h_idx[n] = E_ME + j
        e.h_val[n] = r[3 * j + a]
        n += 1
    e.h_idx[n] = E_MB + a
    e.h_val[n] = 1.0
    return n + 1


@njit(cache=True)
def fuse_mag3_nb(e, mx: float, my: float, mz: float, r_var: float, gate_cs: float) -> bool:
    """Fuse a 3-axis field sample (gauss, body); all three axes are tested first and the
    sample is rejected if any fails its gate (EKF3 FuseMagnetometer)."""
    r = dcm(e.q[0], e.q[1], e.q[2], e.q[3])
    me = e.mag_e
    mb = (r[0] * me[0] + r[3] * me[1] + r[6] * me[2],
          r[1] * me[0] + r[4] * me[1] + r[7] * me[2],
          r[2] * me[0] + r[5] * me[1] + r[8] * me[2])
    meas = (mx, my, mz)
    g2 = gate_sq(gate_cs)
    ok = True
    for a in range(3):
        n = _mag_row(e, a, r, mb[0], mb[1], mb[2])
        e.var_mag[a] = innovation_variance_nb(e, np.int64(n), r_var)
        e.innov_mag[a] = meas[a] - (mb[a] + e.mag_b[a])
        e.mag_tr[a] = e.innov_mag[a] ** 2 / (g2 * e.var_mag[a])
        if e.mag_tr[a] >= 1.0:
            ok = False
    if not ok:
        return False
    for a in range(3):
        r = dcm(e.q[0], e.q[1], e.q[2], e.q[3])
        mb = (r[0] * me[0] + r[3] * me[1] + r[6] * me[2],
              r[1] * me[0] + r[4] * me[1] + r[7] * me[2],
              r[2] * me[0] + r[5] * me[1] + r[8] * me[2])
        n = _mag_row(e, a, r, mb[0], mb[1], mb[2])
        fuse_scalar_nb(e, np.int64(n), meas[a] - (mb[a] + e.mag_b[a]), r_var, np.int64(0))
    return True


@njit(cache=True)
def yaw_from_mag_nb(e, mx: float, my: float, mz: float) -> float:
    """Heading the field sample gives with the current roll and pitch (bias removed)."""
    roll, pitch, _ = euler(e.q[0], e.q[1], e.q[2], e.q[3])
    return mag_heading(mx - e.mag_b[0], my - e.mag_b[1], mz - e.mag_b[2], roll, pitch, e.decl)


@njit(cache=True)
def fuse_yaw_nb(e, yaw_meas: float, r_var: float, gate_cs: float, fuse_on_fail: bool,
                clip: float) -> bool:
    """Fuse a heading measurement (rad, true north); a failed gate still fuses with
    ``fuse_on_fail`` (EKF3 on the ground); the innovation applied is clipped to
    +-``clip``.  True if the gate passed."""
    r = dcm(e.q[0], e.q[1], e.q[2], e.q[3])
    s = r[0] * r[0] + r[3] * r[3]
    if s < 1e-6:                      # pitch near +-90 deg: heading undefined
        return False
    hp = (-r[0] * r[6] / s, -r[3] * r[6] / s, 1.0)
    for j in range(3):
        e.h_idx[j] = E_TH + j
        e.h_val[j] = hp[0] * r[j] + hp[1] * r[3 + j] + hp[2] * r[6 + j]
    yaw = math.atan2(r[3], r[0])
    innov = wrap_pi(yaw_meas - yaw)
    e.innov_yaw = innov
    e.var_yaw = innovation_variance_nb(e, np.int64(3), r_var)
    e.yaw_tr = innov * innov / (gate_sq(gate_cs) * e.var_yaw)
    passed = e.yaw_tr < 1.0
    if passed or fuse_on_fail:
        fuse_scalar_nb(e, np.int64(3), max(-clip, min(clip, innov)), r_var, np.int64(0))
    return passed


@njit(cache=True)
def fuse_declination_nb(e, decl: float, mask: int) -> None:
    """Keep the learnt earth field's direction at the known declination (``mask``: the
    states it must not correct -- all but the earth field)."""
    m0, m1 = e.mag_e[0], e.mag_e[1]
    s = m0 * m0 + m1 * m1
    if s < 1e-6:
        return
    e.h_idx[0], e.h_val[0] = E_ME, -m1 / s
    e.h_idx[1], e.h_val[1] = E_ME + 1, m0 / s
    innov = wrap_pi(decl - math.atan2(m1, m0))
    fuse_scalar_nb(e, np.int64(2), innov, DECLINATION_NOISE_RAD ** 2, np.int64(mask))


@njit(cache=True)
def reset_mag_field_nb(e, mx: float, my: float, mz: float, r_var: float) -> None:
    """Earth field = the sample rotated to NED with the current attitude, body bias zero,
    their covariances reset to the measurement noise (EKF3 resetMagFieldStates)."""
    r = dcm(e.q[0], e.q[1], e.q[2], e.q[3])
    e.mag_e[0] = r[0] * mx + r[1] * my + r[2] * mz
    e.mag_e[1] = r[3] * mx + r[4] * my + r[5] * mz
    e.mag_e[2] = r[6] * mx + r[7] * my + r[8] * mz
    for i in range(3):
        e.mag_b[i] = 0.0
    for i in range(E_ME, E_W):
        for j in range(e.P.shape[0]):
            e.P[i, j] = 0.0
            e.P[j, i] = 0.0
        e.P[i, i] = r_var
