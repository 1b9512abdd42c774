"""Ground contact.  The ground is level; ``P_GROUND_D`` is the down coordinate of the CG
of a vehicle resting on it unloaded.

* Skid mode (multirotors): contact forces.  Each landing-gear foot (``P_LEGS``: up to
  ``MAX_LEGS`` points in body axes) that reaches the ground is pushed back by a
  spring-damper normal force and held by Coulomb friction: a stiction spring-damper to
  where the foot first touched while it needs less than mu times the normal force (so a
  vehicle held by friction does not creep), sliding friction beyond.  :func:`skid_contact_wrench_nb` is one more
  force component of the multirotor's derivatives, so a tilted touchdown rotates the
  airframe over time and the IMU feels it -- the rates and the specific force are those
  of the motion.  The springs are sized from the vehicle's own weight: a static
  deflection of ``SKID_DEFLECTION_M`` at critical-ish damping.
* Wheel mode (fixed wing): a constraint applied after each step (ArduPilot SITL style).
  When the step ends at or below the plane, the vehicle is put back on it: the
  along-track velocity is kept (rolling), lateral and
  vertical velocity zeroed, roll levelled and roll rate zeroed (the gear reacts rolling
  moments, such as a propeller's torque), pitch clamped to >= 0 with a nose-up pitch rate
  kept (the aircraft rotates for take-off, and lowers its nose after landing), yaw rate
  set to ``aux[AUX_STEER_RATE]``: what the steered wheel imposes (0 holds the heading;
  the fixed-wing step writes it from the nose-wheel deflection, ArduPilot SIM_Plane's
  ground steering).

The first contact after flight is a touchdown: its downward speed is recorded, and a
touchdown faster than ``P_CRASH_SPEED`` or more tilted than ``P_CRASH_TILT`` is a crash.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from vehicles.layout import (AUX_CRASHED, AUX_IMPACT_SPEED, AUX_ON_GROUND, AUX_STEER_RATE,
                             AUX_TOUCHDOWNS, P_CRASH_SPEED, P_CRASH_TILT, P_GROUND_D, X_PD)
from vehicles.rotation import euler_to_quat_nb, quat_to_euler_nb

MAX_LEGS = 8
SKID_DEFLECTION_M = 0.002        # static deflection of the gear under the vehicle's weight
SKID_DAMPING_RATIO = 2.5         # well damped (foam feet): a tilted touchdown does not rebound
# the gear has left the ground once its lowest foot is this far above it: a foot whose
# damper unloads it while it is still pressed in (rising out of its deflection) is not a
# hop, and neither is a millimetre's rock of a tilted touchdown
LIFTOFF_CLEARANCE_M = 0.005
# per foot: the anchor of its stiction spring (N, E, m) and 1.0 while it holds one
A_N, A_E, A_ON = 0, 1, 2
N_ANCHOR = 3


def skid_parameters(mass_kg: float, n_legs: int, gravity: float = 9.80665) -> tuple[float, float]:
    """(stiffness N/m, damping N s/m) per foot for a static deflection of
    SKID_DEFLECTION_M and damping ratio SKID_DAMPING_RATIO of the vertical mode; the
    tangential (stiction) spring of a foot is the same."""
    k = mass_kg * gravity / (n_legs * SKID_DEFLECTION_M)
    c = 2.0 * SKID_DAMPING_RATIO * math.sqrt(k * mass_kg / n_legs)
    return k, c


@njit(cache=True)
def _foot(x: np.ndarray, r, lx: float, ly: float, lz: float) -> tuple:
    """Down-depth reference, NED position and NED velocity of a foot."""
    bu = x[3] + x[11] * lz - x[12] * ly
    bv = x[4] + x[12] * lx - x[10] * lz
    bw = x[5] + x[10] * ly - x[11] * lx
    pn = x[0] + r[0] * lx + r[1] * ly + r[2] * lz
    pe = x[1] + r[3] * lx + r[4] * ly + r[5] * lz
    pd = x[2] + r[6] * lx + r[7] * ly + r[8] * lz
    vn = r[0] * bu + r[1] * bv + r[2] * bw
    ve = r[3] * bu + r[4] * bv + r[5] * bw
    vd = r[6] * bu + r[7] * bv + r[8] * bw
    return pn, pe, pd, vn, ve, vd


@njit(cache=True)
def _dcm(x: np.ndarray) -> tuple:
    qw, qx, qy, qz = x[6], x[7], x[8], x[9]
    return (1.0 - 2.0 * (qy * qy + qz * qz), 2.0 * (qx * qy - qw * qz), 2.0 * (qx * qz + qw * qy),
            2.0 * (qx * qy + qw * qz), 1.0 - 2.0 * (qx * qx + qz * qz), 2.0 * (qy * qz - qw * qx),
            2.0 * (qx * qz - qw * qy), 2.0 * (qy * qz + qw * qx), 1.0 - 2.0 * (qx * qx + qy * qy))


@njit(cache=True)
def _foot_force(x: np.ndarray, r, ground_d: float, lx: float, ly: float, lz: float, k: float,
                c: float, mu: float, anchor: np.ndarray) -> tuple:
    """NED contact force on one foot (0 when it does not touch): a spring-damper normal
    force, and friction -- the foot's stiction spring to its anchor while that stays
    within mu times the normal force, sliding friction against the foot's velocity
    beyond.  Returns (f_n, f_e, f_d, normal, sliding)."""
    pn, pe, pd, vn, ve, vd = _foot(x, r, lx, ly, lz)
    depth = pd - (ground_d + lz)
    if depth <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, False
    fn = k * depth + c * vd
    if fn <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, False       # the ground pushes, never pulls
    limit = mu * fn
    if anchor[A_ON] != 0.0:
        tn = -k * (pn - anchor[A_N]) - c * vn
        te = -k * (pe - anchor[A_E]) - c * ve
        mag = math.sqrt(tn * tn + te * te)
        if mag <= limit:
            return tn, te, -fn, fn, False
    speed = math.sqrt(vn * vn + ve * ve)
    if speed > 1e-9:
        return -limit * vn / speed, -limit * ve / speed, -fn, fn, True
    return 0.0, 0.0, -fn, fn, True


@njit(cache=True)
def skid_contact_wrench_nb(x: np.ndarray, ground_d: float, legs: np.ndarray, n_legs: int,
                           k: float, c: float, mu: float, anchors: np.ndarray) -> tuple:
    """Contact force and moment on the body (FRD, about the CG) from the feet that touch
    the ground, and the total normal force (N): ((fx, fy, fz), (mx, my, mz), normal).

    ``legs[i]``: foot position in body axes, m (its down component is the foot's depth
    below the CG); a foot touches when its down coordinate exceeds ``ground_d`` plus that
    depth (so a level vehicle with its CG at ``ground_d`` just touches, unloaded).
    ``anchors[i]``: the foot's stiction anchor (A_N, A_E, A_ON), held over the step and
    moved after it by :func:`skid_anchor_update_nb`."""
    r = _dcm(x)
    fx = fy = fz = 0.0
    mx = my = mz = 0.0
    normal = 0.0
    for i in range(n_legs):
        lx, ly, lz = legs[i, 0], legs[i, 1], legs[i, 2]
        f_n, f_e, f_d, fn, _ = _foot_force(x, r, ground_d, lx, ly, lz, k, c, mu, anchors[i])
        if fn <= 0.0:
            continue
        normal += fn
        bx = r[0] * f_n + r[3] * f_e + r[6] * f_d      # NED force into body axes (R^T f)
        by = r[1] * f_n + r[4] * f_e + r[7] * f_d
        bz = r[2] * f_n + r[5] * f_e + r[8] * f_d
        fx += bx
        fy += by
        fz += bz
        mx += ly * bz - lz * by
        my += lz * bx - lx * bz
        mz += lx * by - ly * bx
    return (fx, fy, fz), (mx, my, mz), normal


@njit(cache=True)
def skid_anchor_update_nb(x: np.ndarray, ground_d: float, legs: np.ndarray, n_legs: int,
                          k: float, c: float, mu: float, anchors: np.ndarray) -> float:
    """After a step: a foot off the ground lets go of its anchor; a foot that just touched
    anchors where it is; a sliding foot drags its anchor along to where its stiction
    spring holds exactly mu times the normal force.  Returns the total normal force."""
    r = _dcm(x)
    normal = 0.0
    for i in range(n_legs):
        lx, ly, lz = legs[i, 0], legs[i, 1], legs[i, 2]
        a = anchors[i]
        _, _, _, fn, sliding = _foot_force(x, r, ground_d, lx, ly, lz, k, c, mu, a)
        pn, pe, _, _, _, _ = _foot(x, r, lx, ly, lz)
        if fn <= 0.0:
            a[A_ON] = 0.0
            continue
        normal += fn
        if a[A_ON] == 0.0:
            a[A_N], a[A_E], a[A_ON] = pn, pe, 1.0
        elif sliding:
            dn, de = pn - a[A_N], pe - a[A_E]
            d = math.sqrt(dn * dn + de * de)
            hold = mu * fn / k
            if d > hold and d > 0.0:
                a[A_N] = pn - dn * hold / d
                a[A_E] = pe - de * hold / d
    return normal


@njit(cache=True)
def lowest_foot_clearance_nb(x: np.ndarray, ground_d: float, legs: np.ndarray,
                             n_legs: int) -> float:
    """Height of the lowest foot above the ground, m (negative: pressed into it)."""
    r = _dcm(x)
    clearance = np.inf
    for i in range(n_legs):
        lx, ly, lz = legs[i, 0], legs[i, 1], legs[i, 2]
        pd = x[2] + r[6] * lx + r[7] * ly + r[8] * lz
        c = (ground_d + lz) - pd
        if c < clearance:
            clearance = c
    return clearance


@njit(cache=True)
def skid_touchdown_nb(x: np.ndarray, aux: np.ndarray, p: np.ndarray, normal: float,
                      clearance: float, vd0: float) -> None:
    """Contact bookkeeping after a step: on the ground from the first foot that carries
    load until the lowest foot is LIFTOFF_CLEARANCE_M above the ground (``clearance``);
    the first contact after that is a touchdown (its speed: the down velocity ``vd0`` the
    step began with), a crash when faster than P_CRASH_SPEED; tipping past P_CRASH_TILT
    on the ground is a crash too."""
    qx, qy = x[7], x[8]
    cos_tilt = 1.0 - 2.0 * (qx * qx + qy * qy)
    tilt = math.acos(max(-1.0, min(1.0, cos_tilt)))
    if normal <= 0.0:
        if clearance > LIFTOFF_CLEARANCE_M:
            aux[AUX_ON_GROUND] = 0.0
        return
    if aux[AUX_ON_GROUND] == 0.0:
        aux[AUX_TOUCHDOWNS] += 1.0
        aux[AUX_IMPACT_SPEED] = vd0 if vd0 > 0.0 else 0.0
        if aux[AUX_IMPACT_SPEED] > p[P_CRASH_SPEED]:
            aux[AUX_CRASHED] = 1.0
    if tilt > p[P_CRASH_TILT]:
        aux[AUX_CRASHED] = 1.0
    aux[AUX_ON_GROUND] = 1.0


@njit(cache=True)
def wheel_contact_nb(x: np.ndarray, aux: np.ndarray, p: np.ndarray) -> None:
    """Apply the wheel-mode ground constraint to the state after a step, in place (see
    the module docstring)."""
    if x[X_PD] < p[P_GROUND_D]:
        aux[AUX_ON_GROUND] = 0.0
        return
    qw, qx, qy, qz = x[6], x[7], x[8], x[9]
    u, v, w = x[3], x[4], x[5]
    vd = 2.0 * (qx * qz - qw * qy) * u + 2.0 * (qy * qz + qw * qx) * v \
        + (1.0 - 2.0 * (qx * qx + qy * qy)) * w
    roll, pitch, yaw = quat_to_euler_nb(qw, qx, qy, qz)
    if aux[AUX_ON_GROUND] == 0.0:
        aux[AUX_TOUCHDOWNS] += 1.0
        impact = vd if vd > 0.0 else 0.0
        aux[AUX_IMPACT_SPEED] = impact
        tilt = math.acos(max(-1.0, min(1.0, math.cos(roll) * math.cos(pitch))))
        if impact > p[P_CRASH_SPEED] or tilt > p[P_CRASH_TILT]:
            aux[AUX_CRASHED] = 1.0
    x[X_PD] = p[P_GROUND_D]
    q_body = x[11]
    if pitch <= 0.0:
        pitch = 0.0
        if q_body < 0.0:
            q_body = 0.0
    # rolling: keep the speed along the horizontal heading, drop the rest
    vn = (1.0 - 2.0 * (qy * qy + qz * qz)) * u + 2.0 * (qx * qy - qw * qz) * v \
        + 2.0 * (qx * qz + qw * qy) * w
    ve = 2.0 * (qx * qy + qw * qz) * u + (1.0 - 2.0 * (qx * qx + qz * qz)) * v \
        + 2.0 * (qy * qz - qw * qx) * w
    along = vn * math.cos(yaw) + ve * math.sin(yaw)
    euler_to_quat_nb(0.0, pitch, yaw, x[6:10])
    x[3] = along * math.cos(pitch)
    x[4] = 0.0
    x[5] = along * math.sin(pitch)
    x[10] = 0.0
    x[11] = q_body
    x[12] = aux[AUX_STEER_RATE]
    aux[AUX_ON_GROUND] = 1.0
