"""The navigation filter (autopilot.ekf) on its own terms: its covariance algebra, the
start-up sequence and texts ArduPilot's EKF3 has, a GPS glitch and a GPS loss ridden out
in LOITER, a long static wait on the ground, bad sensor input, and determinism."""
import math

import numpy as np
import pytest

from autopilot import Mode
from autopilot.ekf.layout import (E_BA, E_BG, E_P, E_TH, E_V, FLAG_ATTITUDE, FLAG_CONST_POS_MODE,
                                  FLAG_POS_HORIZ_ABS, FLAG_UNINITIALIZED, N_E, new_workspace)
from autopilot.ekf.predict import (VAR_MAX_ABIAS, VAR_MAX_ATT, VAR_MAX_GBIAS, VAR_MAX_MAG,
                                   VAR_MAX_POS, VAR_MAX_VEL, VAR_MAX_WIND, predict_covariance_nb)
from autopilot.ekf.quat import dcm
from autopilot.io import EventKind
from sitl.simulation import Simulation
from tests.autopilot.helpers import airborne

START_TEXTS = ("EKF3 IMU0 initialised", "EKF3 IMU0 tilt alignment complete",
               "EKF3 IMU0 MAG0 initial yaw alignment complete", "EKF3 IMU0 origin set",
               "EKF3 IMU0 is using GPS")


def _skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def test_sparse_covariance_prediction_is_f_p_f_transpose():
    """The structured P <- F P F^T + Q equals the dense product with the error-state F."""
    rng = np.random.default_rng(3)
    w = new_workspace()
    e = w[0]
    a = rng.normal(size=(N_E, N_E))
    # a random covariance with every variance well inside its physical bound (the
    # bounds are applied after the product; that is tested on its own below)
    scale = np.sqrt(0.1 * np.array([VAR_MAX_ATT] * 3 + [VAR_MAX_VEL] * 3 + [VAR_MAX_POS] * 3
                                   + [VAR_MAX_GBIAS] * 3 + [VAR_MAX_ABIAS] * 3
                                   + [VAR_MAX_MAG] * 6 + [VAR_MAX_WIND] * 2))
    e["P"][:] = (a @ a.T / N_E) * np.outer(scale, scale)
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    e["q"][:] = q
    dt, da, dv = 0.0125, rng.normal(size=3) * 0.01, rng.normal(size=3) * 0.1
    r = np.array(dcm(*q)).reshape(3, 3)
    f = np.eye(N_E)
    f[E_TH:E_TH + 3, E_TH:E_TH + 3] -= _skew(da)
    f[E_TH:E_TH + 3, E_BG:E_BG + 3] = -dt * np.eye(3)
    m, nm = -r @ _skew(dv), -dt * r
    f[E_V:E_V + 3, E_TH:E_TH + 3] = m
    f[E_V:E_V + 3, E_BA:E_BA + 3] = nm
    f[E_P:E_P + 3, E_V:E_V + 3] = dt * np.eye(3)
    f[E_P:E_P + 3, E_TH:E_TH + 3] = 0.5 * dt * m
    f[E_P:E_P + 3, E_BA:E_BA + 3] = 0.5 * dt * nm
    q_var = np.abs(rng.normal(size=N_E)) * 1e-6
    expected = f @ e["P"] @ f.T + np.diag(q_var)
    e["inhibit"] = 0
    predict_covariance_nb(e, np.zeros(1), dt, tuple(da), tuple(dv), tuple(r.ravel()), q_var)
    assert np.all(np.diag(expected) < 0.9 * np.array(scale) ** 2 / 0.1)
    assert np.allclose(e["P"], expected, rtol=1e-12, atol=1e-15)
    assert np.allclose(e["P"], e["P"].T)


def test_covariance_prediction_keeps_variances_inside_their_bounds():
    """A variance pushed past its physical bound is clipped; one driven negative by
    rounding is zeroed with its row and column; the result stays symmetric."""
    w = new_workspace()
    e = w[0]
    e["P"][:] = np.eye(N_E) * 1e-4
    e["P"][E_BG, E_BG] = 10.0
    e["P"][E_V, E_V] = -1e-3           # far below what one step's products add back
    e["P"][E_V, E_P] = e["P"][E_P, E_V] = 1e-6
    e["q"][:] = (1.0, 0.0, 0.0, 0.0)
    e["inhibit"] = 0
    r = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    predict_covariance_nb(e, np.zeros(1), 0.0125, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), r,
                          np.zeros(N_E))
    assert e["P"][E_BG, E_BG] == pytest.approx(VAR_MAX_GBIAS)
    assert e["P"][E_V, E_V] == 0.0 and not np.any(e["P"][E_V, E_V + 1:])
    assert np.allclose(e["P"], e["P"].T)


