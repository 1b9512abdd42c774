"""The shipped QGroundControl plans over MAVLink, on real sockets: uploaded by pymavlink
(mission, fence and rally) and by MAVProxy (the real ``mavproxy.py``, as a ground station
saves a plan to WPL and loads it), then downloaded -- exactly what was sent comes back;
an item ArduPilot refuses gets MAV_MISSION_UNSUPPORTED naming its sequence and the
previous mission stays; the camera and gimbal report themselves as ArduPilot's do."""
import math
import re
import struct
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as M

from autopilot.mission import MissionItem, xy_is_latlon
from sitl.missionfile import load_mission, load_plan, save_mission
from sitl.testing import free_udp_port, sitl_instance, sitl_server
from tests.paths import MISSIONS
from tests.sitl.test_mavproxy import MavProxy

PLANS = [MISSIONS / "survey.plan", MISSIONS / "structure_scan.plan"]
UPLOAD_SPEEDUP = 1.0


def f32(v: float) -> float:
    return struct.unpack("<f", struct.pack("<f", v))[0]


def as_sent(item: MissionItem, to_int=round) -> tuple:
    """What MISSION_ITEM_INT carries of an item: float32 params and altitude, degE7 (or
    plain integer) x/y made with ``to_int`` (pymavlink here rounds, MAVProxy truncates)."""
    scale = 1e7 if xy_is_latlon(item.command) else 1.0
    return (item.seq, item.command, item.frame, f32(item.param1), f32(item.param2), f32(item.param3),
            f32(item.param4), int(to_int(item.x * scale)), int(to_int(item.y * scale)), f32(item.z),
            item.autocontinue)


@pytest.mark.parametrize("path", PLANS, ids=[p.stem for p in PLANS])
def test_pymavlink_uploads_a_plan_and_downloads_it_unchanged(path):
    plan = load_plan(path)
    with sitl_instance(speedup=5) as sitl:
        sitl.wait_heartbeat()
        acks = sitl.upload_plan(path)
        expected = {"mission": M.MAV_MISSION_ACCEPTED, "fence": M.MAV_MISSION_ACCEPTED}
        if plan.rally:
            expected["rally"] = M.MAV_MISSION_ACCEPTED
        assert acks == expected
        for kind, items in (("mission", plan.mission), ("fence", plan.fence), ("rally", plan.rally)):
            mt = {"mission": M.MAV_MISSION_TYPE_MISSION, "fence": M.MAV_MISSION_TYPE_FENCE,
                  "rally": M.MAV_MISSION_TYPE_RALLY}[kind]
            back = sitl.download_mission(mt)
            sent = [as_sent(it) for it in items]
            if kind == "mission":        # seq 0 reads back as the vehicle's home, as ArduPilot's
                sent, back = sent[1:], back[1:]
            assert [as_sent(it) for it in back] == sent, kind
        assert sitl.server.stats["handler_errors"] == 0


def test_an_item_arducopter_refuses_gets_unsupported_with_its_seq_and_the_mission_stays():
    plan = load_plan(PLANS[1])
    with sitl_instance(speedup=5) as sitl:
        sitl.wait_heartbeat()
        assert sitl.upload_mission(plan.mission) == M.MAV_MISSION_ACCEPTED
        bad = plan.mission[:5] + [MissionItem(5, 198, 2, param1=3)]    # DO_SET_ROI_SYSID: not a mission item
        texts = []
        sitl.mav.message_hooks.append(lambda _, m: texts.append(m.text) if m.get_type() == "STATUSTEXT" else None)
        assert sitl.upload_mission(bad) == M.MAV_MISSION_UNSUPPORTED
        sitl.pump(0.5)
        assert re.search(r"Mission upload failed: item 5: unsupported command 198", "".join(texts)), texts
        back = sitl.download_mission()
        assert [as_sent(it) for it in back[1:]] == [as_sent(it) for it in plan.mission[1:]]


def _mavproxy_items(lines: list[str], mark: int, count: int) -> list[tuple]:
    """The items MAVProxy's ``wp list`` prints: command, frame, x, y, z, params."""
    pattern = re.compile(r"^(\d+) (\d+) (-?[\d.]+) (-?[\d.]+) (-?[\d.]+) p1=(-?[\d.]+) p2=(-?[\d.]+) "
                         r"p3=(-?[\d.]+) p4=(-?[\d.]+) cur=\d+ auto=(\d+)$")
    got = [m.groups() for m in (pattern.match(ln.strip()) for ln in lines[mark:]) if m]
    return got[-count:]


