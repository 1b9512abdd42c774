"""The fused tick kernel (sitl.fastpath) against the step-by-step path: bit-identical."""
import numpy as np
import pytest

from autopilot import Mode
from sitl.missionfile import load_mission
from sitl.simulation import SimConfig, Simulation
from tests.paths import SQUARE
from vehicles import WindSpec


def _fly(fast_path: bool, vehicle: str, wind: WindSpec, seconds: float) -> Simulation:
    sim = Simulation(SimConfig(vehicle=vehicle, seed=7, wind=wind, fast_path=fast_path))
    ap = sim.autopilot
    ap.mission.replace(load_mission(SQUARE))
    assert sim.wait_ready(60.0)
    ap.set_mode(Mode.GUIDED)
    assert ap.arm().ok
    assert ap.set_mode(Mode.AUTO).ok
    sim.run_for(seconds)
    return sim


@pytest.mark.parametrize("vehicle,wind", [
    ("quad-x", WindSpec()),
    ("hexa-x", WindSpec(5.0, 45.0, turbulence_w20_m_s=7.5)),
])
def test_fused_tick_is_bit_identical_to_step_by_step(vehicle, wind):
    a = _fly(True, vehicle, wind, 25.0)
    b = _fly(False, vehicle, wind, 25.0)
    assert a._fused and not b._fused
    assert a.time_us == b.time_us and a.aircraft.time_us == b.aircraft.time_us
    assert np.array_equal(a.aircraft.x, b.aircraft.x)
    assert np.array_equal(a.aircraft.aux, b.aircraft.aux)
    assert np.array_equal(a.autopilot.st, b.autopilot.st)
    assert np.array_equal(a.autopilot.sp, b.autopilot.sp)
    assert a.autopilot.runner.nav_seq == b.autopilot.runner.nav_seq > 1
    # and it really flew (not two identical sims sitting on the ground)
    assert -a.aircraft.x[2] > 5.0
