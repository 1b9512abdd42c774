"""The generic multirotor: any rotor table, one set of equations.

Forces compose (ArduPilot ``Frame::calculate_forces``): per rotor, thrust along its axis
at its hub and the drag torque against its spin; the rotors' gyroscopic moment
``-omega x h_r`` and the reaction to their acceleration ``-dh_r/dt`` (seed 003's
gyroscopic and yaw counter-moments, written for any rotor axis); body drag vs airspeed;
gravity; the environment's disturbance force and moment.  The sum goes into the rigid
body of :mod:`vehicles.rigid_body`.

State: the 13 rigid-body states then one rotor speed (rad/s) per rotor, each following
seed 002's first-order motor model.  Input ``u``: one normalised ESC command per rotor.

``multirotor_derivatives_nb`` is the one copy of the dynamics: the simulator integrates it,
trim and linearisation differentiate it.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from vehicles.atmosphere import RHO0_KG_M3
from vehicles.battery import battery_update_nb
from vehicles.ground import (A_ON, MAX_LEGS, N_ANCHOR, lowest_foot_clearance_nb, skid_anchor_update_nb,
                             skid_contact_wrench_nb, skid_parameters, skid_touchdown_nb)
from vehicles.integrator import post_step_nb, rk4_finish_nb, rk4_stage_nb, velocity_ned_nb
from vehicles.layout import (AUX_POWER_W, AUX_TIME_S, ENV_FDIST_D, ENV_FDIST_E, ENV_FDIST_N,
                             ENV_GRAVITY, ENV_MDIST_X, ENV_MDIST_Y, ENV_MDIST_Z, ENV_RHO,
                             ENV_VOLT, ENV_WIND_D, ENV_WIND_E, ENV_WIND_N, N_RIGID, P_COMMON,
                             P_CRASH_SPEED, P_CRASH_TILT, P_GROUND_D, P_GROUND_MODE, P_J, P_JINV,
                             P_MASS, X_PD)
from vehicles.rigid_body import rigid_body_derivatives_nb
from vehicles.spec import MultirotorSpec
from vehicles.wind import wind_update_nb

# rotor table columns
(R_PX, R_PY, R_PZ, R_AX, R_AY, R_AZ, R_SX, R_SY, R_SZ, R_KA, R_KB, R_KTAU, R_TAU, R_WMAX,
 R_JR, R_SCALE, R_FAIL) = range(17)
N_RCOL = 17

# multirotor-specific parameter slots
P_VNOM = P_COMMON            # voltage at which omega_max is reached, V
P_EFF = P_COMMON + 1         # propulsion efficiency, shaft / electrical
P_DLIN = P_COMMON + 2        # 3: linear drag, N s/m
P_DQUAD = P_COMMON + 5       # 3: quadratic drag at rho0, N s^2/m^2
P_RDLIN = P_COMMON + 8       # 3: linear rotational drag, N m s
P_RDQUAD = P_COMMON + 11     # 3: quadratic rotational drag, N m s^2
P_SKID_K = P_COMMON + 14     # landing gear: stiffness per foot, N/m
P_SKID_C = P_COMMON + 15     # damping per foot, N s/m
P_SKID_MU = P_COMMON + 16    # friction coefficient
P_NLEGS = P_COMMON + 18      # number of feet
P_LEG_REACH = P_COMMON + 19  # farthest foot from the CG, m (skips the contact test aloft)
P_LEGS = P_COMMON + 20       # MAX_LEGS x 3: foot positions, body FRD, m
# MAX_LEGS x N_ANCHOR: the feet's stiction anchors -- contact state held over a step (as the
# environment is) and moved after it, not vehicle data; none in a fresh pack
P_ANCHORS = P_LEGS + 3 * MAX_LEGS
N_PARAMS = P_ANCHORS + N_ANCHOR * MAX_LEGS


def landing_gear(spec: MultirotorSpec) -> np.ndarray:
    """Foot positions (n x 3, body FRD, m): the spec's, or four feet at 45 deg between
    the body axes under the rotors (see :class:`vehicles.spec.GroundSpec`)."""
    g = spec.ground
    if g.legs:
        return np.array(g.legs, dtype=float)
    radius = g.leg_radius_fraction * float(np.mean([math.hypot(r.position_m[0], r.position_m[1])
                                                    for r in spec.rotors]))
    a = [math.radians(45.0 + 90.0 * k) for k in range(4)]
    depth = g.leg_depth_fraction * radius
    return np.array([[radius * math.cos(b), radius * math.sin(b), depth] for b in a])


def pack_multirotor(spec: MultirotorSpec, ground_d_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Flat (params, rotor table) arrays of a spec for the kernels."""
    p = np.zeros(N_PARAMS)
    inertia = spec.inertia
    p[P_MASS] = spec.mass_kg
    p[P_J:P_J + 9] = inertia.ravel()
    p[P_JINV:P_JINV + 9] = np.linalg.inv(inertia).ravel()
    p[P_GROUND_D] = ground_d_m
    p[P_CRASH_SPEED] = spec.ground.crash_speed_m_s
    p[P_CRASH_TILT] = math.radians(spec.ground.crash_tilt_deg)
    p[P_GROUND_MODE] = 0.0
    prop = spec.propulsion
    p[P_VNOM] = prop.voltage_nominal_v
    p[P_EFF] = prop.efficiency
    d = spec.drag
    p[P_DLIN:P_DLIN + 3] = d.linear_n_s_m
    p[P_DQUAD:P_DQUAD + 3] = d.quadratic_n_s2_m2
    p[P_RDLIN:P_RDLIN + 3] = d.rot_linear_nm_s
    p[P_RDQUAD:P_RDQUAD + 3] = d.rot_quadratic_nm_s2
    legs = landing_gear(spec)
    p[P_SKID_K], p[P_SKID_C] = skid_parameters(spec.mass_kg, len(legs))
    p[P_SKID_MU] = spec.ground.friction
    p[P_NLEGS] = len(legs)
    p[P_LEG_REACH] = float(np.max(np.linalg.norm(legs, axis=1)))
    p[P_LEGS:P_LEGS + legs.size] = legs.ravel()
    rot = np.zeros((spec.n_rotors, N_RCOL))
    for i, r in enumerate(spec.rotors):
        axis = np.asarray(r.thrust_axis, dtype=float)
        axis = axis / np.linalg.norm(axis)
        rot[i, R_PX:R_PZ + 1] = r.position_m
        rot[i, R_AX:R_AZ + 1] = axis
        rot[i, R_SX:R_SZ + 1] = r.spin * axis      # direction of the propeller's spin vector
        rot[i, R_KA] = prop.ka_n_per_rad2_s2
        rot[i, R_KB] = prop.kb_n_per_rad_s
        rot[i, R_KTAU] = prop.ktau_nm_per_rad2_s2
        rot[i, R_TAU] = prop.motor_tau_s
        rot[i, R_WMAX] = prop.omega_max_rad_s
        rot[i, R_JR] = prop.rotor_inertia_kg_m2
        rot[i, R_SCALE] = r.thrust_scale
        rot[i, R_FAIL] = 1.0
    return p, rot


