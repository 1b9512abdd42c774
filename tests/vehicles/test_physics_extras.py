"""Body drag against the air (not the ground), external disturbances, IMU bias random
walk, and the GPS receiver's rate, lag, satellites and fix type in the running loop."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from vehicles import Aircraft
from vehicles.atmosphere import RHO0_KG_M3
from vehicles.layout import ENV_RHO, ENV_WIND_D, ENV_WIND_E, ENV_WIND_N
from vehicles.multirotor import P_DLIN, P_DQUAD
from vehicles.rotation import dcm_ned_from_frd
from vehicles.sensors.gps import FIX_3D, FIX_NONE
from sitl.simulation import Simulation

from tests.conftest import model_of

AIRBORNE = (0.0, 0.0, -50.0)


def _accel_body(model, state, wind_ned=(0.0, 0.0, 0.0), env=None):
    """Translational body acceleration du/dt, dv/dt, dw/dt with the rotors stopped."""
    env = model.default_env() if env is None else env
    env[ENV_WIND_N], env[ENV_WIND_E], env[ENV_WIND_D] = wind_ned
    xdot = model.derivatives(0.0, state, np.zeros(model.n_inputs), {"env": env})
    return xdot[3:6]


def test_drag_acts_on_airspeed_relative_to_the_wind():
    """Hovering still in a 6 m/s wind feels the drag of flying 6 m/s into still air;
    drifting with the wind feels none -- for any attitude (wind rotated into body axes)."""
    model = model_of("quad-x")
    yaw = math.radians(35.0)
    still = model.initial_state(position_ned_m=AIRBORNE, euler_rad=(0.1, -0.05, yaw))
    q = still[6:10]
    r_ned_frd = np.array(_dcm(q))
    wind = np.array([6.0 * math.cos(0.4), 6.0 * math.sin(0.4), 0.5])

    flying = still.copy()
    flying[3:6] = r_ned_frd.T @ (-wind)          # body velocity of flying against the wind
    drifting = still.copy()
    drifting[3:6] = r_ned_frd.T @ wind            # carried along with the air mass

    a_still_in_wind = _accel_body(model, still, wind)
    a_flying_still_air = _accel_body(model, flying)
    a_drifting = _accel_body(model, drifting, wind)
    a_calm = _accel_body(model, still)

    # same airspeed, same drag; the body-rate coupling term omega x v is zero (no rates)
    assert np.allclose(a_still_in_wind, a_flying_still_air, atol=1e-12)
    assert np.allclose(a_drifting, a_calm, atol=1e-12)
    drag = (a_still_in_wind - a_calm) * model.mass_kg
    assert np.linalg.norm(drag) > 0.1
    # the drag pushes downwind: along +wind in NED
    drag_ned = r_ned_frd @ drag
    assert drag_ned @ wind > 0.99 * np.linalg.norm(drag_ned) * np.linalg.norm(wind)
    # and equals the table's linear + quadratic law per body axis (quadratic scaled by rho)
    p = model.params
    air_body = r_ned_frd.T @ (-wind)
    rho_ratio = model.default_env()[ENV_RHO] / RHO0_KG_M3
    expect = -(p[P_DLIN:P_DLIN + 3] * air_body
               + p[P_DQUAD:P_DQUAD + 3] * np.abs(air_body) * air_body * rho_ratio)
    assert np.allclose(drag, expect, rtol=1e-9, atol=1e-12)


def _dcm(q):
    return dcm_ned_from_frd(np.asarray(q))


def test_disturbance_force_and_moment_enter_newton_euler():
    """seed 003's F_DI (NED) and M_DI (body): a NED force accelerates the mass by F/m in
    NED whatever the attitude; a body moment gives omega_dot = J^-1 M (at zero rates)."""
    model = model_of("hexa-x")
    ac = Aircraft(model, seed=0, state=model.initial_state(position_ned_m=AIRBORNE,
                                                            euler_rad=(0.2, 0.1, 1.0)))
    env = ac.env
    x = ac.x
    base = model.derivatives(0.0, x, ac.u, {"env": env.copy()})
    force = np.array([3.0, -2.0, 1.5])
    moment = np.array([0.02, -0.03, 0.01])
    ac.set_disturbance(force_ned_n=force, moment_body_nm=moment)
    pushed = model.derivatives(0.0, x, ac.u, {"env": ac.env.copy()})
    r = ac.dcm
    dv_ned = r @ (pushed[3:6] - base[3:6])
    assert np.allclose(dv_ned, force / model.mass_kg, rtol=1e-12, atol=1e-12)
    assert np.allclose(pushed[10:13] - base[10:13], np.linalg.solve(model.inertia, moment),
                       rtol=1e-12, atol=1e-12)
    # and integrated: a free, level body pushed east for 1 s follows the 1-D law
    # m dv/dt = F - c1 v - c2 (rho/rho0) |v| v of its east (body y) drag
    ac2 = Aircraft(model, seed=0, battery_drain=False,
                   state=model.initial_state(position_ned_m=(0.0, 0.0, -500.0)))
    ac2.set_disturbance(force_ned_n=(0.0, 4.0, 0.0))
    ac2.run_for(1.0)
    p = model.params
    c1, c2 = p[P_DLIN + 1], p[P_DQUAD + 1] * ac2.env[ENV_RHO] / RHO0_KG_M3
    m = model.mass_kg
    sol = solve_ivp(lambda t, y: [y[1], (4.0 - c1 * y[1] - c2 * abs(y[1]) * y[1]) / m],
                    (0.0, 1.0), [0.0, 0.0], rtol=1e-10, atol=1e-12)
    assert ac2.position_ned[1] == pytest.approx(sol.y[0, -1], rel=1e-3)
    assert np.abs(ac2.euler[:2]).max() < 1e-9           # no moment: stays level


def test_imu_bias_random_walk_grows_as_sqrt_time():
    """The bias walk: per-sample increments of sigma_walk sqrt(dt), so over T seconds the
    bias wanders sigma_walk sqrt(T); the output at rest carries the current bias."""
    model = model_of("quad-x")
    ac = Aircraft(model, seed=11)
    imu = ac.sensors.imu
    spec = imu.spec
    dt = 1.0 / 400.0
    n = 40000
    biases = np.empty((n + 1, 6))
    biases[0] = imu.bias
    for k in range(n):
        imu.sample(ac.x, ac.aux, dt)
        biases[k + 1] = imu.bias
    steps = np.diff(biases, axis=0)
    expect = np.array([spec.gyro_bias_walk_rad_s_rts] * 3 + [spec.accel_bias_walk_m_s2_rts] * 3)
    assert np.allclose(steps.std(axis=0), expect * math.sqrt(dt), rtol=0.03)
    # independent axes, zero-mean increments
    assert np.all(np.abs(steps.mean(axis=0)) < 4 * expect * math.sqrt(dt) / math.sqrt(n))
    # the turn-on bias is drawn with its 1-sigma figure (six axes of one IMU: loose)
    assert np.all(np.abs(biases[0, :3]) < 4 * spec.gyro_bias_rad_s)
    # readings average to truth + bias: 2000 samples of gyro at the end
    tail = np.array([imu.sample(ac.x, ac.aux, dt).copy() - np.r_[0, 0, 0, 0, 0, -9.80665]
                     for _ in range(2000)])
    sigma_mean = spec.gyro_noise_rad_s_rthz / math.sqrt(dt) / math.sqrt(2000)
    assert np.all(np.abs(tail[:, :3].mean(axis=0) - imu.bias[:3]) < 5 * sigma_mean
                  + 2000 * expect[:3] * math.sqrt(dt))


def test_gps_in_the_loop_rate_lag_satellites_and_loss():
    """In the running simulation the receiver delivers 10 fixes per second, each 100 ms
    after it was measured (SIM_GPS_LAG_MS), 3-D with 14 satellites; switched off it
    reports no fix with no satellites."""
    sim = Simulation(vehicle="quad-x", seed=2)
    got = []
    ap = sim.autopilot
    orig = ap.set_gps

    def spy(reading):
        got.append((sim.aircraft.time_s, reading))
        return orig(reading)

    ap.set_gps = spy
    sim.run_for(10.0)
    times = np.array([g[0] for g in got])
    assert len(got) == pytest.approx(100, abs=1)
    assert np.allclose(np.diff(times), 0.1, atol=1e-6)
    lags = np.array([t - r.time_s for t, r in got])
    assert np.allclose(lags, 0.1, atol=1e-6)
    assert all(r.fix_type == FIX_3D and r.satellites == 14 for _, r in got)
    sim.aircraft.sensors.gps.enabled = False
    got.clear()
    sim.run_for(1.0)
    assert got and all(r.fix_type == FIX_NONE and r.satellites == 0 for _, r in got[1:])
