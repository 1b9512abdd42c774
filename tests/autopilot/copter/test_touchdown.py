"""Powered landings in wind (the navigation-filter issue's touchdown item): GUIDED takeoff,
then LAND, in steady wind to 15 m/s with light turbulence, the vehicle leaning up to ~30
deg into it as it comes down.  The ground contact must rotate the airframe onto its feet
over time (felt by the IMU, so the estimate follows), with one touchdown -- no hop, no
tip-over -- then the land detector declares it landed and it disarms.  The gear on its
own (unpowered drops, tilted to 30 deg) is in tests/vehicles/test_ground.py."""
from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot import Mode
from sitl.simulation import SimConfig, Simulation
from vehicles import WindSpec
from vehicles.wind import turbulence_level


def _tilt_deg(roll: float, pitch: float) -> float:
    return math.degrees(math.acos(max(-1.0, min(1.0, math.cos(roll) * math.cos(pitch)))))


def land_in_wind(vehicle: str, wind_m_s: float, seed: int) -> dict:
    direction = float(np.random.default_rng([seed, 3]).uniform(0.0, 360.0))
    sim = Simulation(SimConfig(vehicle=vehicle, seed=seed, wind=WindSpec(
        wind_m_s, direction, turbulence_w20_m_s=turbulence_level("light"))))
    assert sim.wait_ready(60.0)
    ap, ac = sim.autopilot, sim.aircraft
    assert ap.set_mode(Mode.GUIDED).ok and ap.arm().ok and ap.takeoff(6.0).ok
    sim.run_for(12.0)
    height = -float(ac.position_ned[2])
    assert ap.set_mode(Mode.LAND).ok
    before = ac.touchdowns
    t_down = t_landed = None
    lean_on_ground = lean_aloft = 0.0
    t0 = sim.time_s
    while ap.armed and sim.time_s - t0 < 40.0:
        sim.run_for(0.02)
        tilt = _tilt_deg(*ac.euler[:2])
        if t_down is None and ac.touchdowns > before:
            t_down = sim.time_s
        if t_down is None:
            lean_aloft = max(lean_aloft, tilt)
        else:
            lean_on_ground = max(lean_on_ground, tilt)
        if t_landed is None and ap.landed:
            t_landed = sim.time_s
    est, true = np.array(ap.euler[:2]), np.array(ac.euler[:2])
    return dict(height=height, disarmed=not ap.armed, crashed=ac.crashed, touchdowns=ac.touchdowns - before,
                t_down=t_down, t_landed=t_landed, lean_aloft=lean_aloft, lean_on_ground=lean_on_ground,
                impact=ac.last_impact_speed_m_s, tilt_end=_tilt_deg(*ac.euler[:2]),
                att_err_end=math.degrees(float(np.abs(est - true).max())))


@pytest.mark.parametrize("vehicle,wind_m_s,seed", [("quad-x", 0.0, 1), ("hexa-x", 10.0, 2),
                                                   ("quad-x", 15.0, 3), ("y6", 15.0, 2),
                                                   ("y6", 15.0, 4)])
def test_landing_in_wind_touches_down_once_rights_itself_and_disarms(vehicle, wind_m_s, seed):
    r = land_in_wind(vehicle, wind_m_s, seed)
    assert r["height"] > 4.0, r                           # it took off (a Y6 used not to in 15 m/s)
    if wind_m_s >= 15.0:
        assert r["lean_aloft"] > 20.0, r                  # it came down leaning into the wind
    assert r["disarmed"] and not r["crashed"], r
    assert r["touchdowns"] == 1, r                        # no hop
    assert r["impact"] < 1.5, r
    assert r["lean_on_ground"] < 35.0, r                  # no tip-over
    assert r["tilt_end"] < 2.0, r                         # on its feet
    assert r["t_landed"] is not None and 0.0 <= r["t_landed"] - r["t_down"] < 4.0, r
    assert r["att_err_end"] < 1.0, r                      # the estimate saw the rotation
