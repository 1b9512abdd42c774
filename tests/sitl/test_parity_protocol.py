"""ArduPilot parity on the MAVLink services, lockstep with the in-memory link of
test_services: the reboot sequence, the pre-arm reports, the GCS failsafe's cases on the
ground and in pilot-flown modes, the battery failsafe only while armed."""
from __future__ import annotations

from autopilot import Mode
from tests.sitl.test_services import ACCEPTED, Harness, M
from tests.sitl.test_parity_gcs import beat

BOOT_TEXTS = ["Initialising ArduPilot", "ArduCopter V4.5.7 (skyloop)", "Frame: QUAD/X", "ArduPilot Ready"]


def test_reboot_silences_the_link_then_boots_a_new_autopilot():
    h = Harness().ready()
    old = h.ap
    boots = h.ap.params["STAT_BOOTCNT"]
    beat(h)
    assert h.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE, -1).result == ACCEPTED
    assert h.command(M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1).result == ACCEPTED
    h.run(0.05)
    assert h.ap is not old and h.ap.params["STAT_BOOTCNT"] == boots + 1
    assert h.ap.params is old.params and h.ap.last_gcs_heartbeat_s is None
    h.clear()
    h.send("command_long", 1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)   # dropped
    h.run(1.9)
    h.collect()
    assert h.inbox == []                              # nothing at all while it boots
    h.run(0.2)
    assert h.texts()[:4] == BOOT_TEXTS
    assert h.take("HEARTBEAT") and not h.take("COMMAND_ACK") and not h.ap.armed
    h.run(1.0)
    assert h.take("ATTITUDE")                         # SET_MESSAGE_INTERVAL forgotten
    st = h.take("SYSTEM_TIME")[-1]
    assert st.time_boot_ms < 4000                     # millis() since the reboot


def test_reboot_refusals_and_reboot_to_bootloader():
    h = Harness().ready()
    assert h.command(M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 2).result == M.MAV_RESULT_UNSUPPORTED  # shutdown
    assert h.command(M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 0).result == M.MAV_RESULT_UNSUPPORTED
    assert h.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == ACCEPTED
    assert h.texts() == ["Arming motors"]
    assert h.command(M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1).result == M.MAV_RESULT_FAILED       # armed
    assert h.texts() == []                            # ArduPilot says nothing more
    assert h.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 0).result == ACCEPTED
    old = h.ap
    assert h.command(M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 3).result == ACCEPTED   # SITL: a reboot too
    h.run(0.05)
    assert h.ap is not old


def test_reboot_keeps_the_stored_mission_and_fence():
    from autopilot.mission import MissionItem

    h = Harness().ready()
    home = h.ap.home
    fence = [MissionItem(seq=i, frame=M.MAV_FRAME_GLOBAL, command=M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                         param1=4, x=home.lat_deg + dlat, y=home.lon_deg + dlon, z=0)
             for i, (dlat, dlon) in enumerate([(0.001, 0.001), (0.001, -0.001), (-0.001, -0.001), (-0.001, 0.001)])]
    h.server.missions._store(M.MAV_MISSION_TYPE_FENCE, fence)
    assert len(h.ap.failsafe.regions) == 1
    assert h.command(M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1).result == ACCEPTED
    h.run(0.05)
    assert h.ap.failsafe.regions == []                # no home yet: the fence waits for it
    h.ready()
    h.run(0.1)
    assert len(h.ap.failsafe.regions) == 1 and h.ap.failsafe.regions[0].contains(0.0, 0.0)


def test_param_request_list_sends_the_banner_first():
    h = Harness()
    h.send("param_request_list", 1, 1)
    assert h.texts()[:2] == BOOT_TEXTS[1:3]


def test_prearm_reports_run_prearm_checks_and_every_30_s():
    h = Harness(params={"SIM_GPS_DISABLE": 1})
    h.run(25.0)
    assert not any(t.startswith("PreArm:") for t in h.texts())         # first report at 30 s
    h.run(40.0)
    texts = h.texts()
    assert texts.count("PreArm: GPS 1: Bad fix") == 2, texts            # at ~30 s and ~60 s
    assert h.command(M.MAV_CMD_RUN_PREARM_CHECKS).result == ACCEPTED
    assert "PreArm: GPS 1: Bad fix" in h.texts()
    h.server.sim.aircraft.sensors.gps.enabled = True
    h.ready()
    assert h.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == ACCEPTED
    assert h.command(M.MAV_CMD_RUN_PREARM_CHECKS).result == M.MAV_RESULT_TEMPORARILY_REJECTED


def test_gcs_failsafe_disarmed_on_the_ground_and_in_a_pilot_mode():
    """ArduCopter's cases: disarmed -- announced, arming refused until the GCS is back; armed
    on the ground -- disarmed; flying a pilot-controlled mode (FS_OPTIONS default 16) --
    continues."""
    h = Harness(params={"FS_GCS_ENABLE": 1, "FS_GCS_TIMEOUT": 3}).ready()
    beat(h)
    h.run(3.5)
    assert "GCS Failsafe" in h.texts() and h.ap.failsafe.gcs_active
    assert h.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == M.MAV_RESULT_FAILED
    assert "Arm: GCS failsafe on" in h.texts()
    beat(h)
    h.run(0.1)
    assert "GCS Failsafe Cleared" in h.texts()
    assert h.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == ACCEPTED
    h.run(3.5)                                       # silent again, armed on the ground
    assert "GCS Failsafe - Disarming" in h.texts() and not h.ap.armed
    beat(h)
    h.flying(10.0)
    h.server.sim.pilot.throttle = 0.5
    assert h.command(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, Mode.ALT_HOLD).result == ACCEPTED
    beat(h)
    h.run(4.0)
    assert "GCS Failsafe - Continuing Pilot Control" in h.texts() and h.ap.mode == Mode.ALT_HOLD


def test_battery_failsafe_waits_for_arming_as_arducopter():
    """Disarmed below BATT_LOW_VOLT: no failsafe (AP_BattMonitor checks only while armed),
    charge_state OK, arming refused with "Battery 1 low voltage failsafe"."""
    h = Harness(params={"BATT_LOW_TIMER": 1}).ready()
    h.send("param_set", 1, 1, b"BATT_LOW_VOLT", h.ap.battery.voltage_v + 0.5, M.MAV_PARAM_TYPE_REAL32)
    h.run(3.0)
    assert h.ap.failsafe.battery_stage == 0 and not any("Battery 1 is" in t for t in h.texts())
    assert h.take("BATTERY_STATUS")[-1].charge_state == M.MAV_BATTERY_CHARGE_STATE_OK
    assert h.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == M.MAV_RESULT_FAILED
    assert "Arm: Battery 1 low voltage failsafe" in h.texts()


def test_a_parameter_read_at_boot_takes_effect_after_the_reboot():
    """MOT_THST_HOVER seeds the hover-thrust estimate when the autopilot starts: set over
    MAVLink it changes nothing in the running estimate, after a reboot it is the estimate."""
    h = Harness().ready()
    learned = h.ap.hover_thrust
    h.send("param_set", 1, 1, b"MOT_THST_HOVER", 0.42, M.MAV_PARAM_TYPE_REAL32)
    h.run(0.5)
    assert h.ap.hover_thrust == learned
    assert h.command(M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1).result == ACCEPTED
    h.run(0.05)
    assert abs(h.ap.hover_thrust - 0.42) < 1e-6
