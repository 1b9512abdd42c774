"""Aerodynamic coefficient build-up and stall model (seeds 001 and 004).

Coefficients are linear in the perturbation variables, as in seed 004's derivative
tables, about absolute zeros (``CL0``, ``CD0``, ``Cm0``)::

    CL = CL0 + CLa a + CLu du + c/(2V) (CLad a_dot + CLq q) + CLde de
    CD = CD0 + CDa a + CDu du + c/(2V) CDq q + CDde de + CDk (CL0 + CLa a)^2
    Cm = Cm0 + Cma a + Cmu du + c/(2V) (Cmad a_dot + Cmq q) + Cmde de
         + CmTu du + CmTa (a - a_ref)                       (power terms, zero at the reference)
    CY = CYb b + b/(2V) (CYp p + CYr r) + CYda da + CYdr dr
    Cl = Clb b + b/(2V) (Clp p + Clr r) + Clda da + Cldr dr
    Cn = (Cnb + CnTb) b + b/(2V) (Cnp p + Cnr r) + Cnda da + Cndr dr

with ``du = V/V1 - 1`` (speed derivatives are Mach derivatives at the data's Mach; the
expansion is clipped to +-30 %).  Lift and drag act in the wind axes and are turned into
body axes with alpha (seed 001's build-up): ``X = L sin a - D cos a``,
``Z = -L cos a - D sin a``.  With ``axes = stability`` the roll/yaw rates are the
stability-axis ones and the rolling/yawing moments are turned from stability to body
axes (seed 004, Roskam); with ``axes = body`` (Beard & McLain) they are used as they are.

Stall (Beard & McLain eq. 4.9-4.10): ``CL = (1 - s) CL_lin + s 2 sign(a) sin^2 a cos a``
with ``1 - s = logistic(M (a0 - a)) logistic(M (a0 + a))`` (their sigma, written in a
form that cannot overflow); the drag blends to the flat plate ``2 sin^2 a`` the same way.
The pitching moment blends the same way, from the linear static law to the stalled
airframe's ``Cm0 + Cma sin a + CmTa (sin a - sin a_ref)``: the same law to third order in
alpha (so the blend leaves the linear model at trim alone), bounded, and continuous
through +-180 deg where the linear law jumps by ``2 pi Cma``; the damping, elevator and
speed terms stay.  The alpha-dot terms are an attached-flow effect (the lag of the wing's
downwash at the tail) and fade with the attached fraction.

Longitudinal forces and moment (lift, drag, pitching moment) act on the dynamic pressure
of the flow in the plane of symmetry, ``qbar cos^2 b`` (the crossflow or independence
principle): a parked aircraft in a crosswind with turbulence sees ``alpha = atan2(w, u)``
of two gust-sized components swing through +-180 deg while the airspeed is the wind's;
without it the linear ``Cma alpha`` at that airspeed pitched the aerosonde off its wheels.
At ``b = 0`` the factor is exactly 1.

The alpha-dot terms are returned separately as sensitivities so the caller can solve the
implicit alpha-dot equation exactly (seed 004's ``(V - Z_adot) a_dot = ...``).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from vehicles.fixedwing.params import (FP_ALPHA_REF, FP_B, FP_CBAR, FP_COEF, FP_S, FP_STAB_AXES,
                                       FP_STALL_A0, FP_STALL_M, FP_VREF, K_CD0, K_CDA, K_CDDE,
                                       K_CDK, K_CDQ, K_CDU, K_CL0, K_CLA, K_CLAD, K_CLB, K_CLDA, K_CLDE,
                                       K_CLDR, K_CLP, K_CLQ, K_CLR, K_CLU, K_CM0, K_CMA, K_CMAD,
                                       K_CMDE, K_CMQ, K_CMTA, K_CMTU, K_CMU, K_CNB, K_CNDA,
                                       K_CNDR, K_CNP, K_CNR, K_CNTB, K_CYB, K_CYDA, K_CYDR,
                                       K_CYP, K_CYR)

SPEED_DERIVATIVE_CLIP = 0.3     # |V/V1 - 1| used by the u-derivatives


@njit(cache=True)
def logistic_nb(z: float) -> float:
    """1 / (1 + exp(-z)) without overflow."""
    if z >= 0.0:
        return 1.0 / (1.0 + math.exp(-z))
    e = math.exp(z)
    return e / (1.0 + e)


@njit(cache=True)
def attached_fraction_nb(alpha: float, alpha0: float, rate: float) -> float:
    """1 - sigma(alpha) of Beard & McLain: 1 in the linear range, 0 beyond the stall."""
    return logistic_nb(rate * (alpha0 - alpha)) * logistic_nb(rate * (alpha0 + alpha))


@njit(cache=True)
def aero_wrench_nb(p: np.ndarray, alpha: float, beta: float, speed: float, rho: float,
                   pb: float, qb: float, rb: float, de: float, da: float, dr: float) -> tuple:
    """Aerodynamic force and moment on the airframe, body FRD axes, without alpha-dot terms.

    Parameters
    ----------
    p : packed parameter array.  alpha, beta : rad.  speed : airspeed, m/s (> 0).
    rho : kg/m^3.  pb, qb, rb : body rates, rad/s.  de, da, dr : surface deflections, rad.

    Returns
    -------
    (fx, fy, fz, mx, my, mz, k_lift, k_pitch): force N and moment N m in body axes, and
    the alpha-dot sensitivities: lift (N) and pitching moment (N m) per rad/s of alpha-dot.
    """
    c = p[FP_COEF:]
    s_ref, cbar, span = p[FP_S], p[FP_CBAR], p[FP_B]
    qbar = 0.5 * rho * speed * speed
    cb = math.cos(beta)
    qbar_xz = qbar * cb * cb               # plane-of-symmetry flow: lift, drag, pitch
    ca, sa = math.cos(alpha), math.sin(alpha)
    if p[FP_STAB_AXES] > 0.5:
        ps = pb * ca + rb * sa
        rs = rb * ca - pb * sa
    else:
        ps, rs = pb, rb
    du = speed / p[FP_VREF] - 1.0
    if du > SPEED_DERIVATIVE_CLIP:
        du = SPEED_DERIVATIVE_CLIP
    elif du < -SPEED_DERIVATIVE_CLIP:
        du = -SPEED_DERIVATIVE_CLIP
    qhat = qb * cbar / (2.0 * speed)
    phat = ps * span / (2.0 * speed)
    rhat = rs * span / (2.0 * speed)
    attached = attached_fraction_nb(alpha, p[FP_STALL_A0], p[FP_STALL_M])
    cl_lin = c[K_CL0] + c[K_CLA] * alpha + c[K_CLU] * du + c[K_CLQ] * qhat + c[K_CLDE] * de
    cl_polar = c[K_CL0] + c[K_CLA] * alpha
    cd_lin = (c[K_CD0] + c[K_CDA] * alpha + c[K_CDU] * du + c[K_CDQ] * qhat + c[K_CDDE] * de
              + c[K_CDK] * cl_polar * cl_polar)
    sgn = 1.0 if alpha >= 0.0 else -1.0
    cl = attached * cl_lin + (1.0 - attached) * 2.0 * sgn * sa * sa * ca
    cd = attached * cd_lin + (1.0 - attached) * 2.0 * sa * sa
    cm_static = c[K_CM0] + c[K_CMA] * alpha + c[K_CMTA] * (alpha - p[FP_ALPHA_REF])
    cm_stalled = c[K_CM0] + c[K_CMA] * sa + c[K_CMTA] * (sa - math.sin(p[FP_ALPHA_REF]))
    cm = (attached * cm_static + (1.0 - attached) * cm_stalled + c[K_CMU] * du
          + c[K_CMQ] * qhat + c[K_CMDE] * de + c[K_CMTU] * du)
    cy = c[K_CYB] * beta + c[K_CYP] * phat + c[K_CYR] * rhat + c[K_CYDA] * da + c[K_CYDR] * dr
    croll = c[K_CLB] * beta + c[K_CLP] * phat + c[K_CLR] * rhat + c[K_CLDA] * da + c[K_CLDR] * dr
    cn = ((c[K_CNB] + c[K_CNTB]) * beta + c[K_CNP] * phat + c[K_CNR] * rhat + c[K_CNDA] * da
          + c[K_CNDR] * dr)
    lift = qbar_xz * s_ref * cl
    drag = qbar_xz * s_ref * cd
    fx = lift * sa - drag * ca
    fz = -lift * ca - drag * sa
    fy = qbar * s_ref * cy
    roll = qbar * s_ref * span * croll
    yaw = qbar * s_ref * span * cn
    if p[FP_STAB_AXES] > 0.5:
        mx = roll * ca - yaw * sa
        mz = roll * sa + yaw * ca
    else:
        mx, mz = roll, yaw
    my = qbar_xz * s_ref * cbar * cm
    k_lift = qbar_xz * s_ref * attached * c[K_CLAD] * cbar / (2.0 * speed)
    k_pitch = qbar_xz * s_ref * cbar * attached * c[K_CMAD] * cbar / (2.0 * speed)
    return fx, fy, fz, mx, my, mz, k_lift, k_pitch
