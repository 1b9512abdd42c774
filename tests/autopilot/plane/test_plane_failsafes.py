"""The aircraft's failsafes in lockstep on the navigation filter, as ArduPlane's (radio.cpp,
system.cpp, events.cpp, fence.cpp, AP_BattMonitor): RC/throttle short and long, GCS
heartbeat loss, battery low/critical, fence breach, GPS loss dead-reckoned -- their
STATUSTEXTs, timings and recoveries.  One climb per seed is flown and copied for each test."""
import copy
import functools

import numpy as np
import pytest

from autopilot.plane.modes import Mode
from autopilot.plane.modes.nav import Land
from sitl.missionfile import load_plan
from sitl.simulation import SimConfig, Simulation

from tests.paths import MISSIONS

SEEDS = (0, 1, 2)


@functools.lru_cache(maxsize=None)
def _climbed(seed: int, mission: bool = False) -> Simulation:
    """An aerosonde 45 m up after TAKEOFF mode's climb (or AUTO's NAV_TAKEOFF of
    missions/plane_circuit.waypoints)."""
    sim = Simulation(SimConfig(vehicle="aerosonde", seed=seed))
    ap = sim.autopilot
    assert sim.wait_ready(60.0)
    sim.run_for(3.0)
    if mission:
        ap.mission.replace(load_plan(MISSIONS / "plane_circuit.waypoints").mission)
    assert ap.set_mode(Mode.AUTO if mission else Mode.TAKEOFF).ok and ap.arm().ok
    assert sim.run_until(lambda s: not s.autopilot.landed and s.autopilot.altitude_above_home_m > 45.0, 60.0)
    return sim


def airborne(seed: int, mission: bool = False, **params) -> Simulation:
    sim = copy.deepcopy(_climbed(seed, mission))
    for name, value in params.items():
        sim.autopilot.params.set(name, value)
    sim.autopilot.pop_events()
    return sim


def texts(sim) -> list[tuple[float, str]]:
    return [(e.time_s, e.text) for e in sim.autopilot.pop_events() if e.kind.name == "TEXT"]


def run_collect(sim, seconds: float, out: list, step: float = 0.1) -> None:
    for _ in range(int(round(seconds / step))):
        sim.run_for(step)
        out.extend(texts(sim))


@pytest.mark.parametrize("seed", SEEDS)
def test_rc_loss_in_fbwa_circles_then_returns(seed):
    """No RC pulses in FBWA: 1 s without a valid frame and ten 50 Hz checks -> "Throttle
    failsafe on" and the short failsafe's CIRCLE; FS_LONG_TIMEOUT later RTL; the signal
    back: "Throttle failsafe off", "RC Long Failsafe Cleared", RTL kept."""
    sim = airborne(seed)
    ap = sim.autopilot
    assert ap.set_mode(Mode.FBWA).ok
    ap.pilot.throttle = 0.6
    sim.run_for(2.0)
    sim.set_rc_failed(True)
    t0 = sim.time_s
    log: list = []
    assert sim.run_until(lambda s: s.autopilot.mode == Mode.CIRCLE, 2.0)
    assert 1.19 <= sim.time_s - t0 <= 1.25
    log.extend(texts(sim))
    assert sim.run_until(lambda s: s.autopilot.mode == Mode.RTL, ap.params["FS_LONG_TIMEOUT"] + 0.1)
    assert sim.time_s - t0 == pytest.approx(1.2 + ap.params["FS_LONG_TIMEOUT"], abs=0.05)
    log.extend(texts(sim))
    assert [t for _, t in log] == ["Throttle failsafe on", "RC Short Failsafe: switched to CIRCLE",
                                   "RC Long Failsafe On: RTL"]
    assert ap.failsafe.any_triggered and not ap.failsafe.rc_ok()
    sim.set_rc_failed(False)
    run_collect(sim, 1.0, log := [])
    assert [t for _, t in log] == ["Throttle failsafe off", "RC Long Failsafe Cleared"]
    assert ap.mode == Mode.RTL and not ap.failsafe.any_triggered and ap.failsafe.rc_ok()
    run_collect(sim, 20.0, [])
    home = np.hypot(*(ap.position_ned - ap.home_ned)[0:2])
    assert home < 400.0 and not sim.aircraft.crashed


