"""A real pymavlink client against a running SITL (real UDP sockets)."""
from pymavlink import mavutil

from autopilot.mission import MissionItem
from sitl.testing import sitl_instance
from tests.paths import SQUARE

M = mavutil.mavlink


def test_heartbeat_identity_and_streams():
    with sitl_instance(speedup=5) as s:
        hb = s.wait_heartbeat(timeout=30)
        assert hb.type == M.MAV_TYPE_QUADROTOR and hb.autopilot == M.MAV_AUTOPILOT_ARDUPILOTMEGA
        assert hb.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        seen = set()
        for _ in range(300):
            msg = s.mav.recv_match(blocking=True, timeout=1)
            if msg is not None:
                seen.add(msg.get_type())
        assert {"SYS_STATUS", "ATTITUDE", "GLOBAL_POSITION_INT", "GPS_RAW_INT", "VFR_HUD",
                "BATTERY_STATUS", "EXTENDED_SYS_STATE", "MISSION_CURRENT"} <= seen


def test_parameters_list_read_set_and_refusal():
    with sitl_instance(speedup=5) as s:
        s.wait_heartbeat()
        s.mav.mav.param_request_list_send(s.mav.target_system, s.mav.target_component)
        names, count = set(), None
        while count is None or len(names) < count:
            msg = s.recv("PARAM_VALUE", 10)
            names.add(msg.param_id)
            count = msg.param_count
        assert count == len(names) > 100
        assert "ATC_RAT_RLL_P" in names and "SIM_WIND_SPD" in names
        assert s.get_param("RTL_ALT") == 1500
        assert s.set_param("RTL_ALT", 2500) == 2500
        assert s.get_param("RTL_ALT") == 2500
        # integer parameter: typed INT8, value a float cast
        s.mav.mav.param_request_read_send(s.mav.target_system, 1, b"FS_GCS_ENABLE", -1)
        pv = s.recv("PARAM_VALUE", 5, lambda m: m.param_id == "FS_GCS_ENABLE")
        assert pv.param_type == M.MAV_PARAM_TYPE_INT8 and pv.param_value == 0.0
        # bogus name: refused with a STATUSTEXT, no PARAM_VALUE
        s.mav.mav.param_set_send(s.mav.target_system, 1, b"NO_SUCH_PARAM", 1.0, M.MAV_PARAM_TYPE_REAL32)
        text = s.recv("STATUSTEXT", 5, lambda m: "NO_SUCH_PARAM" in m.text)
        assert "unknown" in text.text
        # out of range: refused, the old value reported
        assert s.set_param("ANGLE_MAX", 99999) == 3000


def test_mission_round_trip_and_out_of_sequence_refused():
    from sitl.missionfile import load_mission
    with sitl_instance(speedup=5) as s:
        s.wait_heartbeat()
        items = load_mission(SQUARE)
        assert s.upload_mission(items) == M.MAV_MISSION_ACCEPTED
        ts = s.mav.target_system
        s.mav.mav.mission_request_list_send(ts, 1, M.MAV_MISSION_TYPE_MISSION)
        count = s.recv("MISSION_COUNT", 5).count
        assert count == len(items)
        got = []
        for seq in range(count):
            s.mav.mav.mission_request_int_send(ts, 1, seq, M.MAV_MISSION_TYPE_MISSION)
            got.append(s.recv("MISSION_ITEM_INT", 5, lambda m, q=seq: m.seq == q))
        s.mav.mav.mission_ack_send(ts, 1, M.MAV_MISSION_ACCEPTED, M.MAV_MISSION_TYPE_MISSION)
        for a, b in zip(items[1:], got[1:]):
            assert (a.command, a.frame) == (b.command, b.frame)
            assert abs(a.x - b.x / 1e7) < 1e-7 and abs(a.y - b.y / 1e7) < 1e-7 and abs(a.z - b.z) < 1e-4
        # a new upload whose items come out of sequence: refused, old mission kept
        s.mav.mav.mission_count_send(ts, 1, 3, M.MAV_MISSION_TYPE_MISSION)
        req = s.recv(["MISSION_REQUEST_INT", "MISSION_REQUEST"], 5)
        assert req.seq == 0
        s.mav.mav.mission_item_int_send(ts, 1, 2, 3, 16, 0, 1, 0, 0, 0, 0, -353630000, 1491650000, 10,
                                        M.MAV_MISSION_TYPE_MISSION)
        ack = s.recv("MISSION_ACK", 5)
        assert ack.type == M.MAV_MISSION_INVALID_SEQUENCE
        assert s.server.sim.autopilot.mission.count == len(items)
        # and an unsupported command is refused with MAV_MISSION_UNSUPPORTED
        bad = items[:2] + [MissionItem(2, 31000, 3, x=-35.36, y=149.16, z=10)]
        assert s.upload_mission(bad) == M.MAV_MISSION_UNSUPPORTED
        assert s.server.sim.autopilot.mission.count == len(items)


def test_guided_takeoff_hold_land_autodisarm():
    with sitl_instance(speedup=10) as s:
        s.wait_heartbeat()
        s.set_mode("GUIDED")
        s.arm()
        s.takeoff(10)
        s.wait_altitude(10, tolerance=0.5, timeout=60)
        # hold 10 m +- 0.5 m for a while (simulation time runs 10x)
        for _ in range(30):
            gp = s.recv("GLOBAL_POSITION_INT", 5)
            assert abs(gp.relative_alt / 1000.0 - 10.0) <= 0.5
        ack = s.command(M.MAV_CMD_NAV_LAND)
        assert ack.result == M.MAV_RESULT_ACCEPTED
        s.wait_disarmed(timeout=60)


def test_auto_mission_items_reached_and_rtl_home():
    with sitl_instance(speedup=20) as s:
        s.wait_heartbeat()
        assert s.upload_mission(SQUARE) == M.MAV_MISSION_ACCEPTED
        s.set_mode("GUIDED")
        s.arm()
        s.set_mode("AUTO")
        reached = set()
        while 6 not in reached:
            msg = s.recv("MISSION_ITEM_REACHED", 120)
            reached.add(msg.seq)
        assert {1, 2, 3, 4, 5, 6} <= reached
        s.wait_disarmed(timeout=60)
        truth = s.server.sim.aircraft.position_ned
        assert (truth[0] ** 2 + truth[1] ** 2) ** 0.5 < 1.5
