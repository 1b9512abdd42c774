"""The fixed-wing kernels: one copy of the dynamics, its power draw, and the stepper.

State ``x``: the 13 rigid-body states (:mod:`vehicles.layout`), then the elevator,
aileron and rudder deflections (rad, servo states) and the engine level (0..1).
Input ``u``: elevator, aileron, rudder commands (rad) and throttle (0..1).

Forces compose: aerodynamics (:mod:`vehicles.fixedwing.aero`), each engine's thrust at
its position (:mod:`vehicles.fixedwing.propulsion`), gravity and the environment's
disturbance force/moment; the sum goes into :func:`vehicles.rigid_body.rigid_body_derivatives_nb`.

alpha-dot: the lift and pitching moment depend on d(alpha)/dt, which depends on the
lift.  The kinematic ``alpha_dot0`` is computed from the accelerations without those
terms; the lift term ``k_L alpha_dot`` then changes alpha-dot by ``-k_L alpha_dot/(m V_xz)``,
so ``alpha_dot = alpha_dot0 / (1 + k_L/(m V_xz))`` exactly (seed 004's division by
``V - Z_adot``), and both terms are added with that value.

Servos: ``d_dot = clip((clip(cmd, -lim, lim) - d)/tau, -rate, rate)``; engine level:
``e_dot = (clip(throttle, 0, 1) - e)/tau_engine``.

On the ground (wheel mode) each step ends with the wheel constraint
(:func:`vehicles.ground.wheel_contact_nb`) and rolling friction: the steered wheel yaws
the airframe at ``u tan(delta_n) / wheelbase`` with ``delta_n = steer_max dr / dr_max``
(positive rudder, trailing edge left, turns the nose left), and the along-track speed
loses ``(mu_roll + brake mu_brake) g dt`` per step, the brake command read from the
parameter slot ``FP_BRAKE`` the host sets (like the engine table's failure column).
A launcher pushes ``m a_launch`` along body x, ``a_launch`` from the slot ``FP_LAUNCH``
the host sets for the launch's duration (ArduPilot SIM_Plane's launcher force).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from vehicles.battery import battery_update_nb
from vehicles.fixedwing.aero import aero_wrench_nb
from vehicles.fixedwing.params import (E_FAIL, E_Y, E_Z, FP_BRAKE, FP_BRAKE_MU, FP_ENG_KIND,
                                       FP_ENG_TAU, FP_LAUNCH, FP_MAIN_GEAR, FP_PROP_SPIN, FP_ROLL_MU,
                                       FP_STEER_MAX, FP_SURF, FP_WHEELBASE, U_THR, X_DE, X_DR,
                                       X_ENG)
from vehicles.fixedwing.propulsion import jet_thrust_nb, propeller_nb
from vehicles.integrator import post_step_nb, rk4_finish_nb, rk4_stage_nb, velocity_ned_nb
from vehicles.layout import (AUX_ON_GROUND, AUX_POWER_W, AUX_STEER_RATE, AUX_TIME_S,
                             ENV_FDIST_D, ENV_FDIST_E, ENV_FDIST_N, ENV_GRAVITY, ENV_MDIST_X, ENV_MDIST_Y, ENV_MDIST_Z,
                             ENV_RHO, ENV_VOLT, ENV_WIND_D, ENV_WIND_E, ENV_WIND_N, P_GROUND_D,
                             P_GROUND_MODE, P_J, P_JINV, P_MASS, X_PD)
from vehicles.rigid_body import rigid_body_derivatives_nb
from vehicles.wind import wind_update_nb

V_AERO_MIN_M_S = 0.5       # below this airspeed the airframe has no aerodynamic forces
WHEEL_CONTACT_TOL_M = 1e-3  # a CG this close above its resting height is on the wheels


@njit(cache=True)
def _clip(v: float, lo: float, hi: float) -> float:
    return lo if v < lo else (hi if v > hi else v)


@njit(cache=True)
def fixedwing_derivatives_nb(x: np.ndarray, u: np.ndarray, env: np.ndarray, p: np.ndarray,
                             tbl: np.ndarray, out: np.ndarray) -> None:
    """Write dx/dt of a fixed-wing aircraft into ``out`` (pure: reads only its arguments)."""
    # actuators
    for k in range(3):
        lim = p[FP_SURF + 3 * k]
        rate = p[FP_SURF + 3 * k + 1]
        tau = p[FP_SURF + 3 * k + 2]
        out[X_DE + k] = _clip((_clip(u[k], -lim, lim) - x[X_DE + k]) / tau, -rate, rate)
    out[X_ENG] = (_clip(u[U_THR], 0.0, 1.0) - x[X_ENG]) / p[FP_ENG_TAU]
    de = _clip(x[X_DE], -p[FP_SURF], p[FP_SURF])
    da = _clip(x[X_DE + 1], -p[FP_SURF + 3], p[FP_SURF + 3])
    dr = _clip(x[X_DE + 2], -p[FP_SURF + 6], p[FP_SURF + 6])
    level = _clip(x[X_ENG], 0.0, 1.0)
    qw, qx, qy, qz = x[6], x[7], x[8], x[9]
    pb, qb, rb = x[10], x[11], x[12]
    # rows of R^T (NED -> body)
    b00 = 1.0 - 2.0 * (qy * qy + qz * qz)
    b01 = 2.0 * (qx * qy + qw * qz)
    b02 = 2.0 * (qx * qz - qw * qy)
    b10 = 2.0 * (qx * qy - qw * qz)
    b11 = 1.0 - 2.0 * (qx * qx + qz * qz)
    b12 = 2.0 * (qy * qz + qw * qx)
    b20 = 2.0 * (qx * qz + qw * qy)
    b21 = 2.0 * (qy * qz - qw * qx)
    b22 = 1.0 - 2.0 * (qx * qx + qy * qy)
    wn, we, wd = env[ENV_WIND_N], env[ENV_WIND_E], env[ENV_WIND_D]
    ua = x[3] - (b00 * wn + b01 * we + b02 * wd)
    va = x[4] - (b10 * wn + b11 * we + b12 * wd)
    wa = x[5] - (b20 * wn + b21 * we + b22 * wd)
    speed = math.sqrt(ua * ua + va * va + wa * wa)
    rho = env[ENV_RHO]
    mass = p[P_MASS]
    fx = fy = fz = mx = my = mz = 0.0
    k_lift = k_pitch = 0.0
    alpha = 0.0
    if speed > V_AERO_MIN_M_S:
        alpha = math.atan2(wa, ua)
        beta = math.asin(_clip(va / speed, -1.0, 1.0))
        fx, fy, fz, mx, my, mz, k_lift, k_pitch = aero_wrench_nb(
            p, alpha, beta, speed, rho, pb, qb, rb, de, da, dr)
    # propulsion: thrust along body x at each engine
    n_eng = tbl.shape[0]
    if p[FP_ENG_KIND] < 0.5:
        thrust_each = jet_thrust_nb(p, level, rho, speed) / n_eng
        torque_each = 0.0
    else:
        thrust_each, torque_each, _, _ = propeller_nb(p, level * env[ENV_VOLT], rho, speed)
    for i in range(n_eng):
        t = thrust_each * tbl[i, E_FAIL]
        fx += t
        my += tbl[i, E_Z] * t
        mz -= tbl[i, E_Y] * t
        mx -= p[FP_PROP_SPIN] * torque_each * tbl[i, E_FAIL]
    # a launcher (catapult, bungee, throwing hand) pushes along body x while the host says
    fx += mass * p[FP_LAUNCH]
    # gravity and disturbance force (NED) into body axes
    mg = mass * env[ENV_GRAVITY]
    dn, de_, dd = env[ENV_FDIST_N], env[ENV_FDIST_E], env[ENV_FDIST_D]
    fx += b02 * mg + b00 * dn + b01 * de_ + b02 * dd
    fy += b12 * mg + b10 * dn + b11 * de_ + b12 * dd
    fz += b22 * mg + b20 * dn + b21 * de_ + b22 * dd
    mx += env[ENV_MDIST_X]
    my += env[ENV_MDIST_Y]
    mz += env[ENV_MDIST_Z]
    # alpha-dot terms, solved exactly (module docstring)
    vxz2 = ua * ua + wa * wa
    if (k_lift != 0.0 or k_pitch != 0.0) and vxz2 > V_AERO_MIN_M_S ** 2:
        uadot0 = fx / mass - (qb * wa - rb * va)
        wadot0 = fz / mass - (pb * va - qb * ua)
        adot0 = (ua * wadot0 - wa * uadot0) / vxz2
        adot = adot0 / (1.0 + k_lift / (mass * math.sqrt(vxz2)))
        dlift = k_lift * adot
        fx += dlift * math.sin(alpha)
        fz -= dlift * math.cos(alpha)
        my += k_pitch * adot
    # on the wheels the main gear, FP_MAIN_GEAR behind the CG, carries the body-z load:
    # pivoting on it the airframe feels load x arm nose-down (the nose wheel's reaction
    # is the constraint's pitch >= 0; the CG height is held by the constraint)
    if (p[FP_MAIN_GEAR] > 0.0 and fz > 0.0 and p[P_GROUND_MODE] == 1.0
            and x[X_PD] >= p[P_GROUND_D] - WHEEL_CONTACT_TOL_M):
        my -= fz * p[FP_MAIN_GEAR]
    rigid_body_derivatives_nb(x, fx, fy, fz, mx, my, mz, mass, p[P_J:P_J + 9],
                              p[P_JINV:P_JINV + 9], out)


@njit(cache=True)
def fixedwing_power_nb(x: np.ndarray, env: np.ndarray, p: np.ndarray, tbl: np.ndarray) -> float:
    """Electrical power drawn by the propulsion, W (0 for jets: the engines feed themselves)."""
    if p[FP_ENG_KIND] < 0.5:
        return 0.0
    qw, qx, qy, qz = x[6], x[7], x[8], x[9]
    wn, we, wd = env[ENV_WIND_N], env[ENV_WIND_E], env[ENV_WIND_D]
    ua = x[3] - ((1.0 - 2.0 * (qy * qy + qz * qz)) * wn + 2.0 * (qx * qy + qw * qz) * we
                 + 2.0 * (qx * qz - qw * qy) * wd)
    va = x[4] - (2.0 * (qx * qy - qw * qz) * wn + (1.0 - 2.0 * (qx * qx + qz * qz)) * we
                 + 2.0 * (qy * qz + qw * qx) * wd)
    wa = x[5] - (2.0 * (qx * qz + qw * qy) * wn + 2.0 * (qy * qz - qw * qx) * we
                 + (1.0 - 2.0 * (qx * qx + qy * qy)) * wd)
    speed = math.sqrt(ua * ua + va * va + wa * wa)
    v_in = _clip(x[X_ENG], 0.0, 1.0) * env[ENV_VOLT]
    _, _, current, _ = propeller_nb(p, v_in, env[ENV_RHO], speed)
    power = 0.0
    for i in range(tbl.shape[0]):
        power += v_in * current * tbl[i, E_FAIL]
    return power if power > 0.0 else 0.0


@njit(cache=True)
def steer_rate_nb(x: np.ndarray, p: np.ndarray) -> float:
    """Yaw rate (rad/s, body z) the steered wheel imposes rolling at the state's speed."""
    if p[FP_STEER_MAX] <= 0.0:
        return 0.0
    lim = p[FP_SURF + 6]
    delta = p[FP_STEER_MAX] * _clip(x[X_DR], -lim, lim) / lim
    return -x[3] * math.tan(delta) / p[FP_WHEELBASE]


