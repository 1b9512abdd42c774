"""Closed-loop flight on the nonlinear simulation with the estimator in the loop."""
import math

import numpy as np
import pytest

from autopilot import Mode
from vehicles import WindSpec
from vehicles.wind import turbulence_level

from tests.autopilot.helpers import airborne, record, step_metrics

FLOWN = ("quad-x", "hexa-x", "y6", "mini-quad")


@pytest.mark.parametrize("name", FLOWN)
def test_roll_step_10_deg(name):
    """ALT_HOLD, pilot rolls to 10 deg: settles within 5 % in < 1 s, overshoot < 15 %."""
    sim = airborne(name, seed=3)
    ap = sim.autopilot
    assert ap.set_mode(Mode.ALT_HOLD).ok
    sim.pilot.throttle = 0.5
    sim.run_for(2.0)
    roll0 = sim.aircraft.euler[0]
    sim.pilot.roll = 10.0 / (ap.params["ANGLE_MAX"] / 100.0)
    t0 = sim.time_s
    t, _, eul = record(sim, 2.0)
    m = step_metrics(t, eul[:, 0], t0, roll0, math.radians(10.0))
    assert m["overshoot"] < 0.15, m
    assert m["settling_s"] < 1.0, m


@pytest.mark.parametrize("name", FLOWN)
def test_altitude_step_5_m(name):
    """GUIDED position target 5 m up: overshoot < 10 %, steady error < 0.1 m."""
    sim = airborne(name, seed=4)
    ap = sim.autopilot
    z0 = sim.aircraft.position_ned[2]
    target = ap.position_ned
    target[2] -= 5.0
    ap.mode_obj.set_position_target(target)
    t0 = sim.time_s
    t, pos, _ = record(sim, 15.0)
    m = step_metrics(t, -pos[:, 2], t0, -z0, -z0 + 5.0)
    assert m["overshoot"] < 0.10, m
    assert m["final_error"] < 0.1, m


def _hover_wander(name: str, seed: int) -> float:
    """Largest distance of the true position from where a 20 s GUIDED hover started, m
    (the attitude staying within 5 deg of level all along)."""
    sim = airborne(name, seed=seed)
    p0 = sim.aircraft.position_ned
    _, pos, eul = record(sim, 20.0, every=4)
    assert np.max(np.abs(eul[:, :2])) < math.radians(5.0)
    return float(np.max(np.linalg.norm(pos - p0, axis=1)))


@pytest.mark.heavy
def test_hover_holds_position_over_seeds():
    """No wind: the true position stays near where the hover started (20 s), as a
    distribution over seeds.

    What moves the vehicle is the estimate's low-frequency error, i.e. the sensors: the
    GPS position wander (0.15 m, 120 s Gauss-Markov: ~0.08 m per axis in 20 s), the
    Doppler-velocity noise the filter integrates and the barometer's drift (the
    controller holds the estimate to a few cm).  With ArduPilot's EKF3 and its default
    noise parameters, over seeds 0-59 of quad-x the 20 s wander has mean 0.154 m, 49 of
    60 within 0.2 m, the largest 0.27 m (``python -m tools.flights.hover_hold --seeds 60``;
    the filter it replaced, tuned to these sensors, gave 0.140 m, 56 of 60, 0.25 m).
    Seeds 0-11 here (bounds from that distribution, not from these seeds): mean under
    0.18 m, at most four beyond 0.2 m, none beyond 0.3 m."""
    wander = np.array([_hover_wander("quad-x", seed) for seed in range(12)])
    assert wander.mean() < 0.18, wander
    assert np.sum(wander > 0.2) <= 4, wander
    assert wander.max() < 0.3, wander


@pytest.mark.parametrize("name", FLOWN[1:])
def test_hover_holds_position(name):
    """The other frames, one seed: within 0.2 m of where the hover started (20 s)."""
    assert _hover_wander(name, 5) < 0.2


@pytest.mark.parametrize("name", FLOWN)
def test_loiter_in_wind_and_turbulence(name):
    """LOITER in 8 m/s wind with moderate MIL-F-8785C turbulence: within 1.5 m
    horizontally and 0.5 m vertically of the loiter point (true position)."""
    wind = WindSpec(8.0, 45.0, turbulence_w20_m_s=turbulence_level("moderate"))
    sim = airborne(name, seed=6, wind=wind)
    ap = sim.autopilot
    sim.pilot.throttle = 0.5
    assert ap.set_mode(Mode.LOITER).ok
    sim.run_for(8.0)
    p0 = sim.aircraft.position_ned
    _, pos, _ = record(sim, 30.0, every=4)
    assert np.max(np.hypot(pos[:, 0] - p0[0], pos[:, 1] - p0[1])) < 1.5
    assert np.max(np.abs(pos[:, 2] - p0[2])) < 0.5
    assert not sim.aircraft.crashed