@njit(cache=True)
def rotor_thrust_torque_nb(rot: np.ndarray, i: int, omega: float, rho_ratio: float) -> tuple:
    """(thrust N, drag torque N m) of rotor ``i`` spinning at ``omega`` rad/s."""
    if omega < 0.0:
        omega = 0.0
    f = rot[i, R_FAIL] * rho_ratio
    thrust = (rot[i, R_KA] * omega * omega + rot[i, R_KB] * omega) * f * rot[i, R_SCALE]
    torque = rot[i, R_KTAU] * omega * omega * f
    return thrust, torque


@njit(cache=True)
def multirotor_derivatives_nb(x: np.ndarray, u: np.ndarray, env: np.ndarray, p: np.ndarray,
                              rot: np.ndarray, out: np.ndarray) -> None:
    """Write dx/dt of a multirotor into ``out`` (pure: reads only its arguments)."""
    n = rot.shape[0]
    rho_ratio = env[ENV_RHO] / RHO0_KG_M3
    vscale = env[ENV_VOLT] / p[P_VNOM]
    pr, qr, rr = x[10], x[11], x[12]
    fx = fy = fz = 0.0
    mx = my = mz = 0.0
    hx = hy = hz = 0.0
    hdx = hdy = hdz = 0.0
    for i in range(n):
        w = x[N_RIGID + i]
        c = u[i]
        if c < 0.0:
            c = 0.0
        elif c > 1.0:
            c = 1.0
        wdot = (c * rot[i, R_WMAX] * vscale - w) / rot[i, R_TAU]
        out[N_RIGID + i] = wdot
        thrust, torque = rotor_thrust_torque_nb(rot, i, w, rho_ratio)
        tx, ty, tz = thrust * rot[i, R_AX], thrust * rot[i, R_AY], thrust * rot[i, R_AZ]
        px, py, pz = rot[i, R_PX], rot[i, R_PY], rot[i, R_PZ]
        sx, sy, sz = rot[i, R_SX], rot[i, R_SY], rot[i, R_SZ]
        fx += tx
        fy += ty
        fz += tz
        mx += py * tz - pz * ty - torque * sx
        my += pz * tx - px * tz - torque * sy
        mz += px * ty - py * tx - torque * sz
        jr = rot[i, R_JR]
        wpos = w if w > 0.0 else 0.0
        hx += jr * wpos * sx
        hy += jr * wpos * sy
        hz += jr * wpos * sz
        hdx += jr * wdot * sx
        hdy += jr * wdot * sy
        hdz += jr * wdot * sz
    # rotor angular momentum: gyroscopic moment and reaction to spin-up
    mx -= qr * hz - rr * hy + hdx
    my -= rr * hx - pr * hz + hdy
    mz -= pr * hy - qr * hx + hdz
    qw, qx, qy, qz = x[6], x[7], x[8], x[9]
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
    fx -= p[P_DLIN] * ua + p[P_DQUAD] * abs(ua) * ua * rho_ratio
    fy -= p[P_DLIN + 1] * va + p[P_DQUAD + 1] * abs(va) * va * rho_ratio
    fz -= p[P_DLIN + 2] * wa + p[P_DQUAD + 2] * abs(wa) * wa * rho_ratio
    mx -= p[P_RDLIN] * pr + p[P_RDQUAD] * abs(pr) * pr
    my -= p[P_RDLIN + 1] * qr + p[P_RDQUAD + 1] * abs(qr) * qr
    mz -= p[P_RDLIN + 2] * rr + p[P_RDQUAD + 2] * abs(rr) * rr
    # gravity and disturbance force (NED) into body axes
    mg = p[P_MASS] * env[ENV_GRAVITY]
    dn, de, dd = env[ENV_FDIST_N], env[ENV_FDIST_E], env[ENV_FDIST_D]
    fx += b02 * mg + b00 * dn + b01 * de + b02 * dd
    fy += b12 * mg + b10 * dn + b11 * de + b12 * dd
    fz += b22 * mg + b20 * dn + b21 * de + b22 * dd
    mx += env[ENV_MDIST_X]
    my += env[ENV_MDIST_Y]
    mz += env[ENV_MDIST_Z]
    # landing gear on the ground
    if x[X_PD] + p[P_LEG_REACH] > p[P_GROUND_D]:
        n_legs = int(p[P_NLEGS])
        legs = p[P_LEGS:P_LEGS + 3 * n_legs].reshape((n_legs, 3))
        anchors = p[P_ANCHORS:P_ANCHORS + N_ANCHOR * n_legs].reshape((n_legs, N_ANCHOR))
        f, m, _ = skid_contact_wrench_nb(x, p[P_GROUND_D], legs, n_legs, p[P_SKID_K],
                                         p[P_SKID_C], p[P_SKID_MU], anchors)
        fx += f[0]
        fy += f[1]
        fz += f[2]
        mx += m[0]
        my += m[1]
        mz += m[2]
    rigid_body_derivatives_nb(x, fx, fy, fz, mx, my, mz, p[P_MASS],
                              p[P_J:P_J + 9], p[P_JINV:P_JINV + 9],
                              out)


