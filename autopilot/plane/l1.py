"""L1 lateral guidance (ArduPilot's AP_L1_Control): a lateral acceleration demand towards a
point L1 ahead on the path, turned into a bank angle.

``L1 = DAMPING PERIOD V / pi``; straight legs: ``a = 4 zeta^2 V^2 / L1 sin(eta)``,
``eta = eta1 + eta2`` with ``sin(eta1) = cross-track / L1`` (clipped at 0.7071, plus the
cross-track integrator NAVL1_XTRACK_I) and ``eta2`` the velocity's angle to the track,
``|eta| <= pi/2``; behind the leg's start by more than L1 it flies to the start.  Loiter
circles: a PD on the radial error (``omega = 2 pi / PERIOD``, ``Kx = omega^2``,
``Kv = 2 zeta omega``) plus the centripetal ``V^2 / R``, or the capture law while outside
and turning too little.  Bank ``atan(a / g) cos(theta)``, within ROLL_LIMIT_DEG.  Positions
NE m, velocities NE m/s (ground), positive acceleration = turn right.
"""
from __future__ import annotations

import math

from numba import njit

from autopilot.estimate import GRAVITY
from autopilot.plane.layout import (PG_L1_DAMPING, PG_L1_LIM_BANK, PG_L1_PERIOD, PG_L1_XTRACK_I,
                                    PG_ROLL_LIMIT, PS_L1_DIST, PS_NAV_BEARING, PS_TGT_BEARING,
                                    PS_WP_DIST, PS_XTRACK, PS_XTRACK_I)

SIN_ETA1_MAX = 0.7071
XTRACK_I_LIMIT = 0.1              # rad
XTRACK_I_WINDOW = math.radians(5.0)
MIN_GROUNDSPEED_M_S = 0.1


@njit(cache=True)
def _cross(ax, ay, bx, by) -> float:
    return ax * by - ay * bx


@njit(cache=True)
def _l1_dist(pg, speed) -> float:
    return max(pg[PG_L1_DAMPING] * pg[PG_L1_PERIOD] * speed / math.pi, 1.0)


@njit(cache=True)
def l1_waypoint_nb(pst, pg, pos_n, pos_e, vn, ve, an, ae, bn, be, dt) -> float:
    """Lateral acceleration (m/s^2) to fly the leg A -> B; also the nav bearing,
    cross-track error and distance to B into ``pst``."""
    speed = max(math.hypot(vn, ve), MIN_GROUNDSPEED_M_S)
    l1 = _l1_dist(pg, speed)
    pst[PS_L1_DIST] = l1
    k_l1 = 4.0 * pg[PG_L1_DAMPING] * pg[PG_L1_DAMPING]
    ab_n, ab_e = bn - an, be - ae
    ab_len = math.hypot(ab_n, ab_e)
    dn, de = bn - pos_n, be - pos_e
    pst[PS_WP_DIST] = math.hypot(dn, de)
    pst[PS_TGT_BEARING] = math.atan2(de, dn)
    if ab_len < 1e-3:
        ab_n, ab_e = dn, de
        ab_len = max(math.hypot(dn, de), 1e-3)
    ab_n, ab_e = ab_n / ab_len, ab_e / ab_len
    a_n, a_e = pos_n - an, pos_e - ae
    a_dist = math.hypot(a_n, a_e)
    along = a_n * ab_n + a_e * ab_e
    if a_dist > l1 and along / max(a_dist, 1.0) < -0.7071:
        # well behind the start: fly to it first
        eta = math.atan2(_cross(vn, ve, -a_n, -a_e), vn * -a_n + ve * -a_e)
        pst[PS_NAV_BEARING] = math.atan2(-a_e, -a_n)
    else:
        xtrack_vel = _cross(vn, ve, ab_n, ab_e)
        ltrack_vel = vn * ab_n + ve * ab_e
        eta2 = math.atan2(xtrack_vel, ltrack_vel)
        xtrack = _cross(a_n, a_e, ab_n, ab_e)
        pst[PS_XTRACK] = xtrack
        s1 = min(SIN_ETA1_MAX, max(-SIN_ETA1_MAX, xtrack / l1))
        eta1 = math.asin(s1)
        if abs(eta1) < XTRACK_I_WINDOW and pg[PG_L1_XTRACK_I] > 0.0:
            pst[PS_XTRACK_I] += eta1 * pg[PG_L1_XTRACK_I] * dt
            pst[PS_XTRACK_I] = min(XTRACK_I_LIMIT, max(-XTRACK_I_LIMIT, pst[PS_XTRACK_I]))
        eta = eta1 + eta2 + pst[PS_XTRACK_I]
        pst[PS_NAV_BEARING] = math.atan2(ab_e, ab_n) + eta1
    eta = min(0.5 * math.pi, max(-0.5 * math.pi, eta))
    return k_l1 * speed * speed / l1 * math.sin(eta)


