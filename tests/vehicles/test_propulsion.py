"""Motor lag, thrust law and density, battery sag and voltage limit, motor failure,
rotor gyroscopic and counter-moments (angular momentum of body + rotors conserved)."""
import dataclasses
import math

import numpy as np
import pytest

from tools.analysis.multirotor.trim import trim_hover
from vehicles import Aircraft, make_model
from vehicles.atmosphere import RHO0_KG_M3
from vehicles.battery import BatterySpec
from vehicles.spec import DragSpec

from tests.conftest import model_of, spec_of


def test_motor_first_order_lag():
    """Seed 002: a command step reaches 1 - 1/e of the target after tau_m."""
    model = model_of("quad-x")
    spec = spec_of("quad-x")
    ac = Aircraft(model, battery_drain=False)
    ac.set_commands([0.3] * 4)
    tau = spec.propulsion.motor_tau_s
    ac.run_for(tau)
    volt = ac.battery_state["voltage_v"]
    target = 0.3 * spec.propulsion.omega_max_rad_s * volt / spec.propulsion.voltage_nominal_v
    assert ac.rotor_speeds[0] == pytest.approx(target * (1 - math.exp(-1)), rel=0.01)


def test_pwm_maps_to_command():
    prop = spec_of("quad-x").propulsion
    assert prop.command_from_pwm(1000) == 0.0
    assert prop.command_from_pwm(1500) == 0.5
    assert prop.command_from_pwm(2300) == 1.0
    assert prop.pwm_from_command(0.25) == 1250.0


def test_battery_sag_and_drain():
    batt = BatterySpec(cells=4, capacity_ah=5.0, internal_resistance_ohm=0.02, avionics_current_a=0.0)
    v_idle, i_idle = batt.terminal_voltage(1.0, 0.0)
    assert v_idle == pytest.approx(16.8) and i_idle == 0.0
    v, i = batt.terminal_voltage(1.0, 300.0)
    assert v == pytest.approx(16.8 - 0.02 * i, rel=1e-12)
    assert v * i == pytest.approx(300.0, rel=1e-12)
    assert batt.ocv_v(0.5) == pytest.approx(4 * 3.82)
    # a quad hovering drains the pack at the current it draws
    model = model_of("quad-x")
    trim = trim_hover(model)
    x0 = trim.x.copy()
    x0[2] = -50.0
    ac = Aircraft(model, state=x0)
    ac.set_commands(trim.u)
    ac.run_for(5.0)
    state = ac.battery_state
    assert state["used_ah"] == pytest.approx(state["current_a"] * 5.0 / 3600.0, rel=0.02)
    assert state["soc"] == pytest.approx(1.0 - state["used_ah"] / 5.0, rel=1e-9)


def test_low_battery_limits_motor_speed():
    model = model_of("quad-x")
    full = Aircraft(model, battery_drain=False)
    spec = spec_of("quad-x")
    low_spec = dataclasses.replace(spec, battery=dataclasses.replace(spec.battery, initial_soc=0.05))
    low = Aircraft(make_model(low_spec), battery_drain=False)
    for ac in (full, low):
        ac.set_commands([1.0] * 4)
        ac.run_for(0.5)
    assert low.rotor_speeds[0] < 0.9 * full.rotor_speeds[0]


def test_thrust_scales_with_air_density():
    prop = spec_of("quad-x").propulsion
    assert prop.thrust_n(500.0, 1.0) == pytest.approx(prop.thrust_n(500.0) / RHO0_KG_M3, rel=1e-12)


def test_motor_failure_removes_thrust_and_unbalances():
    model = model_of("hexa-x")
    trim = trim_hover(model)
    x0 = trim.x.copy()
    x0[2] = -30.0
    ac = Aircraft(model, state=x0, battery_drain=False)
    ac.set_commands(trim.u)
    ac.set_motor_failure(mask=0b1, multiplier=0.0)
    ac.run_for(0.3)
    # motor 1 sits on the right arm (90 deg): losing it rolls the hexa to the right
    assert ac.euler[0] > 0.05
    assert ac.velocity_ned[2] > 0.1          # and it starts to sink
    ac.set_motor_failure(mask=0, multiplier=0.0)
    assert np.all(ac._table[:, 16] == 1.0)


def test_rotor_spin_up_conserves_total_angular_momentum():
    """No aerodynamic torque (Ktau = 0, no drag, free fall): spinning the CCW rotors up makes
    the body yaw the other way so that I r + J_r sum(spin_i w_i) about z stays zero
    (seed 003's yaw counter-moment); a body rate then tilts the rotor momentum, which the
    gyroscopic moment accounts for (total momentum vector conserved in NED)."""
    spec = spec_of("quad-x")
    prop = dataclasses.replace(spec.propulsion, ktau_nm_per_rad2_s2=1e-30, ka_n_per_rad2_s2=1e-30)
    spec = dataclasses.replace(spec, propulsion=prop, drag=DragSpec())
    model = make_model(spec)
    x0 = model.initial_state(position_ned_m=(0, 0, -1e5), rates_rad_s=(0.8, -0.5, 0.0))
    ac = Aircraft(model, state=x0, battery_drain=False)
    ac.set_commands([1.0, 1.0, 0.0, 0.0])       # motors 1, 2 are CCW
    jr = prop.rotor_inertia_kg_m2
    spin_axis = model.table[:, 6:9]

    def momentum_ned(a):
        h_body = spec.inertia @ a.rates + jr * (a.rotor_speeds @ spin_axis)
        return a.dcm @ h_body

    h0 = momentum_ned(ac)
    for _ in range(20):
        ac.run_for(0.05)
        assert np.allclose(momentum_ned(ac), h0, atol=1e-9 * max(1.0, np.linalg.norm(h0)) + 1e-10)
    assert ac.rotor_speeds[0] > 500.0
    assert ac.rates[2] > 0.3       # CCW rotors spun up: the body turned clockwise (+r)
