"""Sensors read the truth with their error models; same seed -> bit-identical runs."""
import math

import numpy as np
import pytest

from tools.analysis.multirotor.trim import trim_hover
from vehicles import DEFAULT_HOME, Aircraft, WindSpec
from vehicles.geodesy import geodetic_to_ned
from vehicles.sensors.mag import dipole_field_ned_t

from tests.conftest import model_of


def test_imu_at_rest_reads_minus_g_and_noise_density():
    model = model_of("quad-x")
    ac = Aircraft(model, seed=3)
    dt = 1.0 / 400.0
    samples = np.array([ac.sensors.imu.sample(ac.x, ac.aux, dt).copy() for _ in range(8000)])
    spec = ac.sensors.imu.spec
    assert samples[:, 5].mean() == pytest.approx(-9.80665, abs=0.1)
    assert np.abs(samples[:, 0:3].mean(axis=0)).max() < 5 * spec.gyro_bias_rad_s
    gyro_std = samples[:, 0].std()
    assert gyro_std == pytest.approx(spec.gyro_noise_rad_s_rthz / math.sqrt(dt), rel=0.1)


def test_baro_mag_gps_read_the_truth():
    model = model_of("quad-x")
    ac = Aircraft(model, seed=5, state=model.initial_state(position_ned_m=(10.0, -20.0, -30.0),
                                                           euler_rad=(0, 0, math.radians(90))))
    s = ac.sensors
    alts = [s.baro.sample(0.0, ac.altitude_amsl_m, 0.02).altitude_m for _ in range(200)]
    assert np.mean(alts) == pytest.approx(DEFAULT_HOME.alt_m + 30.0, abs=1.5)
    field_b = s.mag.sample(ac.dcm)
    heading = math.degrees(math.atan2(-field_b[1], field_b[0]) + s.mag.declination_rad)
    assert heading % 360 == pytest.approx(90.0, abs=2.0)
    # GPS: measured now, delivered after the lag, close to the truth
    s.gps.measure(0.0, ac.position_ned, ac.velocity_ned)
    assert s.gps.poll(0.05) == []
    fixes = s.gps.poll(0.1)
    assert len(fixes) == 1 and fixes[0].fix_type == 3
    ned = geodetic_to_ned(DEFAULT_HOME, fixes[0].position)
    assert np.allclose(ned, [10.0, -20.0, -30.0], atol=3.0)


def test_dipole_field_at_default_home():
    b = dipole_field_ned_t(DEFAULT_HOME)
    assert 30e-6 < np.linalg.norm(b) < 70e-6
    assert b[2] < 0.0       # southern hemisphere: the field points up
    assert 0.0 < math.degrees(math.atan2(b[1], b[0])) < 20.0


def run(seed):
    model = model_of("quad-x")
    trim = trim_hover(model)
    x0 = trim.x.copy()
    x0[2] = -30.0
    ac = Aircraft(model, state=x0, seed=seed,
                  wind=WindSpec(6.0, 45.0, turbulence_w20_m_s=15.0))
    ac.set_commands(trim.u)
    log = []
    for k in range(400):
        ac.step(2)
        imu = ac.sensors.imu.sample(ac.x, ac.aux, 0.002).copy()
        log.append(np.concatenate([ac.x, imu, ac.wind_ned]))
        if k % 50 == 0:
            ac.sensors.gps.measure(ac.time_s, ac.position_ned, ac.velocity_ned)
    fixes = ac.sensors.gps.poll(ac.time_s)
    return np.array(log), [(f.position.lat_deg, f.position.lon_deg) for f in fixes]


def test_same_seed_bit_identical_with_turbulence_and_noise():
    a, fa = run(11)
    b, fb = run(11)
    c, _ = run(12)
    assert np.array_equal(a, b) and fa == fb
    assert not np.array_equal(a, c)
