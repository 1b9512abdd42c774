"""Fixed-step RK4 building blocks and the constraints applied after each step.

Each vehicle kind writes its own short ``*_step_nb`` kernel from these pieces (numba
cannot cache a kernel that takes another kernel as an argument, and an uncached
kernel would recompile in every process):

1. ``velocity_ned_nb`` before the step (for the specific force),
2. four derivative evaluations combined with ``rk4_stage_nb`` / ``rk4_finish_nb``,
3. ``post_step_nb``: quaternion renormalisation, ground contact, specific force, time.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from vehicles.ground import wheel_contact_nb
from vehicles.layout import (AUX_FX, AUX_FY, AUX_FZ, AUX_SUM_FX, AUX_SUM_FY, AUX_SUM_FZ,
                             AUX_SUM_GX, AUX_SUM_GY, AUX_SUM_GZ, AUX_SUM_T, AUX_TIME_S, P_GROUND_MODE,
                             X_QW)
from vehicles.rotation import quat_normalize_nb


@njit(cache=True)
def rk4_stage_nb(x: np.ndarray, k: np.ndarray, h: float, out: np.ndarray) -> None:
    """out = x + h k."""
    for i in range(x.shape[0]):
        out[i] = x[i] + h * k[i]


@njit(cache=True)
def rk4_finish_nb(x: np.ndarray, k1: np.ndarray, k2: np.ndarray, k3: np.ndarray,
                  k4: np.ndarray, dt: float) -> None:
    """x += dt/6 (k1 + 2 k2 + 2 k3 + k4), in place."""
    c = dt / 6.0
    for i in range(x.shape[0]):
        x[i] += c * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True)
def velocity_ned_nb(x: np.ndarray) -> tuple:
    """Inertial velocity in NED (m/s) of a state with body-axis velocity."""
    qw, qx, qy, qz = x[6], x[7], x[8], x[9]
    u, v, w = x[3], x[4], x[5]
    vn = (1.0 - 2.0 * (qy * qy + qz * qz)) * u + 2.0 * (qx * qy - qw * qz) * v \
        + 2.0 * (qx * qz + qw * qy) * w
    ve = 2.0 * (qx * qy + qw * qz) * u + (1.0 - 2.0 * (qx * qx + qz * qz)) * v \
        + 2.0 * (qy * qz - qw * qx) * w
    vd = 2.0 * (qx * qz - qw * qy) * u + 2.0 * (qy * qz + qw * qx) * v \
        + (1.0 - 2.0 * (qx * qx + qy * qy)) * w
    return vn, ve, vd


@njit(cache=True)
def post_step_nb(x: np.ndarray, aux: np.ndarray, p: np.ndarray, x0: np.ndarray,
                 vn0: float, ve0: float, vd0: float, gravity: float, dt: float) -> None:
    """Constraints and outputs after one integration step of ``dt`` seconds.

    ``x0``: the state before the step; ``vn0, ve0, vd0``: its NED velocity.
    Renormalises the quaternion, applies the wheel-mode ground constraint, then writes the specific force
    (mean kinematic acceleration over the step minus gravity, body axes) for the IMU.
    """
    quat_normalize_nb(x, np.int64(X_QW))
    if p[P_GROUND_MODE] == 1.0:           # wheels: the constraint (skids are contact forces)
        wheel_contact_nb(x, aux, p)
    vn1, ve1, vd1 = velocity_ned_nb(x)
    an = (vn1 - vn0) / dt
    ae = (ve1 - ve0) / dt
    ad = (vd1 - vd0) / dt - gravity
    qw, qx, qy, qz = x[6], x[7], x[8], x[9]
    # R^T a
    aux[AUX_FX] = (1.0 - 2.0 * (qy * qy + qz * qz)) * an + 2.0 * (qx * qy + qw * qz) * ae \
        + 2.0 * (qx * qz - qw * qy) * ad
    aux[AUX_FY] = 2.0 * (qx * qy - qw * qz) * an + (1.0 - 2.0 * (qx * qx + qz * qz)) * ae \
        + 2.0 * (qy * qz + qw * qx) * ad
    aux[AUX_FZ] = 2.0 * (qx * qz + qw * qy) * an + 2.0 * (qy * qz - qw * qx) * ae \
        + (1.0 - 2.0 * (qx * qx + qy * qy)) * ad
    aux[AUX_TIME_S] += dt
    # IMU integrals (delta angle / delta velocity) since the last IMU sample
    aux[AUX_SUM_GX] += x[10] * dt
    aux[AUX_SUM_GY] += x[11] * dt
    aux[AUX_SUM_GZ] += x[12] * dt
    aux[AUX_SUM_FX] += aux[AUX_FX] * dt
    aux[AUX_SUM_FY] += aux[AUX_FY] * dt
    aux[AUX_SUM_FZ] += aux[AUX_FZ] * dt
    aux[AUX_SUM_T] += dt


def is_finite_state(x: np.ndarray) -> bool:
    """True when every state is finite (the loop refuses to continue otherwise)."""
    return bool(np.all(np.isfinite(x))) and math.isfinite(float(np.sum(x)))