@pytest.mark.parametrize("seed", SEEDS)
def test_short_rc_loss_restores_the_mode(seed):
    """The RC back before FS_LONG_TIMEOUT: "Short Failsafe Cleared", FBWA restored."""
    sim = airborne(seed)
    ap = sim.autopilot
    assert ap.set_mode(Mode.FBWA).ok
    ap.pilot.throttle = 0.6
    sim.set_rc_failed(True)
    assert sim.run_until(lambda s: s.autopilot.mode == Mode.CIRCLE, 2.0)
    sim.run_for(2.0)
    sim.set_rc_failed(False)
    log: list = []
    run_collect(sim, 1.0, log)
    assert [t for _, t in log][-3:] == ["Throttle failsafe off", "Short Failsafe Cleared", "Flight mode FBWA restored"]
    assert ap.mode == Mode.FBWA


def test_low_throttle_pulse_is_the_throttle_failsafe_in_0_2_s():
    """SIM_RC_FAIL=2: frames go on with the throttle at 950 us = THR_FS_VALUE -> ten checks."""
    sim = airborne(0)
    ap = sim.autopilot
    assert ap.set_mode(Mode.FBWA).ok
    sim.set_rc_failed(2)
    t0 = sim.time_s
    assert sim.run_until(lambda s: s.autopilot.mode == Mode.CIRCLE, 1.0)
    assert 0.19 <= sim.time_s - t0 <= 0.25
    ap.params.set("THR_FS_VALUE", 925)                        # 950 us now counts as a signal
    assert sim.run_until(lambda s: s.autopilot.mode == Mode.FBWA, 1.0)


@pytest.mark.parametrize("long_action, expected", [(0, Mode.AUTO), (1, Mode.RTL)])
def test_rc_loss_in_auto_continues_the_mission_unless_fs_long_actn(long_action, expected):
    """FS_SHORT_ACTN 0 takes no short action in AUTO ("RC Short Failsafe On"); FS_LONG_ACTN
    0 continues the mission ("RC Long Failsafe On: AUTO"), 1 returns."""
    sim = airborne(1, mission=True, FS_LONG_ACTN=long_action)
    ap = sim.autopilot
    sim.set_rc_failed(True)
    log: list = []
    run_collect(sim, 8.0, log)
    assert [t for _, t in log if "Failsafe" in t] == ["RC Short Failsafe On", f"RC Long Failsafe On: {expected.name}"]
    assert ap.mode == expected


def test_no_failsafe_interrupts_a_landing():
    """RC and GCS lost on the landing approach: no mode change, the aircraft lands."""
    sim = airborne(0, mission=True, FS_GCS_ENABL=1, FS_LONG_ACTN=1)
    ap = sim.autopilot
    assert sim.run_until(lambda s: isinstance(getattr(s.autopilot.mode_obj, "task", None), Land), 300.0)
    ap.gcs_heartbeat()
    sim.set_rc_failed(True)
    assert sim.run_until(lambda s: not s.autopilot.armed, 120.0)
    assert ap.mode == Mode.AUTO and not sim.aircraft.crashed
    assert not [t for _, t in texts(sim) if "Failsafe On" in t or "switched" in t]


@pytest.mark.parametrize("seed", SEEDS)
def test_gcs_heartbeat_loss_returns_and_recovers(seed):
    """FS_GCS_ENABL 1: heartbeats at 1 Hz keep it off; FS_LONG_TIMEOUT after the last one
    "GCS Failsafe On: RTL"; heard again: "GCS Failsafe Off", RTL kept.  FS_GCS_ENABL 0: none."""
    sim = airborne(seed, FS_GCS_ENABL=1)
    ap = sim.autopilot
    assert ap.set_mode(Mode.LOITER).ok
    for _ in range(8):
        ap.gcs_heartbeat()
        sim.run_for(1.0)
        assert ap.mode == Mode.LOITER
    ap.gcs_heartbeat()
    t_last = sim.time_s
    assert sim.run_until(lambda s: s.autopilot.mode == Mode.RTL, ap.params["FS_LONG_TIMEOUT"] + 1.0)
    assert sim.time_s - t_last == pytest.approx(ap.params["FS_LONG_TIMEOUT"], abs=0.05)
    assert [t for _, t in texts(sim)] == ["GCS Failsafe On: RTL"] and ap.failsafe.gcs_active
    ap.gcs_heartbeat()
    sim.run_for(0.1)
    assert [t for _, t in texts(sim)] == ["GCS Failsafe Off"] and ap.mode == Mode.RTL
    off = airborne(seed, FS_GCS_ENABL=0)
    off.autopilot.gcs_heartbeat()
    off.run_for(ap.params["FS_LONG_TIMEOUT"] + 2.0)
    assert off.autopilot.mode == Mode.TAKEOFF and not off.autopilot.failsafe.gcs_active


