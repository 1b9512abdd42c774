"""What an autotest-style script sees, driving the SITL over MAVLink only (sitl.testing, real
sockets, pymavlink): failsafe timing at a speed-up, BATTERY_STATUS after the battery
failsafes, ArduPilot's STATUSTEXTs, GUIDED targets outside the fence, the RC failsafe
delay and SIM_RC_FAIL, and a reboot -- each as ArduCopter 4.5 SITL behaves."""
from __future__ import annotations

import re
import threading
import time

import pytest
from pymavlink import mavutil

from autopilot import Mode
from sitl.testing import SitlTimeout, sitl_instance
from tests.paths import SQUARE

M = mavutil.mavlink
SPEEDUP = 10.0
NO_BATTERY_ACTION = {"BATT_FS_LOW_ACT": 0, "BATT_FS_CRT_ACT": 0}


class Watch:
    """Reads everything the vehicle sends, keeping its latest ``time_boot_ms`` (simulation
    time as the vehicle reports it) and the STATUSTEXTs, so a test can time events."""

    def __init__(self, sitl) -> None:
        self.sitl = sitl
        self.t_ms = 0
        self.texts: list[str] = []
        self.modes: list[int] = []

    def one(self, timeout: float = 0.5):
        m = self.sitl.mav.recv_match(blocking=True, timeout=timeout)
        if m is None:
            return None
        if hasattr(m, "time_boot_ms") and m.get_srcComponent() == 1:
            self.t_ms = max(self.t_ms, m.time_boot_ms)
        kind = m.get_type()
        if kind == "STATUSTEXT":
            self.texts.append(m.text)
        elif kind == "HEARTBEAT" and m.get_srcComponent() == 1:
            self.modes.append(m.custom_mode)
        return m

    def until(self, condition, wall_s: float, every=None, period_s: float = 0.1):
        """Read until ``condition(msg)`` (the message returned) or ``wall_s`` passes,
        calling ``every()`` each ``period_s`` of wall time (a GCS's heartbeats)."""
        end = time.monotonic() + wall_s
        next_call = 0.0
        while time.monotonic() < end:
            if every is not None and time.monotonic() >= next_call:
                every()
                next_call = time.monotonic() + period_s
            m = self.one(timeout=0.05 if every is not None else 0.5)
            if m is not None and condition(m):
                return m
        raise SitlTimeout(f"not seen within {wall_s} s; texts {self.texts[-12:]}")

    def text(self, text: str, wall_s: float = 10.0) -> None:
        """``text`` was sent (already read, or arriving within ``wall_s``)."""
        if text not in self.texts:
            self.until(lambda m: m.get_type() == "STATUSTEXT" and m.text == text, wall_s)

    def for_sim(self, sim_s: float, every=None, period_s: float = 0.1, wall_s: float = 120.0) -> None:
        """Read for ``sim_s`` of the vehicle's time (from its latest report: one is read
        first when none has been seen)."""
        if self.t_ms == 0:
            self.until(lambda m: self.t_ms > 0, wall_s, every, period_s)
        end_ms = self.t_ms + sim_s * 1000.0
        try:
            self.until(lambda m: self.t_ms >= end_ms, wall_s, every, period_s)
        except SitlTimeout:
            raise SitlTimeout(f"{sim_s} s of simulation did not pass within {wall_s} s") from None


def heartbeat(sitl) -> None:
    sitl.mav.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)


def mode_is(number: int):
    return lambda m: m.get_type() == "HEARTBEAT" and m.get_srcComponent() == 1 and m.custom_mode == number


def fly(sitl, alt_m: float = 10.0) -> None:
    sitl.wait_heartbeat()
    sitl.set_mode("GUIDED")
    sitl.arm()
    sitl.takeoff(alt_m)
    sitl.wait_altitude(alt_m, tolerance=0.5)