def test_start_up_sequence_texts_and_flags_as_ekf3():
    sim = Simulation(vehicle="quad-x", seed=5)
    ap = sim.autopilot
    flags_seen = []
    for _ in range(int(40 / 0.02)):
        sim.run_for(0.02)
        flags_seen.append(ap.nav.flags)
        if ap.position_ok:
            break
    texts = [ev.text for ev in ap.pop_events() if ev.kind == EventKind.TEXT]
    order = [next(i for i, t in enumerate(texts) if t == s) for s in START_TEXTS]
    assert order == sorted(order), texts
    assert flags_seen[0] & FLAG_UNINITIALIZED                 # before the filter starts
    aligned = [f for f in flags_seen if f & FLAG_ATTITUDE and not f & FLAG_POS_HORIZ_ABS]
    assert aligned and all(f & FLAG_CONST_POS_MODE for f in aligned)   # waiting for GPS: constant position
    assert flags_seen[-1] & FLAG_POS_HORIZ_ABS and not flags_seen[-1] & FLAG_CONST_POS_MODE
    assert 10.0 < sim.time_s < 40.0           # EKF3's GPS checks take 10 s; the gyro bias learning more


def _loiter(seed=7, vehicle="quad-x"):
    sim = airborne(vehicle, alt_m=10.0, seed=seed, settle_s=4.0)
    ap = sim.autopilot
    assert ap.set_mode(Mode.LOITER).ok
    sim.run_for(3.0)
    ap.pop_events()
    return sim, ap


@pytest.mark.parametrize("glitch_m", [50.0, 100.0])
def test_gps_glitch_in_loiter_is_ridden_out_and_the_position_reset_with_a_text(glitch_m):
    """ArduPilot autotest's GPSGlitchLoiter2 case (a glitch held for 20 s): the filter
    rejects the jump and dead-reckons on the GPS velocity, resets its position to the GPS
    after the timeout with a STATUSTEXT -- the controller moves its hold point with the
    reset -- and back again when the glitch ends; the vehicle stays within 20 m of where
    it was all along, the test ratio reports the glitch and falls after it."""
    sim, ap = _loiter()
    start = sim.aircraft.position_ned.copy()
    gps = sim.aircraft.sensors.gps
    worst, ratios = 0.0, []
    gps.glitch_ned_m = np.array([glitch_m * 0.8, glitch_m * 0.6, 0.0])
    for k in range(int(20.0 / 0.02)):
        sim.run_for(0.02)
        worst = max(worst, float(np.hypot(*(sim.aircraft.position_ned - start)[0:2])))
        ratios.append(ap.nav.variances()[1])
    gps.glitch_ned_m = np.zeros(3)
    # back: rejected again until the 10 s timeout resets it, then 10 s with every test
    # ratio under 0.7 before the GPS is trusted again ("Glitch cleared")
    for k in range(int(30.0 / 0.02)):
        sim.run_for(0.02)
        worst = max(worst, float(np.hypot(*(sim.aircraft.position_ned - start)[0:2])))
        ratios.append(ap.nav.variances()[1])
    texts = [ev.text for ev in ap.pop_events() if ev.kind == EventKind.TEXT]
    assert worst < 20.0
    assert texts.count("EKF3 IMU0 position reset to GPS") >= 2, texts
    assert "GPS Glitch or Compass error" in texts and "Glitch cleared" in texts
    assert max(ratios) > 1.0 and ratios[-1] < 0.5          # reported, and healthy again
    assert ap.mode == Mode.LOITER


def test_autotest_short_glitch_sequence_in_loiter_stays_within_20_m():
    """GPSGlitchLoiter: seven jumps of 34-114 m, one every 1/2.2 s, then none."""
    lat = [0.0002996, 0.0006958, 0.0009431, 0.0009991, 0.0009444, 0.0007716, 0.0006221]
    lon = [0.0000717, 0.0000912, 0.0002761, 0.0002626, 0.0002807, 0.0002049, 0.0001304]
    for seed in (7, 8):
        sim, ap = _loiter(seed)
        start = sim.aircraft.position_ned.copy()
        for la, lo in zip(lat, lon):
            sim.aircraft.sensors.gps.glitch_ned_m = np.array(
                [la * 111319.49, lo * 111319.49 * math.cos(math.radians(sim.config.home.lat_deg)), 0.0])
            sim.run_for(1.0 / 2.2)
        sim.aircraft.sensors.gps.glitch_ned_m = np.zeros(3)
        worst = 0.0
        for _ in range(int(30.0 / 0.05)):
            sim.run_for(0.05)
            worst = max(worst, float(np.hypot(*(sim.aircraft.position_ned - start)[0:2])))
        assert worst < 20.0, (seed, worst)