@njit(cache=True)
def _rolling_friction_nb(x: np.ndarray, x0: np.ndarray, aux: np.ndarray, p: np.ndarray,
                         gravity: float, dt: float) -> None:
    """On the wheels, slow the along-track speed by (mu_roll + brake mu_brake) g dt, and
    the yaw rate the steered wheel imposes (proportional to it) with it; a wheel that
    ends the step stopped has not rolled (static friction holds the position of the
    step's start)."""
    if aux[AUX_ON_GROUND] == 0.0 or p[P_GROUND_MODE] != 1.0:
        return
    sp = math.sqrt(x[3] * x[3] + x[5] * x[5])
    mu = p[FP_ROLL_MU] + _clip(p[FP_BRAKE], 0.0, 1.0) * p[FP_BRAKE_MU]
    f = sp - mu * gravity * dt
    if f > 0.0:
        x[3] *= f / sp
        x[5] *= f / sp
        x[12] *= f / sp
        return
    x[3] = 0.0
    x[5] = 0.0
    x[12] = 0.0
    x[0] = x0[0]
    x[1] = x0[1]


@njit(cache=True)
def fixedwing_step_nb(x: np.ndarray, u: np.ndarray, env: np.ndarray, p: np.ndarray,
                      tbl: np.ndarray, aux: np.ndarray, batt: np.ndarray, wind: np.ndarray,
                      noise: np.ndarray, work: np.ndarray, dt: float, n_steps: int) -> None:
    """Advance ``n_steps`` RK4 steps of ``dt`` s with commands ``u`` held (same contract as
    :func:`vehicles.multirotor.multirotor_step_nb`); rolling friction after ground contact."""
    k1, k2, k3, k4, xs = work[0], work[1], work[2], work[3], work[4]
    x0 = work[5]
    for _ in range(n_steps):
        x0[:] = x
        vn0, ve0, vd0 = velocity_ned_nb(x)
        wind_update_nb(wind, noise, aux[AUX_TIME_S], dt, p[P_GROUND_D] - x[X_PD],
                       vn0, ve0, vd0, env)
        fixedwing_derivatives_nb(x, u, env, p, tbl, k1)
        rk4_stage_nb(x, k1, 0.5 * dt, xs)
        fixedwing_derivatives_nb(xs, u, env, p, tbl, k2)
        rk4_stage_nb(x, k2, 0.5 * dt, xs)
        fixedwing_derivatives_nb(xs, u, env, p, tbl, k3)
        rk4_stage_nb(x, k3, dt, xs)
        fixedwing_derivatives_nb(xs, u, env, p, tbl, k4)
        rk4_finish_nb(x, k1, k2, k3, k4, dt)
        x[X_ENG] = _clip(x[X_ENG], 0.0, 1.0)
        aux[AUX_STEER_RATE] = steer_rate_nb(x, p)
        post_step_nb(x, aux, p, x0, vn0, ve0, vd0, env[ENV_GRAVITY], dt)
        _rolling_friction_nb(x, x0, aux, p, env[ENV_GRAVITY], dt)
        aux[AUX_POWER_W] = fixedwing_power_nb(x, env, p, tbl)
        battery_update_nb(batt, aux, env, dt)
