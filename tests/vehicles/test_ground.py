"""Ground contact: rests without sinking, lifts off, detects touchdown and crash."""
import math

import numpy as np
import pytest

from tools.trim import trim_hover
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


def test_gyros_feel_the_rotation_the_ground_imposes():
    """A vehicle touching down rolled 12 deg is levelled by the skid constraint; the IMU's
    delta angle over that moment is the -12 deg roll it underwent (without it the
    estimator kept the tilt it last saw: up to 14 deg of attitude error after a landing
    tilted into an 8 m/s wind), and resting afterwards it reads no rotation."""
    model = model_of("quad-x")
    roll = math.radians(12.0)
    ac = Aircraft(model, seed=4, state=model.initial_state(position_ned_m=(0.0, 0.0, -0.002),
                                                           euler_rad=(roll, 0.0, 0.3)))
    imu = ac.sensors.imu
    imu.sample(ac.x, ac.aux, 1e-3)                 # start a fresh delta-angle interval
    ac.run_for(0.05)
    assert ac.on_ground and abs(ac.euler[0]) < 1e-12
    gyro = imu.sample(ac.x, ac.aux, 0.05).copy()
    delta = gyro[:3] * 0.05 - imu.bias[:3] * 0.05
    assert delta[0] == pytest.approx(-roll, abs=2e-3)
    assert abs(delta[1]) < 2e-3 and abs(delta[2]) < 2e-3
    ac.run_for(1.0)
    rest = imu.sample(ac.x, ac.aux, 1.0)[:3] - imu.bias[:3]
    assert np.all(np.abs(rest) < 1e-3)