def test_gps_loss_for_10_s_is_dead_reckoned_and_recovers_without_a_jump():
    sim, ap = _loiter(seed=9)
    start = sim.aircraft.position_ned.copy()
    sim.aircraft.sensors.gps.enabled = False
    targets = []
    for _ in range(int(10.0 / 0.02)):
        sim.run_for(0.02)
        targets.append(ap.st[ap_slot("S_POS_TGT"):ap_slot("S_POS_TGT") + 2].copy())
    drift = float(np.hypot(*(sim.aircraft.position_ned - start)[0:2]))
    sim.aircraft.sensors.gps.enabled = True
    for _ in range(int(10.0 / 0.02)):
        sim.run_for(0.02)
        targets.append(ap.st[ap_slot("S_POS_TGT"):ap_slot("S_POS_TGT") + 2].copy())
    jumps = np.linalg.norm(np.diff(np.array(targets), axis=0), axis=1)
    assert drift < 5.0
    assert jumps.max() < 5.0
    assert ap.position_ok


def ap_slot(name):
    from autopilot import layout
    return getattr(layout, name)


def test_ten_minutes_static_on_the_ground():
    """Aligned and waiting on the ground for 10 min: the position estimate moves less than
    0.5 m, the heading less than 1 deg, and its height follows the truth's (the baro's
    modelled thermal drift, 0.2 m over its 600 s correlation, is the floor)."""
    sim = Simulation(vehicle="quad-x", seed=11)
    assert sim.wait_ready(60.0)
    ap = sim.autopilot
    p0, yaw0 = ap.position_ned, ap.euler[2]
    h_err = []
    for _ in range(600):
        sim.run_for(1.0)
        h_err.append(ap.position_ned[2] - sim.truth_relative_to_autopilot()[2])
    h_err = np.array(h_err)
    assert np.hypot(*(ap.position_ned - p0)[0:2]) < 0.5
    assert abs(math.degrees((ap.euler[2] - yaw0 + math.pi) % (2 * math.pi) - math.pi)) < 1.0
    # the height datum is the baro at the filter's start; by alignment (~30 s later) the
    # baro's drift has moved by sigma * sqrt(2 (1 - exp(-t / tau))): within 3 sigma of that
    spec = sim.aircraft.sensors.baro.spec
    drift_m = spec.drift_pa / 12.0                           # ~12 Pa per metre near sea level
    at_align = drift_m * math.sqrt(2.0 * (1.0 - math.exp(-sim.time_s / spec.drift_tau_s)))
    assert abs(h_err[0]) < 3.0 * at_align + 0.02
    assert np.abs(h_err - h_err[0]).max() < 3.0 * drift_m * math.sqrt(2.0)


def _attitude_error_deg(sim) -> float:
    qt, qe = sim.aircraft.quaternion, sim.autopilot.quaternion
    return 2.0 * math.degrees(math.acos(min(1.0, abs(float(np.dot(qt, qe))))))


@pytest.mark.parametrize("seed", [12, 13])
def test_a_spinning_hexa_keeps_its_attitude_estimate(seed):
    """A hexa with a motor out cannot hold its heading and spins up to ~5 rad/s: the
    estimate stays within 1 deg of the truth (the output predictor's correction works in
    the earth frame, and each compass sample is turned by the rotation since it was
    measured -- without either the estimate walked 5-20 deg away and the vehicle fell)."""
    sim = airborne("hexa-x", alt_m=10.0, seed=seed, settle_s=3.0)
    sim.aircraft.set_motor_failure(1, 0.0)
    worst, rates = 0.0, []
    for _ in range(int(30.0 / 0.05)):
        sim.run_for(0.05)
        worst = max(worst, _attitude_error_deg(sim))
        rates.append(abs(sim.aircraft.x[12]))
    assert max(rates) > 3.0                        # it did spin
    assert worst < 1.0
    assert not sim.aircraft.crashed


