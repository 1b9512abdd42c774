"""Ground contact: rests without sinking, lifts off, detects touchdown and crash."""
import numpy as np
import pytest

from tools.analysis.multirotor.trim import trim_hover
from vehicles import Aircraft

from tests.conftest import MULTIROTORS, model_of


@pytest.mark.parametrize("name", MULTIROTORS)
def test_resting_on_ground_for_60_s_stays_put(name):
    model = model_of(name)
    ac = Aircraft(model)
    ac.set_commands(np.full(model.n_inputs, 0.15))      # motors at spin-min
    ac.run_for(60.0)
    assert np.all(ac.position_ned == 0.0)
    assert np.all(ac.velocity_ned == 0.0)
    assert np.allclose(ac.euler, 0.0, atol=0)
    assert ac.on_ground and not ac.crashed and ac.touchdowns == 0
    # the accelerometer feels the ground reaction
    assert ac.specific_force == pytest.approx([0.0, 0.0, -9.80665], abs=1e-9)


def test_takes_off_when_thrust_exceeds_weight():
    model = model_of("quad-x")
    ac = Aircraft(model)
    hover = trim_hover(model).u
    ac.set_commands(hover * 1.15)
    ac.run_for(2.0)
    assert ac.position_ned[2] < -1.0
    assert not ac.on_ground


def fall_from(height_m, name="quad-x"):
    model = model_of(name)
    ac = Aircraft(model, state=model.initial_state(position_ned_m=(0.0, 0.0, -height_m)))
    ac.run_for(np.sqrt(2 * height_m / 9.8) + 1.0)
    return ac


def test_gentle_touchdown_is_a_landing():
    ac = fall_from(0.1)
    assert ac.on_ground and ac.touchdowns == 1 and not ac.crashed
    assert ac.last_impact_speed_m_s == pytest.approx(np.sqrt(2 * 9.80665 * 0.1), rel=0.05)


def test_hard_touchdown_is_a_crash():
    ac = fall_from(5.0)
    assert ac.on_ground and ac.touchdowns == 1 and ac.crashed
    assert ac.last_impact_speed_m_s > 3.0