# -- 1. GCS failsafe at a speed-up ------------------------------------------------------------
def test_gcs_failsafe_at_speedup_10_follows_fs_gcs_timeout_of_simulated_time():
    """Autotest style at --speedup 10, FS_GCS_TIMEOUT=5: heartbeats once per simulated second
    (10 a wall second), then silence: RTL 5-8 s of simulated time after the last one (was
    ~55 s: the timeout counted in wall seconds and again in simulated seconds)."""
    with sitl_instance(speedup=SPEEDUP, params={"FS_GCS_ENABLE": 1, "FS_GCS_TIMEOUT": 5,
                                                **NO_BATTERY_ACTION}) as sitl:
        fly(sitl)
        w = Watch(sitl)
        w.for_sim(20.0, every=lambda: heartbeat(sitl), period_s=0.1)
        assert set(w.modes) == {Mode.GUIDED}, w.texts
        heartbeat(sitl)
        t_last_ms = w.t_ms                     # the last heartbeat arrives at or after this
        w.until(mode_is(Mode.RTL), wall_s=5.0)
        delay_s = (w.t_ms - t_last_ms) / 1000.0
        assert 4.7 <= delay_s <= 8.0, delay_s
        assert "GCS Failsafe" in w.texts


def _beat_wall_clock(sitl, stop: threading.Event, sent: list) -> None:
    while not stop.is_set():
        heartbeat(sitl)
        sent.append(time.monotonic())
        stop.wait(1.0)


@pytest.mark.parametrize("speedup", [SPEEDUP, 0.0], ids=["speedup10", "max"])
def test_no_gcs_failsafe_in_five_simulated_minutes_of_wall_clock_heartbeats(speedup):
    """A GCS beating 1 Hz of wall time (QGroundControl, MAVProxy) at --speedup 10 and max:
    10 or hundreds of simulated seconds between its heartbeats, yet no failsafe in 5
    simulated minutes; silent, it is lost FS_GCS_TIMEOUT (5 s) of wall time later."""
    stop = threading.Event()
    with sitl_instance(speedup=speedup, params={"FS_GCS_ENABLE": 1, "FS_GCS_TIMEOUT": 5,
                                                **NO_BATTERY_ACTION}) as sitl:
        try:
            fly(sitl)
            sent: list[float] = []
            beat = threading.Thread(target=_beat_wall_clock, args=(sitl, stop, sent), daemon=True)
            beat.start()
            w = Watch(sitl)
            w.for_sim(300.0, wall_s=90.0)
            assert w.modes and set(w.modes) == {Mode.GUIDED}, w.texts
            assert not any("GCS" in t for t in w.texts), w.texts
            stop.set()
            beat.join()
            w.until(mode_is(Mode.RTL), wall_s=15.0)
            assert 5.0 <= time.monotonic() - sent[-1] <= 8.0
            assert "GCS Failsafe" in w.texts
        finally:
            stop.set()


# -- 2. BATTERY_STATUS after the battery failsafes ---------------------------------------------
BATT_TEXT = re.compile(r"^Battery 1 is (low|critical) \d+\.\d\dV used \d+ mAh$")


