"""The 2 kg foam trainer hand-launches in AUTO's NAV_TAKEOFF (TAKEOFF behaviour: the
throttle shut until launch detection by forward acceleration, TKOFF_THR_MINACC 15 m/s^2,
then TKOFF_THR_DELAY 0.1 s) and flies missions/trainer_field.waypoints: four waypoints, a
loiter turn, DO_LAND_START, an approach and a belly landing on the field."""
import pytest

from sitl.fly import Exit, fly
from sitl.missionfile import load_plan
from sitl.simulation import SimConfig
from vehicles.fixedwing.params import X_ENG
from vehicles.wind import WindSpec

from tests.paths import MISSIONS

MISSION = MISSIONS / "trainer_field.waypoints"


@pytest.mark.parametrize("seed,wind", [(0, WindSpec()), (1, WindSpec(4.0, 45.0))], ids=["calm", "wind-4"])
def test_trainer_hand_launches_and_flies_the_field_mission(seed, wind):
    engine = []                          # (time, engine level) while armed

    def hook(sim):
        sim.observe(lambda s: engine.append((s.time_s, float(s.aircraft.x[X_ENG]), s.autopilot.armed)), 20000)

    report = fly(load_plan(MISSION).mission, SimConfig(vehicle="trainer", seed=seed, wind=wind), sim_hook=hook)
    assert report.exit == Exit.COMPLETED, report.notes
    assert report.disarmed
    assert all(i.reached or (i.reached is None and i.passes) for i in report.items), report.to_dict()["items"]
    launch_t = float(next(n for n in report.notes if n.startswith("hand launch")).split()[-2])
    triggered = [e for e in report.events if "Triggered AUTO" in e]
    assert len(triggered) == 1, triggered
    t_trig = float(triggered[0].split()[0])
    assert launch_t <= t_trig <= launch_t + 0.5          # the throw's acceleration, not the arming
    # armed on the hand, the motor does not run before the throw is detected
    before = [lvl for t, lvl, armed in engine if armed and t < t_trig]
    assert before and max(before) < 0.01
    after = [lvl for t, lvl, armed in engine if t_trig < t < t_trig + 3.0]
    assert max(after) > 0.8                              # then climbs out on the throttle
    assert report.max_tilt_deg < 60.0