class StaticFeed:
    """Sensor samples of a vehicle standing still, level, heading north, as the autopilot
    hands them to the filter (400 Hz IMU, 50 Hz baro and magnetometer, 10 Hz GPS)."""

    FIELD_T = np.array([0.2188, 0.0325, -0.3996]) * 1e-4

    def __init__(self, seed=0):
        from autopilot.ekf.filter import ekf_reset_nb
        from autopilot.layout import G, N_G, N_MS
        from autopilot.params import ParameterTable
        self.rng = np.random.default_rng(seed)
        self.w = new_workspace()
        ekf_reset_nb(self.w)
        self.g = np.zeros(N_G)
        ParameterTable().fill_gains(self.g, G)
        self.ms = np.zeros(N_MS)
        self.k = 0

    def sample(self, poison=None):
        from autopilot import layout as L
        from autopilot.ekf.filter import ekf_update_nb
        ms, rng = self.ms, self.rng
        ms[L.M_IMU:L.M_IMU + 3] = rng.normal(0, 1e-3, 3)
        ms[L.M_IMU + 3:L.M_IMU + 6] = (0, 0, -9.80665) + rng.normal(0, 0.02, 3)
        ms[L.M_DT] = 0.0025
        flags = 0
        if self.k % 8 == 0:
            ms[L.M_MAG:L.M_MAG + 3] = self.FIELD_T + rng.normal(0, 3e-7, 3)
            ms[L.M_DECL] = math.atan2(self.FIELD_T[1], self.FIELD_T[0])
            ms[L.M_BARO_ALT] = 584.0 + rng.normal(0, 0.1)
            flags |= L.NEW_MAG | L.NEW_BARO
        if self.k % 40 == 0 and self.w[0]["gps_origin"]:
            ms[L.M_GPS_POS:L.M_GPS_POS + 3] = rng.normal(0, 0.1, 3)
            ms[L.M_GPS_VEL:L.M_GPS_VEL + 3] = rng.normal(0, 0.04, 3)
            ms[L.M_GPS_LAG] = 0.1
            ms[L.M_GPS_HACC], ms[L.M_GPS_VACC], ms[L.M_GPS_SACC] = 0.3, 0.6, 0.1
            flags |= L.NEW_GPS
        ms[L.M_FLAGS] = flags
        if poison is not None:
            poison(ms, L)
        ekf_update_nb(self.w, self.g, ms)
        self.k += 1

    def run(self, seconds, poison=None):
        for _ in range(int(seconds / 0.0025)):
            self.sample(poison)


POISONS = {
    "imu_nan": lambda ms, L: ms.__setitem__(L.M_IMU + 1, math.nan),
    "imu_inf_dt": lambda ms, L: ms.__setitem__(L.M_DT, math.inf),
    "imu_spike": lambda ms, L: ms.__setitem__(L.M_IMU + 4, 1e6),
    "gps_nan": lambda ms, L: (ms.__setitem__(L.M_GPS_POS, math.nan),
                              ms.__setitem__(L.M_FLAGS, int(ms[L.M_FLAGS]) | L.NEW_GPS)),
    "gps_absurd": lambda ms, L: (ms.__setitem__(L.M_GPS_VEL, 1e9),
                                 ms.__setitem__(L.M_FLAGS, int(ms[L.M_FLAGS]) | L.NEW_GPS)),
    "baro_inf": lambda ms, L: (ms.__setitem__(L.M_BARO_ALT, -math.inf),
                               ms.__setitem__(L.M_FLAGS, int(ms[L.M_FLAGS]) | L.NEW_BARO)),
    "mag_nan": lambda ms, L: (ms.__setitem__(L.M_MAG + 2, math.nan),
                              ms.__setitem__(L.M_FLAGS, int(ms[L.M_FLAGS]) | L.NEW_MAG)),
    "mag_zero": lambda ms, L: (ms.__setitem__(slice(L.M_MAG, L.M_MAG + 3), 0.0),
                               ms.__setitem__(L.M_FLAGS, int(ms[L.M_FLAGS]) | L.NEW_MAG)),
}


@pytest.mark.parametrize("sensor", sorted(POISONS))
def test_bad_sensor_input_never_reaches_the_state(sensor):
    """NaN, infinite or absurd samples of any sensor, every third sample for a second: the
    filter drops each one and flags the fault (reported unhealthy while the IMU is bad);
    no state or variance ever becomes non-finite, and it is healthy again after."""
    feed = StaticFeed(seed=4)
    feed.run(25.0)
    feed.w[0]["gps_origin"] = feed.w[0]["gps_good"] = 1
    feed.run(20.0)
    e = feed.w[0]
    assert e["aiding"] == 0 and e["flags"] & FLAG_POS_HORIZ_ABS
    n = {"k": 0}
    faults = 0

    def poison(ms, L):
        n["k"] += 1
        if n["k"] % 3 == 0:
            POISONS[sensor](ms, L)

    for _ in range(400):
        feed.sample(poison)
        faults |= int(e["faults"])
        assert np.all(np.isfinite(e["q"])) and np.all(np.isfinite(e["vel"])) and np.all(np.isfinite(e["pos"]))
        assert np.all(np.isfinite(e["P"])) and np.all(np.isfinite(e["oq"]))
    assert faults != 0
    feed.run(5.0)
    assert e["flags"] & FLAG_POS_HORIZ_ABS and np.hypot(*e["pos"][0:2]) < 1.0


def test_same_seed_same_estimate():
    a = airborne("quad-x", alt_m=5.0, seed=21, settle_s=1.0)
    b = airborne("quad-x", alt_m=5.0, seed=21, settle_s=1.0)
    assert np.array_equal(a.autopilot.nav.w, b.autopilot.nav.w)