def test_battery_failsafes_report_charge_state_low_then_critical():
    with sitl_instance(speedup=SPEEDUP, params={"BATT_LOW_TIMER": 1}) as sitl:
        fly(sitl)
        w = Watch(sitl)
        ok = w.until(lambda m: m.get_type() == "BATTERY_STATUS", 10.0)
        assert ok.charge_state == M.MAV_BATTERY_CHARGE_STATE_OK
        volt = w.until(lambda m: m.get_type() == "SYS_STATUS", 10.0).voltage_battery / 1000.0
        sitl.set_param("BATT_LOW_VOLT", volt + 0.5)
        w.until(mode_is(Mode.RTL), 10.0)
        assert "Battery Failsafe" in w.texts
        low = w.until(lambda m: m.get_type() == "BATTERY_STATUS", 10.0)
        assert low.charge_state == M.MAV_BATTERY_CHARGE_STATE_LOW
        sys_status = w.until(lambda m: m.get_type() == "SYS_STATUS", 10.0)
        assert not sys_status.onboard_control_sensors_health & M.MAV_SYS_STATUS_SENSOR_BATTERY
        # the pack voltage in the first cell, as ArduPilot's analog monitor: SYS_STATUS agrees
        assert abs(low.voltages[0] - sys_status.voltage_battery) < 200 and low.voltages[1] == 65535
        assert low.battery_remaining == sys_status.battery_remaining
        sitl.set_param("BATT_CRT_VOLT", volt + 0.5)
        w.until(mode_is(Mode.LAND), 10.0)
        crit = w.until(lambda m: m.get_type() == "BATTERY_STATUS", 10.0)
        assert crit.charge_state == M.MAV_BATTERY_CHARGE_STATE_CRITICAL
        texts = [t for t in w.texts if t.startswith("Battery 1 is")]
        assert len(texts) == 2 and all(BATT_TEXT.match(t) for t in texts), texts
        assert w.texts.count("Battery Failsafe") == 2


# -- 3. ArduPilot's words for arming, mode and estimator messages --------------------------------
def test_arming_prearm_mode_and_ekf_texts_are_arducopters():
    with sitl_instance(speedup=SPEEDUP, params={"SIM_GPS_DISABLE": 1}) as sitl:
        sitl.wait_heartbeat()
        w = Watch(sitl)
        ack = sitl.command(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, Mode.GUIDED)
        assert ack.result == M.MAV_RESULT_FAILED
        w.text("Mode change to GUIDED failed: requires position")
        ack = sitl.command(M.MAV_CMD_RUN_PREARM_CHECKS)
        assert ack.result == M.MAV_RESULT_ACCEPTED
        w.text("PreArm: GPS 1: Bad fix")
        assert sitl.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == M.MAV_RESULT_FAILED
        w.text("Arm: GPS 1: Bad fix")
        sitl.set_param("SIM_GPS_DISABLE", 0)
        fly(sitl)
        sitl.set_param("SIM_GPS_DISABLE", 1)                 # position lost in GUIDED: land
        w.until(mode_is(Mode.LAND), 20.0)
        w.text("EKF Failsafe: changed to LAND Mode")
        w.text("Disarming motors", 120.0)
        assert "EKF Failsafe Cleared" not in w.texts           # the GPS is still off


# -- 4. GUIDED targets outside the fence ------------------------------------------------------
def _target_local(sitl, n: float, e: float, d: float) -> None:
    sitl.mav.mav.set_position_target_local_ned_send(0, sitl.mav.target_system, 1, M.MAV_FRAME_LOCAL_NED,
                                                    0b110111111000, n, e, d, 0, 0, 0, 0, 0, 0, 0, 0)


