"""The MAVLink personality of a plane, driven as ArduPilot's autotest drives ArduPlane SITL:
a pymavlink client over real UDP sockets against `skyloop run --vehicle aerosonde`."""
import time
from pathlib import Path

from pymavlink import mavutil

from sitl.missionfile import load_mission
from sitl.testing import sitl_instance

M = mavutil.mavlink
CIRCUIT = Path(__file__).resolve().parents[2] / "missions" / "plane_circuit.waypoints"
ARSPD_RATIO = 1.9936                    # ArduPlane's default (dp = EAS^2 / ratio)


def _param_names(s) -> set[str]:
    s.mav.mav.param_request_list_send(s.mav.target_system, s.mav.target_component)
    names, count = set(), None
    while count is None or len(names) < count:
        msg = s.recv("PARAM_VALUE", 10)
        names.add(msg.param_id)
        count = msg.param_count
    return names


def test_plane_heartbeat_modes_and_parameter_table():
    with sitl_instance("aerosonde", speedup=5) as s:
        hb = s.wait_heartbeat(timeout=60)
        assert hb.type == M.MAV_TYPE_FIXED_WING and hb.autopilot == M.MAV_AUTOPILOT_ARDUPILOTMEGA
        assert hb.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        mapping = s.mav.mode_mapping()          # pymavlink's ArduPlane names, from the heartbeat
        assert mapping["FBWA"] == 5 and mapping["AUTO"] == 10 and mapping["TAKEOFF"] == 13
        hb = s.recv("HEARTBEAT", 10, lambda m: m.get_srcComponent() == 1)
        assert mavutil.mode_string_v10(hb) == "MANUAL"
        # MANUAL: manual input, no stabilisation; FBWA: stabilised; LOITER: guided
        assert not hb.base_mode & M.MAV_MODE_FLAG_STABILIZE_ENABLED
        # ArduPlane sends no NAV_CONTROLLER_OUTPUT in MANUAL (it does in the other modes, below)
        types = set()
        for _ in range(150):
            msg = s.mav.recv_match(blocking=True, timeout=1)
            types.add(msg.get_type() if msg is not None else None)
        assert "VFR_HUD" in types and "NAV_CONTROLLER_OUTPUT" not in types
        # MAV_CMD_DO_SET_MODE with a plane number (refused until the position estimate)
        s.set_mode("LOITER", timeout=120)
        hb = s.recv("HEARTBEAT", 10, lambda m: m.get_srcComponent() == 1 and m.custom_mode == 12)
        assert mavutil.mode_string_v10(hb) == "LOITER" and hb.base_mode & M.MAV_MODE_FLAG_GUIDED_ENABLED
        assert s.server.sim.autopilot.mode.name == "LOITER"
        # SET_MODE (the message) with a plane number
        s.mav.mav.set_mode_send(s.mav.target_system, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mapping["FBWA"])
        hb = s.recv("HEARTBEAT", 10, lambda m: m.get_srcComponent() == 1 and m.custom_mode == 5)
        assert mavutil.mode_string_v10(hb) == "FBWA" and hb.base_mode & M.MAV_MODE_FLAG_STABILIZE_ENABLED
        assert not hb.base_mode & M.MAV_MODE_FLAG_GUIDED_ENABLED
        # bad input keeps the mode: a number ArduPlane does not have (ArduCopter's LAND 9,
        # AUTO 3), a NAV_LAND command (ArduPlane has no LAND mode)
        for number in (9, 3):
            ack = s.command(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, number)
            assert ack.result == M.MAV_RESULT_FAILED
        assert s.command(M.MAV_CMD_NAV_LAND).result == M.MAV_RESULT_UNSUPPORTED
        assert s.server.sim.autopilot.mode.name == "FBWA"
        # DO_CHANGE_SPEED: an airspeed within AIRSPEED_MIN..MAX, else FAILED and a STATUSTEXT
        assert s.command(M.MAV_CMD_DO_CHANGE_SPEED, 0, 24).result == M.MAV_RESULT_ACCEPTED
        assert s.server.sim.autopilot.mode_obj.speed_m_s() == 24
        assert s.command(M.MAV_CMD_DO_CHANGE_SPEED, 0, 45).result == M.MAV_RESULT_FAILED
        assert "outside AIRSPEED_MIN..MAX" in s.recv("STATUSTEXT", 5, lambda m: "Airspeed" in m.text).text
        assert s.server.sim.autopilot.mode_obj.speed_m_s() == 24
        # the plane's parameter table, not the copter's
        names = _param_names(s)
        assert {"TKOFF_ALT", "LAND_FLARE_ALT", "TECS_CLMB_MAX", "NAVL1_PERIOD", "ARSPD_RATIO",
                "RLL2SRV_TCONST", "SIM_WIND_SPD", "SYSID_THISMAV"} <= names
        assert not names & {"ATC_RAT_RLL_P", "WPNAV_SPEED", "PILOT_SPEED_UP", "FS_GCS_TIMEOUT"}
        assert s.get_param("TKOFF_ALT") == s.server.sim.autopilot.params["TKOFF_ALT"]
        assert s.set_param("TKOFF_ALT", 45) == 45
        assert s.server.sim.autopilot.params["TKOFF_ALT"] == 45
        # the copter's telemetry ids answer, with the plane's content
        seen = {}
        end = time.monotonic() + 20
        while time.monotonic() < end and not {"VFR_HUD", "SCALED_PRESSURE", "NAV_CONTROLLER_OUTPUT",
                                              "SYS_STATUS"} <= seen.keys():
            msg = s.mav.recv_match(blocking=True, timeout=1)
            if msg is not None:
                seen[msg.get_type()] = msg
        assert seen["SYS_STATUS"].onboard_control_sensors_present & M.MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE
        assert "POSITION_TARGET_LOCAL_NED" not in seen