@njit(cache=True)
def l1_loiter_nb(pst, pg, pos_n, pos_e, vn, ve, cn, ce, radius, direction) -> float:
    """Lateral acceleration (m/s^2) to circle (cn, ce) at ``radius`` m, ``direction`` +1
    clockwise (seen from above), -1 counter-clockwise."""
    speed = max(math.hypot(vn, ve), MIN_GROUNDSPEED_M_S)
    zeta = pg[PG_L1_DAMPING]
    omega = 2.0 * math.pi / pg[PG_L1_PERIOD]
    kx, kv, k_l1 = omega * omega, 2.0 * zeta * omega, 4.0 * zeta * zeta
    if pg[PG_L1_LIM_BANK] > 0.0:
        # the radius the bank limit allows at this speed (AP_L1_Control::loiter_radius)
        radius = max(radius, speed * speed / (GRAVITY * math.tan(pg[PG_L1_LIM_BANK])))
    l1 = _l1_dist(pg, speed)
    pst[PS_L1_DIST] = l1
    a_n, a_e = pos_n - cn, pos_e - ce
    dist = math.hypot(a_n, a_e)
    if dist > 0.1:
        un, ue = a_n / dist, a_e / dist
    else:
        un, ue = vn / speed, ve / speed
    pst[PS_WP_DIST] = dist
    pst[PS_TGT_BEARING] = math.atan2(-a_e, -a_n)
    xtrack_vel_cap = _cross(un, ue, vn, ve)
    ltrack_vel_cap = -(vn * un + ve * ue)
    eta = math.atan2(xtrack_vel_cap, ltrack_vel_cap)
    eta = min(0.5 * math.pi, max(-0.5 * math.pi, eta))
    acc_cap = k_l1 * speed * speed / l1 * math.sin(eta)
    xtrack_err = dist - radius
    pst[PS_XTRACK] = xtrack_err
    acc_pd = (xtrack_err * kx + (-ltrack_vel_cap) * kv) * direction
    vel_tangent = xtrack_vel_cap * direction
    if ltrack_vel_cap < 0.0 and vel_tangent < 0.0:
        acc_pd = max(acc_pd, 0.0)
    acc_ctr = vel_tangent * vel_tangent / max(0.5 * radius, radius + xtrack_err)
    acc_circ = direction * (acc_pd + acc_ctr)
    if xtrack_err > 0.0 and direction * acc_cap < direction * acc_circ:
        pst[PS_NAV_BEARING] = math.atan2(-a_e, -a_n)
        return acc_cap
    # the tangent of the circle, along the loiter direction
    pst[PS_NAV_BEARING] = math.atan2(direction * un, -direction * ue)
    return acc_circ


@njit(cache=True)
def bank_of_nb(pg, lat_acc, pitch) -> float:
    """Bank angle demand (rad) for a lateral acceleration, within ROLL_LIMIT_DEG."""
    lim = pg[PG_ROLL_LIMIT]
    bank = math.cos(pitch) * math.atan(lat_acc / GRAVITY)
    return min(lim, max(-lim, bank))
