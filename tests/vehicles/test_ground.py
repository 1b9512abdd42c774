"""Ground contact: a multirotor's feet are spring-damper contacts with friction.  It rests
without drifting, lifts off, detects touchdown and crash, and a tilted touchdown rotates
the airframe over time -- with rates and specific force the IMU feels."""
import math

import numpy as np
import pytest

from tools.analysis.multirotor.trim import trim_hover
from vehicles import Aircraft, GeoPoint, WindSpec
from vehicles.ground import SKID_DEFLECTION_M
from vehicles.multirotor import landing_gear
from vehicles.layout import ENV_FDIST_N
from vehicles.rotation import dcm_ned_from_frd, quat_multiply

from tests.conftest import MULTIROTORS, model_of

G = 9.80665


@pytest.mark.parametrize("name", MULTIROTORS)
def test_resting_on_ground_for_60_s_stays_put(name):
    model = model_of(name)
    ac = Aircraft(model)
    ac.set_commands(np.full(model.n_inputs, 0.15))      # motors at spin-min
    ac.run_for(60.0)
    pos = ac.position_ned
    assert np.hypot(pos[0], pos[1]) < 1e-9                     # no drift
    assert 0.0 < pos[2] < 1.1 * SKID_DEFLECTION_M              # on its gear's static deflection
    assert np.abs(ac.velocity_ned).max() < 1e-6
    assert np.abs(ac.euler).max() < 1e-9
    assert ac.on_ground and not ac.crashed and ac.touchdowns == 0
    # the accelerometer feels the ground reaction
    assert ac.specific_force == pytest.approx([0.0, 0.0, -G], abs=1e-6)


def test_takes_off_when_thrust_exceeds_weight():
    model = model_of("quad-x")
    ac = Aircraft(model)
    hover = trim_hover(model).u
    ac.set_commands(hover * 1.15)
    ac.run_for(2.0)
    assert ac.position_ned[2] < -1.0
    assert not ac.on_ground


def fall_from(height_m, name="quad-x", euler=(0.0, 0.0, 0.0), wind=None, seconds=None):
    model = model_of(name)
    ac = Aircraft(model, state=model.initial_state(position_ned_m=(0.0, 0.0, -height_m), euler_rad=euler),
                  wind=wind or WindSpec())
    ac.run_for(seconds if seconds is not None else np.sqrt(2 * height_m / 9.8) + 1.0)
    return ac


def test_gentle_touchdown_is_a_landing():
    ac = fall_from(0.1)
    assert ac.on_ground and ac.touchdowns == 1 and not ac.crashed
    assert ac.last_impact_speed_m_s == pytest.approx(np.sqrt(2 * G * 0.1), rel=0.05)


def test_hard_touchdown_is_a_crash():
    ac = fall_from(5.0)
    assert ac.on_ground and ac.touchdowns >= 1 and ac.crashed
    assert ac.last_impact_speed_m_s > 3.0 or ac.touchdowns > 1


def test_friction_holds_a_push_below_mu_m_g_and_slides_beyond():
    model = model_of("quad-x")
    mu = model.spec.ground.friction
    weight = model.mass_kg * G
    for push, slides in ((0.5 * mu * weight, False), (1.5 * mu * weight, True)):
        ac = Aircraft(model)
        ac.env[ENV_FDIST_N] = push
        ac.run_for(2.0)
        moved = ac.position_ned[0]
        if slides:
            assert moved > 1.0
        else:   # regularised Coulomb friction: a creep of the slip speed's order at most
            assert 0.0 <= moved < 0.05


def lowest_foot_height(ac) -> float:
    legs = landing_gear(ac.model.spec)
    r = dcm_ned_from_frd(ac.quaternion)
    return float(-(ac.position_ned[2] + (r @ legs.T)[2]).max() + legs[:, 2].max())


@pytest.mark.parametrize("wind_m_s,tilt_deg", [(0.0, 10.0), (0.0, 30.0), (5.0, 20.0), (8.0, 20.0)])
def test_tilted_touchdown_rotates_the_airframe_over_time_and_the_gyros_see_it(wind_m_s, tilt_deg):
    """Dropped unpowered from 0.3 m, pitched into a wind: the gear levels the airframe over
    tens of milliseconds (not in one step) without rebounding or tipping, it stays down
    (no foot-clearance hop), and integrating the body rates the IMU is given reproduces
    the rotation the ground imposed.  (Powered landings in winds to 15 m/s at their lean
    angles are in tests/autopilot/copter/test_touchdown.py.)"""
    model = model_of("quad-x")
    tilt = math.radians(tilt_deg)
    ac = Aircraft(model, state=model.initial_state(position_ned_m=(0.0, 0.0, -0.3), euler_rad=(0.0, -tilt, 0.0)),
                  wind=WindSpec(wind_m_s, 0.0), home=GeoPoint(-35.363261, 149.165230, 584.0))
    q_gyro = ac.quaternion.copy()
    pitch, heights, steps = [], [], int(1.5 / ac.dt_s)
    for _ in range(steps):
        ac.step(1)
        w = ac.x[10:13] * ac.dt_s            # the rate held over the step, as the IMU integrates it
        n = np.linalg.norm(w)
        dq = np.concatenate([[math.cos(n / 2)], (w / n) * math.sin(n / 2)]) if n > 0 else np.array([1.0, 0, 0, 0])
        q_gyro = quat_multiply(q_gyro, dq)
        pitch.append(ac.euler[1])
        heights.append(lowest_foot_height(ac))
    pitch = np.degrees(np.array(pitch))
    assert ac.on_ground and not ac.crashed
    assert abs(pitch[-1]) < 1.0                                   # levelled out
    # no step levels it at once: the largest pitch change per 1 ms step is small
    assert np.abs(np.diff(pitch)).max() < 2.0
    # the gyro-integrated attitude ends where the truth does (no invisible rotation)
    err = 2 * math.degrees(math.acos(min(1.0, abs(float(np.dot(q_gyro / np.linalg.norm(q_gyro), ac.quaternion))))))
    assert err < 0.5
    # no rebound past level, and once a foot is down the gear stays on the ground
    first = next(i for i, h in enumerate(heights) if h <= 0.0)
    assert pitch[first:].max() < 12.0
    assert max(heights[first:]) < 0.01
    assert ac.touchdowns == 1


def test_starting_state_on_the_ground_is_at_rest():
    """The simulator's default start (CG at the ground height, level): the feet just touch
    unloaded and settle onto the static deflection without a bounce."""
    model = model_of("hexa-x")
    ac = Aircraft(model)
    ac.run_for(0.5)
    assert 0.0 < ac.position_ned[2] < 1.1 * SKID_DEFLECTION_M
    assert ac.touchdowns == 0 and ac.on_ground
