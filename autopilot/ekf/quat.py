"""Quaternion and rotation arithmetic for the filter kernels (scalar-first quaternions
rotating body FRD to NED; rotation vectors in rad).  Plain float tuples in and out, so
nothing allocates in the hot path."""
from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def qmul(a0, a1, a2, a3, b0, b1, b2, b3):
    """Hamilton product a (x) b."""
    return (a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
            a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
            a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
            a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0)


@njit(cache=True)
def qexp(rx, ry, rz):
    """The unit quaternion of the rotation vector (rx, ry, rz)."""
    n = math.sqrt(rx * rx + ry * ry + rz * rz)
    if n < 1e-9:
        return 1.0, 0.5 * rx, 0.5 * ry, 0.5 * rz
    s = math.sin(0.5 * n) / n
    return math.cos(0.5 * n), rx * s, ry * s, rz * s


@njit(cache=True)
def qlog(q0, q1, q2, q3):
    """The rotation vector of a unit quaternion (shortest rotation)."""
    if q0 < 0.0:
        q0, q1, q2, q3 = -q0, -q1, -q2, -q3
    s = math.sqrt(q1 * q1 + q2 * q2 + q3 * q3)
    if s < 1e-12:
        return 2.0 * q1, 2.0 * q2, 2.0 * q3
    angle = 2.0 * math.atan2(s, q0)
    k = angle / s
    return q1 * k, q2 * k, q3 * k


@njit(cache=True)
def qnorm(q0, q1, q2, q3):
    n = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    if n < 1e-12:
        return 1.0, 0.0, 0.0, 0.0
    return q0 / n, q1 / n, q2 / n, q3 / n


@njit(cache=True)
def dcm(q0, q1, q2, q3):
    """R_ned_from_frd of a unit quaternion, rows r00..r22."""
    return (1.0 - 2.0 * (q2 * q2 + q3 * q3), 2.0 * (q1 * q2 - q0 * q3), 2.0 * (q1 * q3 + q0 * q2),
            2.0 * (q1 * q2 + q0 * q3), 1.0 - 2.0 * (q1 * q1 + q3 * q3), 2.0 * (q2 * q3 - q0 * q1),
            2.0 * (q1 * q3 - q0 * q2), 2.0 * (q2 * q3 + q0 * q1), 1.0 - 2.0 * (q1 * q1 + q2 * q2))


@njit(cache=True)
def euler(q0, q1, q2, q3):
    """(roll, pitch, yaw) 3-2-1 of a unit quaternion, rad."""
    roll = math.atan2(2.0 * (q0 * q1 + q2 * q3), 1.0 - 2.0 * (q1 * q1 + q2 * q2))
    s = max(-1.0, min(1.0, 2.0 * (q0 * q2 - q1 * q3)))
    return roll, math.asin(s), math.atan2(2.0 * (q0 * q3 + q1 * q2), 1.0 - 2.0 * (q2 * q2 + q3 * q3))


@njit(cache=True)
def from_euler(roll, pitch, yaw):
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


@njit(cache=True)
def wrap_pi(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def mag_heading(mx, my, mz, roll, pitch, decl):
    """True heading of the body x axis from a body-frame field measurement, given roll
    and pitch (the field projected on the horizontal plane), rad."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    hx = mx * cp + my * sr * sp + mz * cr * sp
    hy = my * cr - mz * sr
    return math.atan2(-hy, hx) + decl
