"""The navigation filter against the simulator's truth in flight, its health flags, and
the SITL-truth mode (AHRS_EKF_TYPE = 10)."""
import numpy as np
import pytest

from autopilot import Mode
from autopilot.ekf.aiding import POS_RETRY_NO_VEL_S
from autopilot.layout import S_GPS_OK, S_POS_TR, S_VEL_TR
from sitl.simulation import Simulation

from tests.autopilot.helpers import airborne, record

# Error budget of the default sensors (vehicles/sensors): GPS position wander 0.15 m (1
# sigma) + 5 cm white, so 0.6 m is 4 sigma horizontally; barometer drift 0.2 m (1 sigma)
# vertically; velocity from GPS Doppler (0.04 m/s) and the IMU; attitude from the filter,
# observable through the GPS velocity while accelerating.
POS_ERR_H_M, POS_ERR_V_M, VEL_ERR_M_S = 0.6, 0.6, 0.25
TILT_ERR_DEG, YAW_ERR_DEG = 2.5, 4.0


def _wrap(a):
    return (a + np.pi) % (2.0 * np.pi) - np.pi


@pytest.mark.parametrize("name", ["quad-x", "hexa-x"])
def test_estimate_tracks_truth_through_a_fast_leg(name):
    """Accelerate to 10 m/s, climb 5 m, stop: position, velocity and attitude errors stay
    inside the sensors' error budget, and the health flags stay good throughout."""
    sim = airborne(name, alt_m=10.0, seed=34)
    ap = sim.autopilot
    target = ap.position_ned + np.array([60.0, 40.0, -5.0])
    ap.mode_obj.goto(target)
    rows = []
    for k in range(int(30.0 / (sim.ap_period_us * 1e-6))):
        sim.tick()
        if k % 20:
            continue
        ac = sim.aircraft
        att = np.array(ap.euler) - ac.euler
        rows.append(np.concatenate([ap.position_ned - sim.truth_relative_to_autopilot(),
                                    ap.velocity_ned - ac.velocity_ned, np.degrees(_wrap(att)),
                                    [max(ap.st[S_VEL_TR], ap.st[S_POS_TR]), np.sqrt(max(ap.st[S_VEL_TR], ap.st[S_POS_TR])), ap.position_ok,
                                     np.linalg.norm(ac.velocity_ned)]]))
    r = np.array(rows)
    assert r[:, 12].max() > 9.0                                      # it did fly fast
    assert np.hypot(r[:, 0], r[:, 1]).max() < POS_ERR_H_M
    assert np.abs(r[:, 2]).max() < POS_ERR_V_M
    assert np.linalg.norm(r[:, 3:6], axis=1).max() < VEL_ERR_M_S
    assert np.abs(r[:, 6:8]).max() < TILT_ERR_DEG
    assert np.abs(r[:, 8]).max() < YAW_ERR_DEG
    assert r[:, 11].all()                                            # position_ok all along
    assert r[:, 9].max() < 0.5           # GPS consistent with the filter: test ratios well inside
    assert r[:, 10].max() < 0.7          # normalised innovation (1 = at the 5-sigma gate)
    # and it arrived where it was sent: the truth within the error budget of the target
    assert np.linalg.norm(sim.truth_relative_to_autopilot()[0:2] - target[0:2]) < POS_ERR_H_M


def test_health_flags_follow_gps_loss_and_recovery():
    """EKF3's timeline: with the GPS gone the filter dead-reckons; the absolute position
    flag (position_ok) stays POS_RETRY_NO_VEL_S (7 s, no GPS velocity either) after the
    last fused fix and then drops, the attitude stays good; GPS back, the position is
    reset to it and position modes work again."""
    sim = airborne("quad-x", alt_m=10.0, seed=36)
    ap = sim.autopilot
    sim.pilot.throttle = 0.5
    assert ap.set_mode(Mode.ALT_HOLD).ok          # no GPS failsafe action in a pilot mode
    assert ap.position_ok and ap.st[S_GPS_OK] == 1.0
    sim.aircraft.sensors.gps.enabled = False
    t_off = sim.time_s
    assert sim.run_until(lambda s: not s.autopilot.position_ok, 12.0)
    lag = sim.aircraft.sensors.gps.spec.lag_s
    # the last good fix was measured at the switch-off, arrives one lag later and is
    # fused on the filter's delayed horizon; the flag drops POS_RETRY_NO_VEL_S after it
    assert t_off + POS_RETRY_NO_VEL_S - 0.2 <= sim.time_s <= t_off + lag + POS_RETRY_NO_VEL_S + 0.5
    assert ap.st[S_GPS_OK] == 0.0 and ap.attitude_ok          # attitude needs no GPS
    assert not ap.set_mode(Mode.LOITER).ok                    # position modes refused
    sim.aircraft.sensors.gps.enabled = True
    assert sim.run_until(lambda s: s.autopilot.position_ok, 2.0)
    assert ap.set_mode(Mode.LOITER).ok


def test_truth_mode_estimate_is_the_simulators_state():
    """AHRS_EKF_TYPE = 10 (ArduPilot's SITL truth): the estimate is the true attitude,
    position (in the EKF origin's frame) and velocity at every tick, the health flags are
    good, and with no sensor error in the loop a windless hover holds to 1 mm."""
    sim = Simulation(vehicle="quad-x", seed=35, params={"AHRS_EKF_TYPE": 10})
    ap = sim.autopilot
    assert sim.wait_ready(60.0)
    assert ap.attitude_ok and ap.position_ok
    assert ap.set_mode(Mode.GUIDED).ok and ap.arm().ok and ap.takeoff(10.0).ok
    worst = 0.0
    for k in range(int(15.0 / (sim.ap_period_us * 1e-6))):   # takeoff (ground ramp, climb) and settling
        sim.tick()
        ac = sim.aircraft
        dq = min(np.abs(ap.quaternion - ac.quaternion).max(), np.abs(ap.quaternion + ac.quaternion).max())
        worst = max(worst, dq, np.abs(ap.position_ned - sim.truth_relative_to_autopilot()).max(),
                    np.abs(ap.velocity_ned - ac.velocity_ned).max())
    assert worst == 0.0
    assert ap.mode_obj.takeoff_complete
    p0 = sim.aircraft.position_ned
    _, pos, _ = record(sim, 10.0, every=4)
    assert np.linalg.norm(pos - p0, axis=1).max() < 1e-3