@pytest.mark.parametrize("seed", SEEDS)
def test_battery_low_returns_critical_lands_by_the_mission(seed):
    """BATT_FS_LOW_ACT 1 (RTL) on "Battery 1 is low ..."; then critical with BATT_FS_CRT_ACT
    2: AUTO from the mission's DO_LAND_START, landed and disarmed on the runway."""
    sim = airborne(seed, mission=True, BATT_FS_LOW_ACT=1, BATT_FS_CRT_ACT=2, BATT_LOW_TIMER=2)
    ap = sim.autopilot
    volt = ap.battery.voltage_v
    ap.params.set("BATT_LOW_VOLT", volt + 1.0)
    assert sim.run_until(lambda s: s.autopilot.mode == Mode.RTL, 4.0)
    assert ap.failsafe.battery_stage == 1
    low = [t for _, t in texts(sim) if t.startswith("Battery 1 is low ")]
    assert len(low) == 1
    sim.run_for(5.0)
    ap.params.set("BATT_CRT_VOLT", volt + 1.0)
    assert sim.run_until(lambda s: s.autopilot.mode == Mode.AUTO, 4.0)
    assert ap.failsafe.battery_stage == 2
    land_start = next(it.seq for it in ap.mission.items if it.command == 189)
    assert ap.runner.nav_seq > land_start
    assert sim.run_until(lambda s: not s.autopilot.armed, 400.0)
    assert sim.aircraft.on_ground and not sim.aircraft.crashed


@pytest.mark.parametrize("action, mode", [(1, Mode.RTL), (6, Mode.GUIDED)])
def test_circle_fence_breach_returns(action, mode):
    """FENCE_TYPE 2, radius 300 m, flown out in FBWA: "Circle fence breached" and
    FENCE_ACTION's RTL or GUIDED to home (loitering within the fence again)."""
    sim = airborne(2, FENCE_ENABLE=1, FENCE_TYPE=2, FENCE_RADIUS=300, FENCE_ACTION=action)
    ap = sim.autopilot
    assert ap.set_mode(Mode.FBWA).ok
    ap.pilot.throttle = 0.7
    assert sim.run_until(lambda s: s.autopilot.mode == mode, 120.0)
    assert "Circle fence breached" in [t for _, t in texts(sim)]
    sim.run_for(60.0)
    assert np.hypot(*(ap.position_ned - ap.home_ned)[0:2]) < 300.0
    assert not ap.failsafe.fence_breach() and not sim.aircraft.crashed


@pytest.mark.parametrize("seed", SEEDS)
def test_gps_loss_is_dead_reckoned_in_auto(seed):
    """GPS gone for 40 s in the mission: no failsafe, the filter dead-reckons on the
    airspeed (ArduPlane's have_position holds), the mission goes on within a few metres of
    the truth; a GCS failsafe meanwhile still returns; the GPS back, aiding resumes."""
    sim = airborne(seed, mission=True, FS_GCS_ENABL=1, FS_LONG_ACTN=1)
    ap = sim.autopilot
    sim.run_for(5.0)
    sim.aircraft.sensors.gps.enabled = False
    seq0 = ap.runner.nav_seq
    errs = []
    for _ in range(40):
        ap.gcs_heartbeat()
        sim.run_for(1.0)
        errs.append(float(np.hypot(*(ap.position_ned - sim.truth_relative_to_autopilot())[0:2])))
        assert ap.position_ok and ap.mode == Mode.AUTO
    assert ap.dead_reckoning and ap.runner.nav_seq > seq0
    assert max(errs) < 15.0, errs
    assert sim.run_until(lambda s: s.autopilot.mode == Mode.RTL, 8.0)      # no heartbeats now
    sim.aircraft.sensors.gps.enabled = True
    sim.run_for(5.0)
    assert not ap.dead_reckoning and ap.position_ok and not sim.aircraft.crashed