@njit(cache=True)
def multirotor_power_nb(x: np.ndarray, env: np.ndarray, p: np.ndarray, rot: np.ndarray) -> float:
    """Electrical power drawn by the propulsion, W: sum of shaft power Q w / efficiency."""
    rho_ratio = env[ENV_RHO] / RHO0_KG_M3
    power = 0.0
    for i in range(rot.shape[0]):
        w = x[N_RIGID + i]
        if w > 0.0:
            _, torque = rotor_thrust_torque_nb(rot, i, w, rho_ratio)
            power += torque * w
    return power / p[P_EFF]


@njit(cache=True)
def skid_state_nb(x: np.ndarray, aux: np.ndarray, p: np.ndarray, vd0: float) -> None:
    """Ground-contact bookkeeping after a step that began with down velocity ``vd0``."""
    n_legs = int(p[P_NLEGS])
    anchors = p[P_ANCHORS:P_ANCHORS + N_ANCHOR * n_legs].reshape((n_legs, N_ANCHOR))
    normal, clearance = 0.0, np.inf
    if x[X_PD] + p[P_LEG_REACH] > p[P_GROUND_D]:
        legs = p[P_LEGS:P_LEGS + 3 * n_legs].reshape((n_legs, 3))
        normal = skid_anchor_update_nb(x, p[P_GROUND_D], legs, n_legs, p[P_SKID_K],
                                       p[P_SKID_C], p[P_SKID_MU], anchors)
        clearance = lowest_foot_clearance_nb(x, p[P_GROUND_D], legs, n_legs)
    else:
        for i in range(n_legs):
            anchors[i, A_ON] = 0.0
    skid_touchdown_nb(x, aux, p, normal, clearance, vd0)


