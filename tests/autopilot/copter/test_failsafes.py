"""Failsafes through the autopilot API, timed on simulation time."""
import re

import pytest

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
    """As ArduCopter with EKF3: the filter dead-reckons for 7 s (no GPS velocity either)
    before it gives up its absolute position, and the EKF check takes a second more to
    declare the failsafe: LAND about 8 s after the GPS went."""
    sim = airborne("quad-x", alt_m=10.0, seed=8)
    ap = sim.autopilot
    sim.pilot.throttle = 0.5
    assert ap.set_mode(Mode.LOITER).ok
    sim.run_for(2.0)
    sim.aircraft.sensors.gps.enabled = False
    t0 = sim.time_s
    assert sim.run_until(lambda s: s.autopilot.mode == Mode.LAND, 10.0)
    assert 7.0 <= sim.time_s - t0 <= 9.0
    assert sim.run_until(lambda s: not s.autopilot.armed, 60.0)
    assert not sim.aircraft.crashed


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("timeout_s", [1.0, 2.5])
def test_rc_failsafe_follows_rc_fs_timeout_of_lost_pulses(seed, timeout_s):
    """ArduCopter's read_radio: the radio failsafe RC_FS_TIMEOUT after the last RC frame
    (within one 50 Hz slow loop), not at once."""
    sim = airborne("quad-x", alt_m=10.0, seed=seed, settle_s=1.0, params={"RC_FS_TIMEOUT": timeout_s})
    ap = sim.autopilot
    sim.set_rc_failed(True)
    t0 = sim.time_s
    assert sim.run_until(lambda s: s.autopilot.mode == Mode.RTL, timeout_s + 1.0)
    assert timeout_s <= sim.time_s - t0 <= timeout_s + 0.03
    texts = [e.text for e in ap.pop_events()]
    assert "Radio Failsafe" in texts
    sim.set_rc_failed(False)
    sim.run_for(0.1)
    assert "Radio Failsafe Cleared" in [e.text for e in ap.pop_events()]


def test_rc_throttle_below_fs_thr_value_three_frames_is_a_radio_failsafe():
    """SIM_RC_FAIL=2: frames keep coming, every stick neutral and the throttle at 950 us,
    under FS_THR_VALUE (975): the failsafe after three frames."""
    sim = airborne("quad-x", alt_m=10.0, seed=3, settle_s=1.0)
    sim.set_rc_failed(2)
    t0 = sim.time_s
    assert sim.run_until(lambda s: s.autopilot.mode == Mode.RTL, 1.0)
    assert sim.time_s - t0 <= 0.1
    assert sim.pilot.throttle_pwm_us == 950.0


def test_battery_texts_and_a_lower_priority_critical_action_is_not_taken():
    """"Battery 1 is low 14.73V used 123 mAh" then "Battery Failsafe"; with the low action
    LAND and the critical one RTL, the critical failsafe is announced by the monitor but
    its RTL (outranked by LAND) is not taken -- Copter's failsafe_priorities."""
    sim = airborne("quad-x", alt_m=10.0, seed=4, settle_s=1.0,
                   params={"BATT_LOW_TIMER": 1, "BATT_FS_LOW_ACT": 1, "BATT_FS_CRT_ACT": 2})
    ap = sim.autopilot
    volt = ap.battery.voltage_v
    ap.params.set("BATT_LOW_VOLT", volt + 0.5)
    assert sim.run_until(lambda s: s.autopilot.mode == Mode.LAND, 3.0)
    texts = [e.text for e in ap.pop_events()]
    low = [t for t in texts if t.startswith("Battery 1 is low ")]
    assert len(low) == 1 and re.fullmatch(r"Battery 1 is low \d+\.\d\dV used \d+ mAh", low[0]), texts
    assert texts.index(low[0]) < texts.index("Battery Failsafe")
    ap.params.set("BATT_CRT_VOLT", volt + 0.5)
    sim.run_for(2.0)
    texts = [e.text for e in ap.pop_events()]
    assert any(t.startswith("Battery 1 is critical ") for t in texts) and "Battery Failsafe" not in texts
    assert ap.mode == Mode.LAND and ap.failsafe.battery_stage == 2


def test_ekf_failsafe_words_and_clearing():
    sim = airborne("quad-x", alt_m=10.0, seed=8, settle_s=1.0)
    ap = sim.autopilot
    sim.aircraft.sensors.gps.enabled = False
    assert sim.run_until(lambda s: s.autopilot.mode == Mode.LAND, 10.0)     # EKF3: ~8 s
    sim.run_for(0.1)
    assert "EKF Failsafe: changed to LAND Mode" in [e.text for e in ap.pop_events()]
    sim.aircraft.sensors.gps.enabled = True
    assert sim.run_until(lambda s: not s.autopilot.failsafe.ekf_active, 20.0)
    assert "EKF Failsafe Cleared" in [e.text for e in ap.pop_events()]
