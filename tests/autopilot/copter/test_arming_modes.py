"""Pre-arm checks, mode-change rules, auto-disarm, parameters on the running vehicle."""
import pytest

from autopilot import Mode
from autopilot.params import ParameterTable
from sitl.simulation import Simulation
from skyloop.errors import ParameterError
from vehicles.layout import AUX_BATT_SOC

from tests.autopilot.helpers import airborne


def test_prearm_refuses_without_gps_fix_then_arms_with_one():
    sim = Simulation(vehicle="quad-x", seed=1)
    sim.aircraft.sensors.gps.enabled = False
    sim.run_for(5.0)
    ap = sim.autopilot
    assert ap.set_mode(Mode.STABILIZE).ok
    result = ap.arm()
    assert not result.ok and "GPS" in result.reason
    assert not ap.armed
    texts = [e.text for e in ap.pop_events()]
    assert "Arm: GPS 1: Bad fix" in texts                # ArduPilot's words, "Arm:" when arming
    sim.aircraft.sensors.gps.enabled = True
    assert sim.wait_ready(45.0)
    result = ap.arm()
    assert result.ok, result.reason
    assert ap.armed


def test_modes_needing_position_are_refused_without_it():
    sim = Simulation(vehicle="quad-x", seed=1)
    sim.aircraft.sensors.gps.enabled = False
    sim.run_for(3.0)
    ap = sim.autopilot
    for mode in (Mode.LOITER, Mode.GUIDED, Mode.AUTO, Mode.BRAKE):
        r = ap.set_mode(mode)
        assert not r.ok and r.reason, mode
    assert ap.set_mode(Mode.ALT_HOLD).ok


def test_auto_without_mission_and_rtl_without_home_refused():
    sim = Simulation(vehicle="quad-x", seed=1)
    assert sim.wait_ready()
    ap = sim.autopilot
    r = ap.set_mode(Mode.AUTO)
    assert not r.ok and "mission" in r.reason
    r = ap.set_mode(Mode.RTL)
    assert not r.ok and "home" in r.reason


def test_mode_not_armable():
    sim = Simulation(vehicle="quad-x", seed=1)
    assert sim.wait_ready()
    ap = sim.autopilot
    ap.set_home_here()
    assert ap.set_mode(Mode.RTL).ok
    r = ap.arm()
    assert not r.ok and "not armable" in r.reason
    assert ap.arm(force=True).ok


def test_land_detects_touchdown_and_disarms():
    sim = airborne("quad-x", alt_m=5.0, seed=2)
    ap = sim.autopilot
    assert ap.set_mode(Mode.LAND).ok
    assert sim.run_until(lambda s: not s.autopilot.armed, 40.0)
    assert sim.aircraft.on_ground and not sim.aircraft.crashed
    kinds = [e.kind.value for e in ap.pop_events()]
    assert "landed" in kinds and "disarmed" in kinds


def test_auto_disarm_after_idle_on_ground():
    sim = Simulation(vehicle="quad-x", seed=1, params={"DISARM_DELAY": 3})
    assert sim.wait_ready()
    ap = sim.autopilot
    ap.set_mode(Mode.GUIDED)
    assert ap.arm().ok
    sim.run_for(2.0)
    assert ap.armed
    sim.run_for(2.0)
    assert not ap.armed


def test_parameters_refuse_bad_values_and_apply_live():
    table = ParameterTable.for_vehicle("quad-x")
    with pytest.raises(ParameterError, match="out of range"):
        table.set("ANGLE_MAX", 20000)
    with pytest.raises(ParameterError, match="unknown parameter"):
        table.set("NOT_A_PARAM", 1)
    with pytest.raises(ParameterError, match="whole number"):
        table.set("FS_GCS_ENABLE", 1.5)
    with pytest.raises(ParameterError, match="finite"):
        table.set("RTL_ALT", float("nan"))
    sim = airborne("quad-x", alt_m=8.0, seed=3)
    ap = sim.autopilot
    old = ap.g.copy()
    ap.params.set("ATC_RAT_RLL_P", 0.05)
    from autopilot.layout import G
    assert ap.g[G["RAT_RLL_P"]] == pytest.approx(0.05)
    assert (ap.g != old).sum() == 1
    # a live navigation change: climb limited by the new WPNAV_SPEED_UP
    ap.params.set("WPNAV_SPEED_UP", 100)
    target = ap.position_ned
    target[2] -= 6.0
    ap.mode_obj.goto(target)
    sim.run_for(3.0)
    assert -sim.aircraft.velocity_ned[2] < 1.15


def test_prearm_refuses_a_depleted_battery_with_its_voltage_then_arms_charged():
    """A 4S pack at 2 % charge rests at 3.41 V/cell, below BATT_LOW_VOLT (3.5 V/cell):
    arming is refused with ArduPilot's "Battery 1 low voltage failsafe"; BATT_ARM_VOLT, when
    set, is the minimum instead ("Battery 1 below minimum arming voltage" below it); a
    charged pack arms."""
    sim = Simulation(vehicle="quad-x", seed=1)
    sim.aircraft.aux[AUX_BATT_SOC] = 0.02
    assert sim.wait_ready(60.0)
    sim.run_for(0.5)                                    # battery monitor at 10 Hz
    ap = sim.autopilot
    assert ap.set_mode(Mode.GUIDED).ok
    volt = ap.battery.voltage_v
    low = ap.params["BATT_LOW_VOLT"]
    assert 0.0 < volt < low
    result = ap.arm()
    assert not result.ok and not ap.armed
    assert result.reason == "Battery 1 low voltage failsafe"
    assert f"Arm: {result.reason}" in [e.text for e in ap.pop_events()]
    ap.params.set("BATT_ARM_VOLT", volt + 0.2)          # a higher arming threshold: refused
    assert ap.arm().reason == "Battery 1 below minimum arming voltage"
    ap.params.set("BATT_ARM_VOLT", volt - 0.2)          # a lower arming threshold: accepted
    assert ap.arm().ok
    assert ap.disarm(force=True).ok
    ap.params.set("BATT_ARM_VOLT", 0)
    sim.aircraft.aux[AUX_BATT_SOC] = 1.0                # charged
    sim.run_for(0.5)
    assert ap.battery.voltage_v > low
    result = ap.arm()
    assert result.ok, result.reason