@njit(cache=True)
def multirotor_step_nb(x: np.ndarray, u: np.ndarray, env: np.ndarray, p: np.ndarray,
                       rot: np.ndarray, aux: np.ndarray, batt: np.ndarray, wind: np.ndarray,
                       noise: np.ndarray, work: np.ndarray, dt: float, n_steps: int) -> None:
    """Advance ``n_steps`` RK4 steps of ``dt`` seconds with commands ``u`` held.

    Per step: wind/turbulence update, RK4 on :func:`multirotor_derivatives_nb` with the
    environment held, constraints (:func:`vehicles.integrator.post_step_nb`), battery
    draw.  ``work`` is scratch of shape (6, len(x)).  ``noise`` must hold ``n_steps``
    unused rows when turbulence is on (the caller refills it).
    """
    k1, k2, k3, k4, xs = work[0], work[1], work[2], work[3], work[4]
    x0 = work[5]
    for _ in range(n_steps):
        for i in range(x.shape[0]):      # a loop, not x0[:] = x: the slice's shape check
            x0[i] = x[i]                 # costs ~3 s of compiling on a first run
        vn0, ve0, vd0 = velocity_ned_nb(x)
        wind_update_nb(wind, noise, aux[AUX_TIME_S], dt, p[P_GROUND_D] - x[X_PD],
                       vn0, ve0, vd0, env)
        multirotor_derivatives_nb(x, u, env, p, rot, k1)
        rk4_stage_nb(x, k1, 0.5 * dt, xs)
        multirotor_derivatives_nb(xs, u, env, p, rot, k2)
        rk4_stage_nb(x, k2, 0.5 * dt, xs)
        multirotor_derivatives_nb(xs, u, env, p, rot, k3)
        rk4_stage_nb(x, k3, dt, xs)
        multirotor_derivatives_nb(xs, u, env, p, rot, k4)
        rk4_finish_nb(x, k1, k2, k3, k4, dt)
        for i in range(N_RIGID, x.shape[0]):
            if x[i] < 0.0:
                x[i] = 0.0
        post_step_nb(x, aux, p, x0, vn0, ve0, vd0, env[ENV_GRAVITY], dt)
        skid_state_nb(x, aux, p, vd0)
        aux[AUX_POWER_W] = multirotor_power_nb(x, env, p, rot)
        battery_update_nb(batt, aux, env, dt)
