"""Numerical linearisation at hover vs seed 000's analytic hover model and seed 002's
motor-state structure; agreement with python-control's own linearize."""
import dataclasses

import control
import numpy as np
import pytest

from tools.analysis.linearize import iosystem, linearize
from tools.analysis.modes import modes
from tools.analysis.multirotor.trim import trim_hover
from vehicles import make_model
from vehicles.layout import ENV_RHO, ENV_VOLT
from vehicles.atmosphere import RHO0_KG_M3
from vehicles.spec import DragSpec

from tests.conftest import MULTIROTORS, model_of, spec_of

G = 9.80665


def seed000_model():
    """The mini quad exactly as seed 000 models it: no drag, no rotor inertia."""
    spec = spec_of("mini-quad")
    prop = dataclasses.replace(spec.propulsion, rotor_inertia_kg_m2=0.0)
    return make_model(dataclasses.replace(spec, drag=DragSpec(), propulsion=prop))


def test_hover_model_matches_seed000_analytic_subsystems():
    model = seed000_model()
    trim = trim_hover(model)
    lm = linearize(model, trim.x, trim.u, trim.env, inputs="wrench")
    rigid = [s for s in lm.state_names if not s.startswith("omega")]
    sub = lm.submodel(rigid, ["Zc", "Lc", "Mc", "Nc"])
    m, ix, iy, iz = 0.1, 2e-4, 1.6e-4, 3.2e-4
    a = np.zeros((12, 12))
    b = np.zeros((12, 4))
    i = {s: k for k, s in enumerate(sub.state_names)}
    # longitudinal (x, u, theta, q)
    a[i["pn"], i["u"]] = 1.0
    a[i["u"], i["theta"]] = -G
    a[i["theta"], i["q"]] = 1.0
    b[i["q"], 2] = 1.0 / iy
    # lateral (y, v, phi, p)
    a[i["pe"], i["v"]] = 1.0
    a[i["v"], i["phi"]] = G
    a[i["phi"], i["p"]] = 1.0
    b[i["p"], 1] = 1.0 / ix
    # vertical and spin
    a[i["pd"], i["w"]] = 1.0
    b[i["w"], 0] = 1.0 / m
    a[i["psi"], i["r"]] = 1.0
    b[i["r"], 3] = 1.0 / iz
    assert np.allclose(sub.A, a, atol=1e-6, rtol=0)
    assert np.allclose(sub.B, b, atol=1e-6 * np.abs(b).max(), rtol=1e-6)


@pytest.mark.parametrize("name", ["y6", "quad-x"])
def test_motor_states_have_seed002_structure(name):
    """d(omega)/dt = -omega/tau_m + K_u/tau_m mu: a -1/tau_m diagonal block, and thrust
    columns dw_dot/d(omega_i) = -(2 Ka omega_i + Kb) K_w,i (rho/rho0) / m (z is down: seed
    002 prints this row with a + sign, a sign slip)."""
    model = model_of(name)
    spec = spec_of(name)
    trim = trim_hover(model)
    lm = linearize(model, trim.x, trim.u, trim.env)
    n = model.n_rotors
    tau = spec.propulsion.motor_tau_s
    motor = slice(12, 12 + n)
    assert np.allclose(lm.A[motor, motor], -np.eye(n) / tau, rtol=1e-7, atol=1e-7)
    ku = spec.propulsion.omega_max_rad_s * trim.env[ENV_VOLT] / spec.propulsion.voltage_nominal_v
    assert np.allclose(lm.B[motor, :], np.eye(n) * ku / tau, rtol=1e-7)
    # the only direct effect of a command on the body is seed 003's yaw counter-moment:
    # spinning a rotor up reacts on the body with -J_r d(omega)/dt along its spin axis
    jr = spec.propulsion.rotor_inertia_kg_m2
    spin = np.array([r.spin for r in spec.rotors])
    moment = np.zeros((3, n))
    moment[2] = jr * spin * ku / tau
    assert np.allclose(lm.B[9:12, :], np.linalg.inv(spec.inertia) @ moment, rtol=1e-6, atol=1e-9)
    assert np.allclose(lm.B[:9, :], 0.0, atol=1e-9)
    rho = trim.env[ENV_RHO] / RHO0_KG_M3
    prop = spec.propulsion
    scale = np.array([r.thrust_scale for r in spec.rotors])
    expect = -(2 * prop.ka_n_per_rad2_s2 * trim.rotor_speeds_rad_s + prop.kb_n_per_rad_s) \
        * scale * rho / spec.mass_kg
    assert np.allclose(lm.A[lm.index("w"), motor], expect, rtol=1e-7)


def test_python_control_linearize_agrees():
    model = model_of("quad-x")
    trim = trim_hover(model)
    ours = linearize(model, trim.x, trim.u, trim.env)
    sys = iosystem(model, trim.env)
    theirs = control.linearize(sys, ours.xi0, ours.v0)
    assert np.allclose(theirs.A, ours.A, atol=1e-3, rtol=1e-4)
    assert np.allclose(theirs.B, ours.B, rtol=1e-4)
    ss = ours.ss
    assert list(ss.state_labels) == list(ours.state_names)
    assert list(ss.input_labels) == ["motor1", "motor2", "motor3", "motor4"]


@pytest.mark.parametrize("name", MULTIROTORS)
def test_hover_modes_are_named_and_physical(name):
    model = model_of(name)
    trim = trim_hover(model)
    lm = linearize(model, trim.x, trim.u, trim.env)
    result = modes(lm.A, lm.state_names)
    names = [m.name for m in result]
    assert len(set(names)) == len(names)
    tau = spec_of(name).propulsion.motor_tau_s
    motor_modes = [m for m in result if m.name.startswith("motor")]
    assert len(motor_modes) == model.n_rotors
    assert all(m.tau_s == pytest.approx(tau, rel=1e-6) for m in motor_modes)
    # drag makes the velocity modes stable subsidences with tau = m / D
    surge = next(m for m in result if m.name.startswith("surge"))
    assert surge.tau_s == pytest.approx(spec_of(name).mass_kg / spec_of(name).drag.linear_n_s_m[0],
                                        rel=1e-6)
    # no unstable open-loop mode at hover
    assert all(m.eigenvalue.real <= 1e-7 for m in result)