def test_guided_target_outside_the_fence_is_refused_and_the_previous_kept():
    """FENCE_ENABLE with a 60 m circle and 30 m ceiling: SET_POSITION_TARGET beyond it is
    ignored (no reply, as ArduCopter's set_destination refusal), DO_REPOSITION beyond it
    answers FAILED; the vehicle keeps its previous target and never breaches."""
    params = {"FENCE_ENABLE": 1, "FENCE_TYPE": 3, "FENCE_RADIUS": 60, "FENCE_ALT_MAX": 30}
    with sitl_instance(speedup=SPEEDUP, params=params) as sitl:
        fly(sitl)
        w = Watch(sitl)
        here = w.until(lambda m: m.get_type() == "LOCAL_POSITION_NED", 5.0)
        n0, e0, d0 = here.x, here.y, here.z
        _target_local(sitl, n0 + 20.0, e0, d0)                     # inside: flown
        w.until(lambda m: m.get_type() == "LOCAL_POSITION_NED" and abs(m.x - (n0 + 20.0)) < 1.0, 30.0)
        _target_local(sitl, n0 + 120.0, e0, d0)                    # 120 m out: refused
        _target_local(sitl, n0 + 20.0, e0, d0 - 30.0)              # 40 m up: refused
        pos = w.until(lambda m: m.get_type() == "GLOBAL_POSITION_INT", 5.0)
        sitl.mav.mav.command_int_send(sitl.mav.target_system, 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                      M.MAV_CMD_DO_REPOSITION, 0, 0, -1, 0, 0, 0,
                                      pos.lat + 15000, pos.lon, 10.0)               # 167 m north
        ack = w.until(lambda m: m.get_type() == "COMMAND_ACK" and m.command == M.MAV_CMD_DO_REPOSITION, 5.0)
        assert ack.result == M.MAV_RESULT_FAILED
        w.for_sim(15.0)
        target = w.until(lambda m: m.get_type() == "POSITION_TARGET_LOCAL_NED", 5.0)
        assert abs(target.x - (n0 + 20.0)) < 1.0 and abs(target.z - d0) < 1.0, target
        now = w.until(lambda m: m.get_type() == "LOCAL_POSITION_NED", 5.0)
        assert abs(now.x - (n0 + 20.0)) < 2.0 and abs(now.z - d0) < 1.0
        assert set(w.modes) == {Mode.GUIDED}
        assert not any("fence" in t.lower() for t in w.texts), w.texts


# -- 5. RC failsafe after RC_FS_TIMEOUT; SIM_RC_FAIL 1 and 2 -------------------------------------
def test_rc_failsafe_waits_rc_fs_timeout_of_lost_pulses():
    with sitl_instance(speedup=SPEEDUP) as sitl:
        fly(sitl)
        w = Watch(sitl)
        w.for_sim(1.0)
        sitl.set_param("SIM_RC_FAIL", 1)                          # no pulses from now
        t0_ms = w.t_ms
        w.until(mode_is(Mode.RTL), 10.0)
        delay_s = (w.t_ms - t0_ms) / 1000.0
        assert 0.8 <= delay_s <= 1.6, delay_s                     # RC_FS_TIMEOUT = 1 s
        assert "Radio Failsafe" in w.texts
        sitl.set_param("SIM_RC_FAIL", 0)
        w.text("Radio Failsafe Cleared")
        sitl.set_param("SIM_RC_FAIL", 2)                          # neutral, throttle 950 us
        rc = w.until(lambda m: m.get_type() == "RC_CHANNELS" and m.chan3_raw == 950, 5.0)
        assert (rc.chan1_raw, rc.chan2_raw, rc.chan4_raw) == (1500, 1500, 1500)
        w.for_sim(1.0)                                           # three low frames: at once
        assert w.texts.count("Radio Failsafe") == 2, w.texts


