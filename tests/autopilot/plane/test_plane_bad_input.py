"""Bad input to the plane autopilot gets a clear error and keeps the previous state, and
flight trouble gets a clear STATUSTEXT (issue 12's acceptance): AUTO on the ground with
no NAV_TAKEOFF first, a NAV_LAND without a location, a parameter out of range; a
waypoint flown past (ArduPlane's 'Passed waypoint #N dist Xm'), a runway too short for
the approach (the landing refused, a loiter instead), and a stall warning -- none of
them stops the loop.  (DO_CHANGE_SPEED outside AIRSPEED_MIN..MAX: test_plane_flight.)"""
import dataclasses
import math

import numpy as np
import pytest

from autopilot.mission import NAV_LAND, NAV_TAKEOFF, NAV_WAYPOINT
from autopilot.plane.modes import Mode
from sitl.fly import Exit, fly
from sitl.missionfile import load_plan
from sitl.simulation import SimConfig, Simulation

from tests.autopilot.plane.test_plane_flight import _airborne
from tests.paths import MISSIONS

MISSION = MISSIONS / "plane_circuit.waypoints"


def _renumbered(items):
    return [dataclasses.replace(it, seq=i) for i, it in enumerate(items)]


def _ready_sim():
    sim = Simulation(SimConfig(vehicle="aerosonde", seed=0))
    assert sim.wait_ready(60.0)
    return sim


def _refused_auto(sim, items, words):
    ap = sim.autopilot
    ap.mission.replace(items)
    ap.pop_events()
    result = ap.set_mode(Mode.AUTO)
    assert not result.ok and words in result.reason, result
    assert ap.mode == Mode.MANUAL
    said = [e.text for e in ap.pop_events()]
    assert any(t.startswith("Mode change to AUTO failed") and words in t for t in said), said
    sim.run_for(1.0)                                   # the loop goes on
    assert ap.mode == Mode.MANUAL and not ap.armed


def test_auto_on_the_ground_needs_a_takeoff_item_first():
    sim = _ready_sim()
    items = load_plan(MISSION).mission
    no_takeoff = _renumbered([it for it in items if it.command != NAV_TAKEOFF])
    _refused_auto(sim, no_takeoff, "is not NAV_TAKEOFF")
    assert sim.autopilot.set_mode(Mode.AUTO).ok is False
    sim.autopilot.mission.replace(items)               # with it: accepted
    assert sim.autopilot.set_mode(Mode.AUTO).ok


def test_auto_refuses_a_landing_item_without_a_location():
    sim = _ready_sim()
    items = load_plan(MISSION).mission
    land = next(it for it in items if it.command == NAV_LAND)
    bad = [dataclasses.replace(it, x=0.0, y=0.0) if it is land else it for it in items]
    _refused_auto(sim, bad, f"NAV_LAND #{land.seq} has no location")


def test_a_parameter_out_of_range_is_refused_and_kept():
    sim = _ready_sim()
    params = sim.autopilot.params
    before = params["AIRSPEED_MIN"]
    with pytest.raises(ValueError, match="AIRSPEED_MIN"):
        params.set("AIRSPEED_MIN", 1000.0)
    assert params["AIRSPEED_MIN"] == before


def test_a_passed_waypoint_and_a_too_short_runway_say_so_and_the_aircraft_loiters():
    """Waypoint #3 100 m past a right-angle turn, with a 1 m acceptance radius, is flown past; the approach start moved to
    120 m before the land point at 35 m makes a 16 deg slope (> LAND_SLOPE_MAX 12): the
    landing is refused and the aircraft loiters at the approach start, flying, until the
    flight's time is up."""
    items = load_plan(MISSION).mission
    land = next(it for it in items if it.command == NAV_LAND)
    approach = items[land.seq - 1]
    assert approach.command == NAV_WAYPOINT
    north_m = 120.0 / 111_320.0
    changed = []
    for it in items:
        if it.seq == 3:          # 100 m east of #2, a right-angle turn, 1 m acceptance
            it = dataclasses.replace(it, x=items[2].x, y=items[2].y + 100.0 / 90_780.0, param2=1.0)
        elif it is approach:
            it = dataclasses.replace(it, x=land.x - north_m, y=land.y)
        changed.append(it)
    seen = {}

    def hook(sim):
        sim.observe(lambda s: seen.update(t=s.time_s, h=s.autopilot.altitude_above_home_m,
                                          ne=s.aircraft.position_ned[:2].copy()), 400_000)

    report = fly(changed, SimConfig(vehicle="aerosonde", seed=0), timeout_s=300.0, sim_hook=hook)
    texts = [e.split(": ", 1)[1] for e in report.events]
    passed = [t for t in texts if t.startswith("Passed waypoint #3 dist ")]
    assert len(passed) == 1 and passed[0].endswith("m"), texts
    assert any(t.startswith("Reached waypoint #4 dist ") for t in texts), texts
    assert any(t.startswith("Landing slope 1") and "too steep (runway too short for LAND_SLOPE_MAX 12)" in t
               for t in texts), texts
    assert "Landing #9 refused: loitering at 35m" in texts
    assert report.exit == Exit.TIMEOUT and not report.disarmed
    assert not any("Touchdown" in t or "Flare" in t for t in texts)
    assert seen["h"] == pytest.approx(35.0, abs=6.0)          # loitering at the approach height
    start = np.array(report.items[approach.seq - 1].target_ned[:2])
    assert np.linalg.norm(seen["ne"] - start) < 2.0 * 80.0 + 20.0


def test_a_stall_gives_a_warning_and_the_loop_goes_on():
    """FBWA, throttle shut, stick fully back: the airspeed decays below AIRSPEED_MIN; one
    'Stall warning' STATUSTEXT, the simulation keeps stepping with a finite state."""
    sim = _airborne()
    ap = sim.autopilot
    sim.run_for(10.0)
    assert ap.set_mode(Mode.FBWA).ok
    ap.pop_events()
    sim.pilot.pitch, sim.pilot.throttle = 1.0, 0.0      # stick fully back (nose up)
    sim.run_for(10.0)
    warned = [e.text for e in ap.pop_events() if e.text.startswith("Stall warning")]
    assert len(warned) == 1, warned
    assert "AIRSPEED_MIN 18" in warned[0]
    assert np.all(np.isfinite(sim.aircraft.x))
    assert math.isfinite(ap.airspeed_m_s)
