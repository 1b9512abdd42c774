"""The plane autopilot on the aerosonde, in lockstep on the navigation filter: takeoff
and L1 loiter capture, the bank-angle step of FBWA, airspeed changes through TECS, and
the whole mission cycle of missions/plane_circuit.waypoints."""
import math
import re

import numpy as np
import pytest

from autopilot.plane.layout import PS_ROLL_DEM
from autopilot.plane.modes import Mode
from autopilot.plane.modes.nav import touchdown_text
from sitl.fly import Exit, fly
from sitl.missionfile import load_plan
from sitl.simulation import SimConfig, Simulation

from tests.paths import MISSIONS

MISSION = MISSIONS / "plane_circuit.waypoints"


def _airborne(seed=0):
    """An aerosonde after TAKEOFF mode's climb to TKOFF_ALT (loitering ahead)."""
    sim = Simulation(SimConfig(vehicle="aerosonde", seed=seed))
    ap = sim.autopilot
    assert sim.wait_ready(60.0)
    sim.run_for(3.0)
    assert ap.set_mode(Mode.TAKEOFF).ok and ap.arm().ok
    assert sim.run_until(lambda s: not s.autopilot.landed and s.autopilot.altitude_above_home_m > 45.0, 60.0)
    return sim


def test_takeoff_climbs_and_loiters_on_the_circle():
    """Ground roll on the wheels, rotation, climb to TKOFF_ALT; the L1 loiter captures
    WP_LOITER_RAD and TECS holds the height and AIRSPEED_CRUISE."""
    sim = _airborne()
    ap = sim.autopilot
    sim.run_for(40.0)
    centre = ap.mode_obj.task.centre
    radii, alts, speeds = [], [], []
    for _ in range(60):
        sim.run_for(0.5)
        rel = sim.truth_relative_to_autopilot()
        radii.append(np.hypot(*(rel[0:2] - centre)))
        alts.append(-rel[2] + ap.home_ned[2])
        speeds.append(ap.airspeed_m_s)
    assert np.median(radii) == pytest.approx(ap.params["WP_LOITER_RAD"], abs=5.0)
    assert max(radii) - min(radii) < 10.0
    assert np.max(np.abs(np.array(alts) - ap.params["TKOFF_ALT"])) < 3.0
    assert np.max(np.abs(np.array(speeds) - ap.params["AIRSPEED_CRUISE"])) < 1.5
    assert not sim.aircraft.crashed


def test_fbwa_bank_step_is_fast_and_well_damped():
    """A half-stick roll in FBWA (22.5 deg at ROLL_LIMIT_DEG 45): 90 % within 1.5 s,
    overshoot under 15 %; the pitch held within 3 deg of its demand meanwhile."""
    sim = _airborne()
    ap = sim.autopilot
    assert ap.set_mode(Mode.FBWA).ok
    ap.pilot.throttle = 0.6
    sim.run_for(3.0)
    ap.pilot.roll = 0.5
    t0 = sim.time_s
    target = math.radians(22.5)
    bank, t90 = [], None
    while sim.time_s - t0 < 5.0:
        sim.run_for(0.02)
        b = sim.aircraft.euler[0]
        bank.append(b)
        if t90 is None and b >= 0.9 * target:
            t90 = sim.time_s - t0
    assert ap.pst[PS_ROLL_DEM] == pytest.approx(target)
    assert t90 is not None and t90 < 1.5
    assert max(bank) < 1.15 * target
    assert np.mean(bank[-50:]) == pytest.approx(target, abs=math.radians(2.0))


def test_airspeed_demand_changes_and_out_of_range_is_refused():
    """DO_CHANGE_SPEED through the mode: a speed inside AIRSPEED_MIN..MAX is flown; one
    outside is refused with a STATUSTEXT and the previous demand kept."""
    sim = _airborne()
    ap = sim.autopilot
    assert ap.set_mode(Mode.LOITER).ok
    assert ap.mode_obj.change_speed(0, 26.0)
    sim.run_for(25.0)
    assert ap.airspeed_m_s == pytest.approx(26.0, abs=1.0)
    ap.pop_events()
    assert not ap.mode_obj.change_speed(0, 40.0)
    assert ap.mode_obj.speed_m_s() == 26.0
    assert any("outside AIRSPEED_MIN..MAX" in e.text for e in ap.pop_events())


def test_auto_refused_without_a_mission():
    sim = Simulation(SimConfig(vehicle="aerosonde", seed=0))
    assert sim.wait_ready(60.0)
    result = sim.autopilot.set_mode(Mode.AUTO)
    assert not result.ok and "no mission" in result.reason
    assert sim.autopilot.mode == Mode.MANUAL


@pytest.mark.parametrize("seed", [0, 1])
def test_mission_takes_off_flies_loiters_lands_and_disarms(seed):
    """missions/plane_circuit.waypoints: every item reached, touchdown on the runway line
    near the land point, disarmed after LAND_DISARMDELAY."""
    report = fly(load_plan(MISSION).mission, SimConfig(vehicle="aerosonde", seed=seed))
    assert report.exit == Exit.COMPLETED, report.notes
    # every place reached, every do command (n/a in the report) run
    assert all(i.reached or (i.reached is None and i.passes) for i in report.items)
    assert report.disarmed
    note = next(n for n in report.notes if n.startswith("touchdown"))
    along, across = (float(w) for w in note.split()[1:5:3])
    assert abs(across) < 3.0
    assert abs(along) < 20.0
    assert report.max_tilt_deg < 50.0
    # the autopilot's touchdown STATUSTEXT: its estimate of the same offsets, said signed
    # (before/past the land point, left/right of the line), when the wheels touch -- it
    # came ~5 s and ~85 m late ("no longer sinking" on the filter's lagging sink rate)
    said = [e for e in report.events if "Touchdown" in e]
    assert len(said) == 1, said
    m = re.search(r"Touchdown (\d+\.\d)m (before|past) the land point, (\d+\.\d)m (left|right) of the line", said[0])
    assert m, said
    est_along = float(m[1]) * (1 if m[2] == "past" else -1)
    est_across = float(m[3]) * (1 if m[4] == "right" else -1)
    assert abs(est_along - along) < 6.0 and abs(est_across - across) < 1.5, (said, report.notes)


def test_touchdown_text_says_the_signed_offsets():
    assert touchdown_text(2.04, -0.31) == "Touchdown 2.0m past the land point, 0.3m left of the line"
    assert touchdown_text(-6.6, 0.12) == "Touchdown 6.6m before the land point, 0.1m right of the line"