# -- 6. reboot ---------------------------------------------------------------------------------
def test_reboot_rebuilds_the_autopilot_from_saved_parameters_and_comes_back():
    with sitl_instance(speedup=SPEEDUP) as sitl:
        sitl.wait_heartbeat()
        sitl.set_mode("GUIDED")
        sitl.arm()
        ack = sitl.command(M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1)
        assert ack.result == M.MAV_RESULT_FAILED                   # armed: refused
        assert sitl.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 0).result == M.MAV_RESULT_ACCEPTED
        assert sitl.command(M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 2).result == M.MAV_RESULT_UNSUPPORTED
        assert sitl.upload_mission(SQUARE) == M.MAV_MISSION_ACCEPTED
        assert sitl.set_param("RTL_ALT", 2500) == 2500
        assert sitl.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE, -1).result == 0
        boots = sitl.get_param("STAT_BOOTCNT")
        w = Watch(sitl)
        before = w.until(lambda m: m.get_type() == "SIMSTATE", 5.0)
        t_before_ms = w.until(lambda m: m.get_type() == "SYSTEM_TIME", 5.0).time_boot_ms
        assert sitl.command(M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1).result == M.MAV_RESULT_ACCEPTED
        back = w.until(mode_is(Mode.STABILIZE), 30.0)              # the first heartbeat after boot
        for text in ("Initialising ArduPilot", "ArduCopter V4.5.7 (skyloop)", "Frame: QUAD/X",
                     "ArduPilot Ready"):
            assert text in w.texts, w.texts
        assert not back.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
        first = w.until(lambda m: m.get_type() == "SYSTEM_TIME", 5.0)
        # millis() from zero at the reboot, nothing sent for the 2 s the flight controller took
        assert 1900 <= first.time_boot_ms <= 3200 < t_before_ms, (first.time_boot_ms, t_before_ms)
        assert sitl.get_param("STAT_BOOTCNT") == boots + 1
        assert sitl.get_param("RTL_ALT") == 2500                   # saved parameters
        w.until(lambda m: m.get_type() == "ATTITUDE", 5.0)         # default stream rates again
        after = w.until(lambda m: m.get_type() == "SIMSTATE", 5.0)
        assert (abs(after.lat - before.lat), abs(after.lng - before.lng)) < (20, 20)   # ~2 mm
        sitl.mav.mav.mission_request_list_send(sitl.mav.target_system, 1, M.MAV_MISSION_TYPE_MISSION)
        assert w.until(lambda m: m.get_type() == "MISSION_COUNT", 5.0).count == 7   # stored mission
        fly(sitl, 5.0)                                             # the new autopilot flies
        sitl.set_mode("LAND")
        sitl.wait_disarmed()
        sitl.reboot()                                              # the helper: autotest's reboot_sitl
        assert sitl.get_param("STAT_BOOTCNT") == boots + 2


def test_reboot_is_an_event_in_the_same_log_and_resimulates_exactly(tmp_path):
    """`skyloop run --log`: a reboot from a client is one ``reboot`` event in the run's own
    recording (no second file), and the recording re-simulates exactly through it."""
    import json
    import subprocess
    import sys

    from tests.sitl.test_run import _skyloop, _stop
    from tools.logs.reader import FlightLog

    conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=255)
    port = conn.port.getsockname()[1]
    log = tmp_path / "reboot.mcap"
    proc = _skyloop(["--speedup", "5", "--duration", "25", "--no-default-outs", "--out", f"udp:127.0.0.1:{port}",
                     "--udp-in", "0", "--tcp", "0", "--wipe", "--seed", "4", "--log", str(log)], tmp_path)
    try:
        from sitl.testing import SitlClient
        s = SitlClient(conn, server=None)
        s.wait_heartbeat(timeout=60)
        s.recv("GLOBAL_POSITION_INT", 30, lambda m: m.lat != 0)   # an EKF origin before the reboot
        s.set_param("RTL_ALT", 2000)
        s.reboot()
        assert s.get_param("RTL_ALT") == 2000 and s.get_param("STAT_BOOTCNT") == 2
        out, _ = proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:
            out = _stop(proc)
        conn.close()
    assert proc.returncode == 0, out
    assert sorted(p.name for p in tmp_path.glob("*.mcap")) == ["reboot.mcap"]
    events = FlightLog(log).json("/events")
    reboots = [e for e in events if e["kind"] == "reboot"]
    assert len(reboots) == 1 and reboots[0]["data"]["boot_count"] == 2, reboots
    origins = [e for e in events if "origin set" in e.get("text", "")]
    assert len(origins) == 2 and origins[0]["t_us"] < reboots[0]["t_us"] < origins[1]["t_us"]
    res = subprocess.run([sys.executable, "-m", "skyloop", "replay", str(log), "--resim", "--json"],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    result = json.loads(res.stdout)
    assert result["match"] is True and result["compared"] >= 2000, result
