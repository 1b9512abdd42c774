"""Mission validation and execution (AP_Mission semantics), and `skyloop fly`."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from autopilot import Mode
from autopilot.location import Location
from autopilot.mission import Mission, MissionItem, home_from_item
from autopilot.copter.navigation import CORNER_ACCEL
from sitl.fly import Exit, fly
from sitl.missionfile import load_mission, save_mission
from sitl.simulation import SimConfig, Simulation
from skyloop.errors import MissionError
from vehicles import GeoPoint, WindSpec
from vehicles.geodesy import geodetic_to_ned
from tests.paths import MISSIONS, SQUARE

HOME = MissionItem(0, 16, 0, x=-35.363261, y=149.165230, z=584.0)


def test_validation_refuses_bad_items_and_keeps_old_mission():
    m = Mission()
    good = load_mission(SQUARE)
    m.replace(good)
    bad = [HOME, MissionItem(1, 22, z=10), MissionItem(2, 31337, z=10)]
    with pytest.raises(MissionError, match="item 2.*unsupported command 31337"):
        m.replace(bad)
    assert m.items == good
    cases = [
        ([HOME, MissionItem(1, 16, x=95.0, y=0.1, z=10)], "latitude out of range"),
        ([HOME, MissionItem(1, 22, z=-5)], "takeoff altitude"),
        ([HOME, MissionItem(1, 177, 2, param1=7, param2=1)], "jump target"),
        ([HOME, MissionItem(1, 16, 1, x=1, y=1, z=1)], "frame 1 not supported"),
        ([HOME, MissionItem(2, 16, x=1, y=1, z=1)], "sequence number"),
        ([HOME, MissionItem(1, 16, param1=float("nan"), x=1, y=1, z=1)], "non-finite"),
    ]
    for items, reason in cases:
        with pytest.raises(MissionError, match=reason):
            m.replace(items)


def test_mission_file_round_trip_and_errors(tmp_path):
    items = load_mission(SQUARE)
    out = tmp_path / "copy.waypoints"
    save_mission(out, items)
    assert load_mission(out) == items
    (tmp_path / "junk.waypoints").write_text("not a mission\n")
    with pytest.raises(MissionError, match="not a QGC WPL"):
        load_mission(tmp_path / "junk.waypoints")
    with pytest.raises(MissionError, match="no such mission file"):
        load_mission(tmp_path / "missing.waypoints")


@pytest.mark.parametrize("vehicle,wind", [("quad-x", 0.0), ("hexa-x", 0.0), ("y6", 0.0),
                                          ("mini-quad", 0.0), ("quad-x", 8.0)])
def test_square_mission_flown(vehicle, wind):
    report = fly(load_mission(SQUARE), SimConfig(vehicle=vehicle, seed=11, wind=WindSpec(wind, 135.0)))
    assert report.ok, report.to_dict()
    for item in report.items:
        assert item.reached, item
        if item.target_ned is not None:
            assert item.closest_m <= item.radius_m
    assert report.landing_error_m < 1.5
    assert report.disarmed


def test_hexa_keeps_control_with_a_motor_failed_mid_mission():
    report = fly(load_mission(SQUARE), SimConfig(vehicle="hexa-x", seed=12), fail_motor=(1, 15.0))
    assert any("motor 1 failed" in n for n in report.notes), report.notes
    assert report.max_tilt_deg < 30.0
    assert report.exit is not Exit.CRASHED
    assert report.exit is Exit.COMPLETED, report.to_dict()
    assert report.disarmed and report.landing_error_m is not None
    assert all(item.reached for item in report.items)


def test_tour_mission_jump_delay_loiter_speed():
    report = fly(load_mission(MISSIONS / "tour.waypoints"), SimConfig(vehicle="quad-x", seed=13))
    assert report.ok, report.to_dict()
    events = "\n".join(report.events)
    assert events.count("Reached command #6") == 2          # DO_JUMP repeated the loop once
    assert "Mission: speed 5 m/s" in events


def test_fly_cli_json_and_exit_code(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "skyloop", "fly", "--vehicle", "quad-x",
                           "--mission", str(SQUARE), "--json", "--seed", "3"],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert len(list((tmp_path / "flights").glob("*-quad-x.mcap"))) == 1   # recorded by default
    d = json.loads(proc.stdout)
    assert {"ok", "exit", "items", "landing_error_m", "max_tilt_deg", "flight_time_s"} <= set(d)
    assert d["ok"] and d["exit"] == "completed"
    assert all({"seq", "reached", "closest_m"} <= set(i) for i in d["items"])
    bad = tmp_path / "bad.waypoints"
    save_mission(bad, [HOME, MissionItem(1, 22, z=10), MissionItem(2, 999, z=10)])
    proc = subprocess.run([sys.executable, "-m", "skyloop", "fly", "--mission", str(bad)],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 2 and "unsupported command 999" in proc.stderr
    assert "Traceback" not in proc.stderr


# ---------------------------------------------------------------- DO_SET_HOME frames
HOME_LOC = Location(HOME.x, HOME.y, HOME.z)


def _latlon(north_m: float, east_m: float) -> tuple[float, float]:
    loc = HOME_LOC.moved(north_m, east_m)
    return loc.lat_deg, loc.lon_deg


def test_set_home_item_altitude_follows_its_frame():
    """Relative frames: z above the current home; GLOBAL(_INT) and MISSION: AMSL;
    the 50 km sanity check against the EKF origin; unsupported frames refused."""
    home = Location(HOME.x, HOME.y, 584.0)
    origin = Location(HOME.x, HOME.y, 583.5)
    lat, lon = _latlon(10.0, 5.0)
    for frame, z, alt in ((3, 0.0, 584.0), (6, 12.5, 596.5), (0, 600.0, 600.0),
                          (5, 570.0, 570.0), (2, 590.0, 590.0)):
        loc, why = home_from_item(MissionItem(1, 179, frame, x=lat, y=lon, z=z), home, origin)
        assert why == "" and loc == Location(lat, lon, alt), (frame, loc, why)
    loc, why = home_from_item(MissionItem(1, 179, 0, x=lat, y=lon, z=60_000.0), home, origin)
    assert loc is None and "50 km" in why
    loc, why = home_from_item(MissionItem(1, 179, 3, x=lat, y=lon, z=-51_000.0), home, origin)
    assert loc is None and "50 km" in why
    loc, why = home_from_item(MissionItem(1, 179, 3, x=lat, y=lon, z=0.0), None, origin)
    assert loc is None and "no home" in why
    assert home_from_item(MissionItem(1, 179, 0, x=lat, y=lon, z=584.0), home, None)[0] is None
    with pytest.raises(MissionError, match="frame 10 not supported for DO_SET_HOME"):
        Mission().replace([HOME, MissionItem(1, 22, z=10), MissionItem(2, 179, 10, x=lat, y=lon, z=5)])
    # "here" (param1 = 1) carries no location: any frame
    Mission().replace([HOME, MissionItem(1, 22, z=10), MissionItem(2, 179, 10, param1=1)])


def test_mission_with_relative_set_home_flies_on_and_rtl_lands_at_new_home():
    """A GLOBAL_RELATIVE_ALT DO_SET_HOME with z = 0 puts home at ground level (the old
    home's altitude), not at 0 m AMSL: the next relative waypoint stays 10 m up and RTL
    lands at the new home."""
    new_home = _latlon(15.0, 10.0)
    items = [HOME, MissionItem(1, 22, 3, z=10.0),
             MissionItem(2, 16, 3, x=_latlon(15.0, 0.0)[0], y=_latlon(15.0, 0.0)[1], z=10.0),
             MissionItem(3, 179, 3, x=new_home[0], y=new_home[1], z=0.0),
             MissionItem(4, 16, 3, x=_latlon(15.0, 25.0)[0], y=_latlon(15.0, 25.0)[1], z=10.0),
             MissionItem(5, 20, 3)]
    sim = Simulation(vehicle="quad-x", seed=21)
    ap = sim.autopilot
    ap.mission.replace(items)
    assert sim.wait_ready(60.0)
    assert ap.set_mode(Mode.GUIDED).ok and ap.arm().ok
    home0 = ap.home
    assert ap.set_mode(Mode.AUTO).ok
    texts, lowest_m, cruising = [], math.inf, False
    end = sim.time_s + 150.0
    while ap.armed and sim.time_s < end:
        sim.run_for(0.1)
        for ev in ap.pop_events():
            texts.append(ev.text)
            if ev.text == "Reached command #2":
                cruising = True
            if ev.text == "Mission: 5 RETURN_TO_LAUNCH":
                cruising = False
        if cruising:
            lowest_m = min(lowest_m, -sim.aircraft.position_ned[2])
    assert not ap.armed and not sim.aircraft.crashed, texts
    for seq in (2, 4, 5):
        assert f"Reached command #{seq}" in texts, texts
    assert not any("refused" in t for t in texts), texts
    assert ap.home.lat_deg == pytest.approx(new_home[0], abs=1e-9)
    assert ap.home.lon_deg == pytest.approx(new_home[1], abs=1e-9)
    assert ap.home.alt_m == pytest.approx(home0.alt_m, abs=1e-9)       # z = 0 above the old home
    assert lowest_m > 8.0                  # between waypoint 2 and RTL it stayed ~10 m up
    n, e, _ = geodetic_to_ned(sim.config.home, GeoPoint(new_home[0], new_home[1], HOME.z))
    landed = sim.aircraft.position_ned
    assert math.hypot(landed[0] - n, landed[1] - e) < 1.5


# ---------------------------------------------------------------- navigation items
def _wp(seq: int, north_m: float, east_m: float, command: int = 16, hold_s: float = 0.0,
        radius_m: float = 0.0, alt_m: float = 10.0) -> MissionItem:
    lat, lon = _latlon(north_m, east_m)
    return MissionItem(seq, command, 3, param1=hold_s, param2=radius_m, x=lat, y=lon, z=alt_m)


def _fly_auto(items: list[MissionItem], seconds: float, seed: int = 41):
    """Fly ``items`` in AUTO for ``seconds`` (or until disarmed): (sim, events as
    (time, text), times, true positions, true velocities) sampled at 50 Hz."""
    sim = Simulation(vehicle="quad-x", seed=seed)
    ap = sim.autopilot
    ap.mission.replace(items)
    assert sim.wait_ready(60.0)
    assert ap.set_mode(Mode.GUIDED).ok and ap.arm().ok and ap.set_mode(Mode.AUTO).ok
    events, t, pos, vel = [], [], [], []
    end = sim.time_s + seconds
    while sim.time_s < end and ap.armed:
        sim.run_for(0.02)
        t.append(sim.time_s)
        pos.append(sim.aircraft.position_ned)
        vel.append(sim.aircraft.velocity_ned)
        events += [(e.time_s, e.text) for e in ap.pop_events()]
    return sim, events, np.array(t), np.array(pos), np.array(vel)


def _true_ne(sim, item: MissionItem) -> np.ndarray:
    n, e, _ = geodetic_to_ned(sim.config.home, GeoPoint(item.x, item.y, HOME.z))
    return np.array([n, e])


def _when(events, text: str) -> list[float]:
    return [t for t, x in events if x == text]


def test_loiter_unlim_holds_its_point_and_never_completes():
    items = [HOME, MissionItem(1, 22, 3, z=10.0), _wp(2, 20.0, 0.0), _wp(3, 20.0, 20.0, command=17),
             MissionItem(4, 20, 3)]
    sim, events, t, pos, _ = _fly_auto(items, 70.0)
    arrived = _when(events, "Mission: 3 LOITER_UNLIM")
    assert arrived and not _when(events, "Reached command #3")
    assert sim.autopilot.mode == Mode.AUTO and sim.autopilot.armed
    assert sim.autopilot.runner.nav_seq == 3
    last = t > t[-1] - 40.0                                 # 40 s of loitering
    d = np.hypot(*(pos[last, 0:2] - _true_ne(sim, items[3])).T)
    assert d.max() < 0.6                                    # the estimator's error budget
    assert np.abs(-pos[last, 2] - 10.0).max() < 0.6


def test_waypoint_hold_time_param1():
    """param1 = 5 s: the vehicle stops at the waypoint, stays 5 s, then goes on."""
    hold = 5.0
    items = [HOME, MissionItem(1, 22, 3, z=10.0), _wp(2, 20.0, 0.0, hold_s=hold), _wp(3, 20.0, 20.0),
             MissionItem(4, 20, 3)]
    sim, events, t, pos, vel = _fly_auto(items, 40.0)
    reached = _when(events, "Reached command #2")
    assert len(reached) == 1
    d = np.hypot(*(pos[:, 0:2] - _true_ne(sim, items[2])).T)
    speed = np.hypot(vel[:, 0], vel[:, 1])
    still = int(np.argmax((d < 1.0) & (speed < 0.2)))       # came to rest at the waypoint
    assert still > 0
    held = reached[0] - t[still]
    assert hold - 0.5 <= held <= hold + 0.2                   # timer from arrival in the radius
    during = (t >= t[still]) & (t <= reached[0] - 0.1)
    assert speed[during].max() < 0.3 and d[during].max() < 1.0
    assert speed[(t > reached[0] + 2.0) & (t < reached[0] + 3.0)].min() > 1.0   # and left


@pytest.mark.parametrize("radius_m", [0.0, 6.0])
def test_pass_through_waypoint_rounds_the_corner_inside_its_acceptance_radius(radius_m):
    """param1 = 0: a 90 deg corner is flown as an arc through the acceptance radius R
    (param2, 0: WPNAV_RADIUS) without stopping.  The arc (autopilot.copter.navigation.corner)
    cuts R/2 inside the corner, r = (R/2) / (1/cos 45 deg - 1), at the speed whose
    centripetal acceleration is CORNER_ACCEL * WPNAV_ACCEL: v = sqrt(CORNER_ACCEL a r)."""
    items = [HOME, MissionItem(1, 22, 3, z=10.0), _wp(2, 30.0, 0.0, radius_m=radius_m),
             _wp(3, 30.0, 30.0), _wp(4, 0.0, 30.0), MissionItem(5, 20, 3)]
    sim, events, t, pos, vel = _fly_auto(items, 40.0)
    ap = sim.autopilot
    big_r = radius_m or ap.param_m("WPNAV_RADIUS")
    accel = ap.param_m("WPNAV_ACCEL")
    half = math.radians(45.0)
    r = min(0.5 * big_r / (1.0 / math.cos(half) - 1.0), 0.5 * 30.0 / math.tan(half),
            ap.param_m("WPNAV_SPEED") ** 2 / accel)
    v_arc = math.sqrt(CORNER_ACCEL * accel * r)
    cut = r * (1.0 / math.cos(half) - 1.0)                     # = R / 2
    d = np.hypot(*(pos[:, 0:2] - _true_ne(sim, items[2])).T)
    speed = np.hypot(vel[:, 0], vel[:, 1])
    assert d.min() == pytest.approx(cut, abs=0.4)              # inside R, not through the point
    assert d.min() < big_r
    corner = d < 2.0 * big_r
    assert speed[corner].min() == pytest.approx(v_arc, rel=0.15)   # never stops
    reached = _when(events, "Reached command #2")
    assert len(reached) == 1
    assert speed[np.searchsorted(t, reached[0])] > 0.8 * v_arc  # passed, not reached at rest