@pytest.mark.parametrize("path", PLANS, ids=[p.stem for p in PLANS])
def test_mavproxy_loads_a_plan_saved_as_wpl_and_lists_it_back_unchanged(path, tmp_path):
    plan = load_plan(path)
    wpl = tmp_path / f"{path.stem}.waypoints"
    save_mission(wpl, plan.mission)
    port = free_udp_port()
    mp = MavProxy(port, tmp_path)
    try:
        # nothing flies here: a slow simulation keeps MAVProxy (pure Python, parsing the
        # telemetry) from lagging behind the item requests on a busy machine
        with sitl_server(port, speedup=UPLOAD_SPEEDUP) as sitl:
            mp.send("set param_ftp False")
            mp.expect("online system 1", 30)
            mp.expect(" parameters", 60)          # the parameter download first, as a user waits for it
            mark = len(mp.lines)
            mp.send(f"wp load {wpl}")
            mp.since(mark, f"Sent all {len(plan.mission)} waypoints", 90)
            mp.since(mark, "MISSION_ACK: TYPE_MISSION: ACCEPTED", 30)
            # the vehicle holds exactly what MAVProxy sent of the file (it truncates to degE7)
            sent = [as_sent(it, int) for it in load_mission(wpl)[1:]]
            stored = sitl.server.sim.autopilot.mission.items
            assert [as_sent(it) for it in stored[1:]] == sent
            mark = len(mp.lines)
            mp.send("wp list")
            mp.since(mark, f"Requesting {len(plan.mission)} waypoints", 60)
            end = time.monotonic() + 60
            while len(_mavproxy_items(mp.lines, mark, len(plan.mission))) < len(plan.mission):
                assert time.monotonic() < end, "\n".join(mp.lines[mark:])
                time.sleep(0.1)
            listed = _mavproxy_items(mp.lines, mark, len(plan.mission))
            for it, row in zip(plan.mission[1:], listed[1:]):
                cmd, frame, x, y, z, p1, p2, p3, p4, auto = row
                assert (int(cmd), int(frame), int(auto)) == (it.command, it.frame, it.autocontinue)
                assert float(x) == pytest.approx(it.x, abs=1e-7) and float(y) == pytest.approx(it.y, abs=1e-7)
                assert float(z) == pytest.approx(it.z, abs=1e-5)
                for got, want in zip((p1, p2, p3, p4), (it.param1, it.param2, it.param3, it.param4)):
                    assert float(got) == pytest.approx(want, abs=0.051)      # printed with one decimal
            assert sitl.server.stats["handler_errors"] == 0
    finally:
        mp.close()


def test_camera_feedback_trigger_and_gimbal_status_over_mavlink():
    with sitl_instance(speedup=10) as sitl:
        sitl.wait_heartbeat()
        sitl.set_mode("GUIDED")
        sitl.arm()
        sitl.takeoff(10)
        sitl.wait_altitude(10, tolerance=1.0)
        ack = sitl.command(M.MAV_CMD_DO_MOUNT_CONTROL, -60, 0, 0, 0, 0, 0, M.MAV_MOUNT_MODE_MAVLINK_TARGETING)
        assert ack.result == M.MAV_RESULT_ACCEPTED
        sitl.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_GIMBAL_DEVICE_ATTITUDE_STATUS, 100_000)
        sitl.pump(1.0)
        status = sitl.recv("GIMBAL_DEVICE_ATTITUDE_STATUS", 5)
        w, x, y, z = status.q
        pitch = math.degrees(math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x)))))
        assert abs(pitch + 60) < 3 and status.gimbal_device_id == 1
        assert status.flags & M.GIMBAL_DEVICE_FLAGS_YAW_IN_VEHICLE_FRAME
        assert sitl.command(M.MAV_CMD_DO_DIGICAM_CONTROL, 0, 0, 0, 0, 1, 0, 0).result == M.MAV_RESULT_ACCEPTED
        fb = sitl.recv("CAMERA_FEEDBACK", 5)
        trig = sitl.recv("CAMERA_TRIGGER", 5)
        loc = sitl.server.sim.autopilot.location
        assert fb.img_idx == 1 == trig.seq and fb.flags == M.CAMERA_FEEDBACK_PHOTO
        assert abs(fb.lat / 1e7 - loc.lat_deg) < 2e-5 and abs(fb.alt_rel - 10.0) < 1.5
        # the camera records each photo's truth beside this estimate
        photo = sitl.server.sim.devices.photos[0]
        assert photo.index == 1 and abs(math.degrees(photo.true_camera_euler_rad[1]) + 60) < 3
        assert sitl.command(M.MAV_CMD_DO_SET_CAM_TRIGG_INTERVAL, 1000).result == M.MAV_RESULT_UNSUPPORTED
        time.sleep(0.1)