def test_plane_mission_over_mavlink_takeoff_waypoints_landing_disarm():
    """Upload the circuit, AUTO, arm: the aircraft takes off, MISSION_ITEM_REACHED comes for
    every waypoint, it lands and disarms; VFR_HUD's airspeed is the pitot's, SCALED_PRESSURE
    its differential pressure, NAV_CONTROLLER_OUTPUT L1/TECS's state.  Lockstep at max."""
    items = load_mission(CIRCUIT)
    with sitl_instance("aerosonde", speedup=0) as s:
        hb = s.wait_heartbeat(timeout=60)
        assert hb.type == M.MAV_TYPE_FIXED_WING
        assert s.upload_mission(items) == M.MAV_MISSION_ACCEPTED
        assert s.server.sim.autopilot.mission.count == len(items)
        s.set_mode("AUTO", timeout=120)
        s.arm(timeout=180)
        ap = s.server.sim.autopilot
        reached, texts, hud_max, modes = [], [], 0.0, set()
        pairs, nav_flying, in_air = [], [], False
        disarmed = False
        end = time.monotonic() + 600
        while time.monotonic() < end and not disarmed:
            msg = s.mav.recv_match(blocking=True, timeout=1)
            if msg is None:
                continue
            t = msg.get_type()
            if t == "MISSION_ITEM_REACHED":
                reached.append(msg.seq)
            elif t == "STATUSTEXT":
                texts.append(msg.text)
            elif t == "VFR_HUD":
                hud_max = max(hud_max, msg.airspeed)
                last_hud = msg.airspeed
            elif t == "SCALED_PRESSURE" and hud_max > 15:
                pairs.append((msg.press_diff * 100.0, last_hud))
            elif t == "NAV_CONTROLLER_OUTPUT" and in_air:
                nav_flying.append(msg)
            elif t == "EXTENDED_SYS_STATE":
                in_air = in_air or msg.landed_state == M.MAV_LANDED_STATE_IN_AIR
            elif t == "HEARTBEAT" and msg.get_srcComponent() == 1:
                modes.add(msg.custom_mode)
                disarmed = in_air and not msg.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
        assert disarmed, f"no disarm after the landing (reached {reached}, texts {texts[-8:]})"
        nav_seqs = [i.seq for i in items[1:] if i.command in (16, 18, 21, 22)]
        assert set(nav_seqs) - {9} <= set(reached), (nav_seqs, reached)
        # the nav items in order (a do item is reached when it completes, just after the nav
        # item before it starts, as ArduPlane's verify_command_callback says it)
        nav_reached = [q for q in reached if q in nav_seqs]
        assert nav_reached == sorted(nav_reached)
        assert modes == {10}                          # AUTO from arming to the disarm
        assert 18.0 < hud_max < 35.0                  # the aerosonde's cruise, from the pitot
        # the pitot's differential pressure is the airspeed's: dp = EAS^2 / ARSPD_RATIO
        flying = [(dp, v) for dp, v in pairs if v > 15]
        assert len(flying) > 20
        for dp, v in flying[5:]:
            assert abs(dp - v * v / ARSPD_RATIO) < 0.25 * v * v / ARSPD_RATIO + 5.0, (dp, v)
        # L1 flies the legs: the target bearing and waypoint distance change, the
        # cross-track error is small most of the time, the altitude error bounded
        assert len({m.target_bearing for m in nav_flying}) > 10
        assert max(m.wp_dist for m in nav_flying) > 200
        xt = sorted(abs(m.xtrack_error) for m in nav_flying)
        assert xt[len(xt) // 2] < 15.0
        assert max(abs(m.alt_error) for m in nav_flying) < 40.0
        assert ap.landed and not ap.armed


def _pump_with_heartbeats(s, seconds: float) -> list[str]:
    """Read for ``seconds`` of wall time, a GCS heartbeat every simulated second (as
    autotest's, paced on the vehicle's time); the STATUSTEXTs.  ``s.last_hb_s``: the
    vehicle's time of the last heartbeat sent."""
    out, end, last_hb = [], time.monotonic() + seconds, -1e9
    ap = s.server.sim.autopilot
    while time.monotonic() < end:
        if ap.time_s - last_hb >= 1.0:
            s.send_heartbeat()
            last_hb = s.last_hb_s = ap.time_s
        msg = s.mav.recv_match(blocking=True, timeout=0.1)
        if msg is not None and msg.get_type() == "STATUSTEXT":
            out.append(msg.text)
    return out


def test_plane_gcs_heartbeat_loss_returns_and_recovers_over_mavlink():
    """FS_GCS_ENABL 1: a pymavlink GCS sends heartbeats while the aircraft climbs in TAKEOFF
    and loiters; it stops: "GCS Failsafe On: RTL" and the HEARTBEAT says RTL (custom mode
    11) and MAV_STATE_CRITICAL; it sends again: "GCS Failsafe Off", RTL kept.  Lockstep at
    max, the heartbeats paced on simulation time, so their silence is counted in it
    (sitl.mavlink.presence)."""
    with sitl_instance("aerosonde", speedup=0, params={"FS_GCS_ENABL": 1}) as s:
        s.wait_heartbeat(timeout=60)
        s.send_heartbeat()
        s.set_mode("TAKEOFF", timeout=120)
        s.arm(timeout=180)
        ap = s.server.sim.autopilot
        end = time.monotonic() + 120
        while time.monotonic() < end and not (not ap.landed and ap.altitude_above_home_m > 40.0):
            _pump_with_heartbeats(s, 0.5)
        assert ap.altitude_above_home_m > 40.0
        s.set_mode("LOITER")
        texts = _pump_with_heartbeats(s, 2.0)
        assert not [t for t in texts if "Failsafe" in t] and ap.mode.name == "LOITER"
        msg = s.wait_statustext("GCS Failsafe On", timeout=30)
        assert msg.text == "GCS Failsafe On: RTL"
        assert ap.time_s - s.last_hb_s >= ap.params["FS_LONG_TIMEOUT"]
        hb = s.recv("HEARTBEAT", 10, lambda m: m.get_srcComponent() == 1 and m.custom_mode == 11)
        assert hb.system_status == M.MAV_STATE_CRITICAL
        texts = _pump_with_heartbeats(s, 2.0)
        assert "GCS Failsafe Off" in texts
        hb = s.recv("HEARTBEAT", 10, lambda m: m.get_srcComponent() == 1)
        assert hb.custom_mode == 11 and hb.system_status == M.MAV_STATE_ACTIVE


def test_plane_guided_targets_over_mavlink():
    """A plane's GUIDED takes a location (ArduPlane: a loiter there): DO_REPOSITION and
    SET_POSITION_TARGET_GLOBAL_INT move the loiter; a velocity-only target and
    SET_ATTITUDE_TARGET are refused with a STATUSTEXT, CONDITION_YAW is UNSUPPORTED --
    none of them an error in the loop's handlers (they were AttributeErrors: the copter's
    goto / set_velocity / set_yaw, ATC_RATE_Y_MAX)."""
    with sitl_instance("aerosonde", speedup=0) as s:
        s.wait_heartbeat(timeout=60)
        s.set_mode("GUIDED", timeout=120)                 # once the position is known
        ap = s.server.sim.autopilot
        home = ap.location
        s.mav.mav.command_int_send(s.mav.target_system, 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                   M.MAV_CMD_DO_REPOSITION, 0, 0, -1, M.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE,
                                   0, 0, int((home.lat_deg + 0.002) * 1e7), int(home.lon_deg * 1e7), 60.0)
        ack = s.recv("COMMAND_ACK", 5, lambda m: m.command == M.MAV_CMD_DO_REPOSITION)
        assert ack.result == M.MAV_RESULT_ACCEPTED
        task = ap.mode_obj.task
        assert abs(task.centre[0] - ap.position_ned[0] - 0.002 * 111_320) < 5
        assert abs(task.height_m - ap.home_height_m - 60.0) < 1.0
        s.mav.mav.set_position_target_global_int_send(
            0, s.mav.target_system, 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 0b110111111000,
            int(home.lat_deg * 1e7), int((home.lon_deg + 0.002) * 1e7), 80.0, 0, 0, 0, 0, 0, 0, 0, 0)
        s.pump(0.5)
        task = ap.mode_obj.task
        assert abs(task.centre[1] - ap.position_ned[1] - 0.002 * 111_320 * 0.8153) < 5
        assert abs(task.height_m - ap.home_height_m - 80.0) < 1.0
        s.mav.mav.set_position_target_local_ned_send(0, s.mav.target_system, 1, M.MAV_FRAME_LOCAL_NED,
                                                     0b110111000111, 0, 0, 0, 5.0, 0, 0, 0, 0, 0, 0, 0)
        assert s.wait_statustext("Guided target refused").text == "Guided target refused: a plane needs a position"
        s.mav.mav.set_attitude_target_send(0, s.mav.target_system, 1, 0, [1, 0, 0, 0], 0, 0, 0, 0.5)
        s.wait_statustext("SET_ATTITUDE_TARGET: unsupported on a plane")
        assert s.command(M.MAV_CMD_CONDITION_YAW, 90, 0, 1, 0).result == M.MAV_RESULT_UNSUPPORTED
        assert ap.mode_obj.task is task and s.server.stats["handler_errors"] == 0
