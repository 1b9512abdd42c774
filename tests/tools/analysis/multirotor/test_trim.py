"""Hover trim of every multirotor: thrust = weight, balanced wrench, and a real equilibrium."""
import dataclasses

import numpy as np
import pytest

from tools.analysis.multirotor.trim import trim_hover
from vehicles import DEFAULT_HOME, Aircraft, make_model
from vehicles.frames import y6_layout
from vehicles.rotation import quat_to_euler

from tests.conftest import MULTIROTORS, SYMMETRIC, model_of, spec_of


@pytest.mark.parametrize("name", MULTIROTORS)
def test_trim_balances_weight(name):
    trim = trim_hover(model_of(name))
    assert trim.total_thrust_n == pytest.approx(trim.weight_n, rel=1e-3)
    assert trim.residual_wrench_ratio < 1e-9
    assert np.all((trim.u > 0.0) & (trim.u < 1.0))


@pytest.mark.parametrize("name", SYMMETRIC)
def test_symmetric_frames_trim_at_equal_speeds(name):
    speeds = trim_hover(model_of(name)).rotor_speeds_rad_s
    assert np.ptp(speeds) < 1e-9 * speeds.mean()


def test_y6_coaxial_loss_raises_trim_speeds():
    spec = spec_of("y6")
    lossless = dataclasses.replace(spec, rotors=y6_layout(0.2598, 0.15, 0.30, 1.0, 0.035))
    with_loss = trim_hover(model_of("y6")).rotor_speeds_rad_s
    without = trim_hover(make_model(lossless)).rotor_speeds_rad_s
    assert with_loss.mean() > without.mean() * 1.04
    # thrust balance: upper rotors carry more thrust than lower ones at these speeds
    thrusts = trim_hover(model_of("y6")).thrusts_n
    assert np.all(thrusts[0::2] > thrusts[1::2])


@pytest.mark.parametrize("name", MULTIROTORS)
def test_ten_seconds_from_trim_stays_put(name):
    """From trim, no wind, state of charge held: within 1 mm and 1e-4 rad after 10 s.

    The trim is an equilibrium of the state at a given state of charge.  With the pack
    draining, the open-loop trim commands lose thrust as the voltage falls (the vehicle
    sinks ~0.4-0.6 m in 10 s): that is the battery model working, tested below."""
    model = model_of(name)
    trim = trim_hover(model, alt_amsl_m=DEFAULT_HOME.alt_m + 20.0)
    x0 = trim.x.copy()
    x0[2] = -20.0
    ac = Aircraft(model, state=x0, battery_drain=False)
    ac.set_commands(trim.u)
    ac.run_for(10.0)
    assert np.linalg.norm(ac.position_ned - x0[0:3]) < 1e-3
    assert np.max(np.abs(quat_to_euler(ac.quaternion) - quat_to_euler(x0[6:10]))) < 1e-4


def test_from_trim_with_the_pack_draining_it_sinks_as_the_voltage_falls():
    model = model_of("quad-x")
    trim = trim_hover(model, alt_amsl_m=DEFAULT_HOME.alt_m + 20.0)
    x0 = trim.x.copy()
    x0[2] = -20.0
    ac = Aircraft(model, state=x0, battery_drain=True)
    v0 = ac.battery_state["voltage_v"]
    ac.set_commands(trim.u)
    ac.run_for(10.0)
    assert 0.05 < ac.position_ned[2] - x0[2] < 2.0           # sinking, not falling
    assert ac.velocity_ned[2] > 0.0
    assert np.all(ac.rotor_speeds < trim.rotor_speeds_rad_s)
    assert ac.battery_state["voltage_v"] < v0


def test_trim_depends_on_air_density():
    model = model_of("quad-x")
    low = trim_hover(model, alt_amsl_m=0.0).rotor_speeds_rad_s.mean()
    high = trim_hover(model, alt_amsl_m=3000.0).rotor_speeds_rad_s.mean()
    assert high > low * 1.1
