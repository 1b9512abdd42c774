"""Failsafes through the autopilot API, timed on simulation time."""
from autopilot import Mode

from tests.autopilot.helpers import airborne


def test_low_battery_rtl_then_critical_land_and_disarm():
    sim = airborne("quad-x", alt_m=10.0, seed=4,
                   params={"BATT_LOW_TIMER": 2, "BATT_LOW_VOLT": 0, "BATT_CRT_VOLT": 0})
    ap = sim.autopilot
    volt = ap.battery.voltage_v
    ap.params.set("BATT_LOW_VOLT", volt + 0.5)           # we are now "low"
    assert sim.run_until(lambda s: s.autopilot.mode == Mode.RTL, 5.0)
    assert ap.failsafe.battery_stage == 1
    sim.run_for(2.0)
    ap.params.set("BATT_CRT_VOLT", volt + 0.5)           # and now critical
    assert sim.run_until(lambda s: s.autopilot.mode == Mode.LAND, 5.0)
    assert ap.failsafe.battery_stage == 2
    assert sim.run_until(lambda s: not s.autopilot.armed, 60.0)
    assert sim.aircraft.on_ground and not sim.aircraft.crashed


def fly_velocity_until_rtl(sim, vel_ned, timeout_s: float) -> bool:
    """Fly a GUIDED velocity (not fence-checked, as ArduCopter's set_velocity), renewed
    before its 3 s timeout, until the mode is RTL."""
    for _ in range(int(timeout_s / 0.5)):
        if sim.autopilot.mode != Mode.GUIDED:
            break
        sim.autopilot.mode_obj.set_velocity(vel_ned)
        sim.run_for(0.5)
    return sim.autopilot.mode == Mode.RTL


def test_fence_altitude_breach_triggers_rtl():
    sim = airborne("quad-x", alt_m=10.0, seed=5,
                   params={"FENCE_ENABLE": 1, "FENCE_TYPE": 1, "FENCE_ALT_MAX": 15})
    ap = sim.autopilot
    target = ap.position_ned
    target[2] -= 10.0                                   # 20 m: above the fence
    assert not ap.mode_obj.goto(target)                 # a destination outside is refused
    assert fly_velocity_until_rtl(sim, (0.0, 0.0, -2.0), 20.0)
    assert "Max Alt fence breached" in [e.text for e in ap.pop_events()]


def test_fence_radius_breach_triggers_rtl():
    sim = airborne("quad-x", alt_m=10.0, seed=5,
                   params={"FENCE_ENABLE": 1, "FENCE_TYPE": 2, "FENCE_RADIUS": 30})
    ap = sim.autopilot
    target = ap.position_ned
    target[0] += 50.0
    assert not ap.mode_obj.goto(target)
    assert fly_velocity_until_rtl(sim, (4.0, 0.0, 0.0), 30.0)
    assert "Circle fence breached" in [e.text for e in ap.pop_events()]


def test_gcs_loss_triggers_rtl_after_timeout_not_before():
    sim = airborne("quad-x", alt_m=10.0, seed=6, params={"FS_GCS_ENABLE": 1})
    ap = sim.autopilot
    timeout = ap.params["FS_GCS_TIMEOUT"]
    # a GCS sends heartbeats at 1 Hz for 10 s: no failsafe
    for _ in range(10):
        ap.gcs_heartbeat()
        sim.run_for(1.0)
        assert ap.mode == Mode.GUIDED
    ap.gcs_heartbeat()
    t_last = sim.time_s
    assert sim.run_until(lambda s: s.autopilot.mode == Mode.RTL, timeout + 3.0)
    assert sim.time_s - t_last >= timeout
    assert ap.failsafe.gcs_active


def test_rc_loss_triggers_rtl():
    sim = airborne("quad-x", alt_m=10.0, seed=7)
    sim.set_rc_failed(True)
    assert sim.run_until(lambda s: s.autopilot.mode == Mode.RTL, 3.0)


def test_gps_loss_in_loiter_lands():
    sim = airborne("quad-x", alt_m=10.0, seed=8)
    ap = sim.autopilot
    sim.pilot.throttle = 0.5
    assert ap.set_mode(Mode.LOITER).ok
    sim.run_for(2.0)
    sim.aircraft.sensors.gps.enabled = False
    assert sim.run_until(lambda s: s.autopilot.mode == Mode.LAND, 5.0)
    assert sim.run_until(lambda s: not s.autopilot.armed, 60.0)
    assert not sim.aircraft.crashed
