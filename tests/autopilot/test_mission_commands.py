"""The mission command set (what ArduPilot's AP_Mission stores and refuses), the runner's
do/condition handlers, and the devices they drive (outputs, relays, gripper, parachute,
camera triggers, gimbal targets), on a simulation in lockstep."""
import math

import numpy as np
import pytest

from autopilot import Mode
from autopilot.io import EventKind
from autopilot.location import Location
from autopilot.mission import COMMANDS, Mission, MissionItem, item_problem, zero_unset_params
from autopilot.mission import commands as C
from autopilot.devices.mount import dcm_321, relative_euler_321
from sitl.simulation import SimConfig, Simulation
from skyloop.errors import MissionError

HOME = Location(-35.363261, 149.165230, 584.0)
HOME_ITEM = MissionItem(0, 16, 0, x=HOME.lat_deg, y=HOME.lon_deg, z=HOME.alt_m)
NAN = float("nan")


def at(seq: int, cmd: int, n: float = 20.0, e: float = 0.0, alt: float = 10.0, **kw) -> MissionItem:
    loc = HOME.moved(n, e)
    return MissionItem(seq, cmd, 3, x=loc.lat_deg, y=loc.lon_deg, z=alt, **kw)


# ------------------------------------------------------------------ what is stored
ARDUCOPTER_MISSION = [C.NAV_LOITER_TURNS, C.NAV_SPLINE_WAYPOINT, C.NAV_DELAY, C.NAV_PAYLOAD_PLACE,
                      C.NAV_GUIDED_ENABLE, C.CONDITION_YAW, C.CONDITION_DISTANCE, C.DO_SET_ROI,
                      C.DO_SET_ROI_LOCATION, C.DO_SET_ROI_NONE, C.DO_MOUNT_CONTROL,
                      C.DO_GIMBAL_MANAGER_PITCHYAW, C.DO_SET_CAM_TRIGG_DIST, C.DO_DIGICAM_CONTROL,
                      C.DO_SET_SERVO, C.DO_SET_RELAY, C.DO_REPEAT_SERVO, C.DO_REPEAT_RELAY, C.DO_GRIPPER,
                      C.DO_PARACHUTE, C.DO_FENCE_ENABLE, C.DO_LAND_START, C.DO_AUX_FUNCTION,
                      C.DO_PAUSE_CONTINUE, C.DO_GUIDED_LIMITS, C.DO_WINCH, C.IMAGE_START_CAPTURE]


@pytest.mark.parametrize("cmd", ARDUCOPTER_MISSION)
def test_arducopters_commands_are_stored(cmd):
    item = at(2, cmd) if COMMANDS[cmd].location else MissionItem(2, cmd, 2, param1=1.0)
    m = Mission()
    m.replace([HOME_ITEM, MissionItem(1, 22, z=10), item])
    assert m.items[2] == item


@pytest.mark.parametrize("cmd,why", [(31000, "unsupported command 31000"),
                                     (C.DO_SET_ROI_SYSID if hasattr(C, "DO_SET_ROI_SYSID") else 198, "unsupported"),
                                     (214, "unsupported command 214"),      # DO_SET_CAM_TRIGG_INTERVAL
                                     (176, "unsupported command 176")])     # DO_SET_MODE: not a mission item
def test_commands_arducopter_refuses_are_refused_and_the_old_mission_kept(cmd, why):
    m = Mission()
    old = [HOME_ITEM, MissionItem(1, 22, z=10), at(2, 18, param1=2, param3=10)]
    m.replace(old)
    with pytest.raises(MissionError, match=f"item 2.*{why}"):
        m.replace([HOME_ITEM, MissionItem(1, 22, z=10), MissionItem(2, cmd, 2)])
    assert m.items == old


def test_nan_and_frames_follow_sanity_check_params_and_stored_in_location():
    count = 4
    # NaN only where AP_Mission::sanity_check_params allows it; inf never
    assert item_problem(at(1, 16, param4=NAN), count) is None
    assert item_problem(at(1, C.NAV_VTOL_LAND, param3=NAN), count) is None
    assert item_problem(at(1, 18, param4=NAN), count) == ("value", "non-finite parameter")
    assert item_problem(MissionItem(1, 206, 2, param1=NAN), count) == ("value", "non-finite parameter")
    assert item_problem(at(1, 16, param4=math.inf), count) == ("value", "non-finite parameter")
    # a location command needs a global frame (MISSION is stored as absolute); others any
    assert item_problem(MissionItem(1, 18, 1, x=1, y=1, z=10), count)[0] == "frame"
    assert item_problem(MissionItem(1, 195, 1, x=1, y=1, z=10), count)[0] == "frame"
    assert item_problem(at(1, 18).__class__(1, 18, 2, x=HOME.lat_deg, y=HOME.lon_deg, z=600), count) is None
    assert item_problem(MissionItem(1, 206, 1, param1=5), count) is None
    # position checks for location commands; raw x/y (a shooting command) are not coordinates
    assert item_problem(MissionItem(1, 195, 3, x=95, y=1), count)[0] == "x"
    assert item_problem(MissionItem(1, 203, 2, x=1.0), count) is None
    assert item_problem(at(1, 16, alt=90_000.0), count)[0] == "z"
    # waypoint yaw NaN reads back 0 (ArduCopter does not store it); other values untouched
    z = zero_unset_params(at(1, 16, param4=NAN, param2=3.0))
    assert z.param4 == 0.0 and z.param2 == 3.0


# ------------------------------------------------------------------ executing, in flight
def airborne_auto(items, seconds: float = 0.0, **cfg) -> Simulation:
    sim = Simulation(SimConfig(seed=5, **cfg))
    ap = sim.autopilot
    ap.mission.replace(items)
    assert sim.wait_ready(60)
    assert ap.set_mode(Mode.GUIDED).ok and ap.arm().ok
    assert ap.set_mode(Mode.AUTO).ok
    sim.run_for(seconds)
    return sim


def texts(sim) -> list[str]:
    return [e.text for e in sim.autopilot.events if e.kind == EventKind.TEXT]


def test_stored_commands_this_vehicle_cannot_act_on_are_skipped_with_a_statustext():
    items = [HOME_ITEM, MissionItem(1, 22, z=5), MissionItem(2, C.DO_WINCH, 2, param2=1),
             MissionItem(3, C.DO_PAUSE_CONTINUE, 2), at(4, 16, alt=5), MissionItem(5, C.NAV_ALTITUDE_WAIT, 2),
             at(6, 16, n=0, alt=5)]
    sim = airborne_auto(items, 40)
    said = texts(sim)
    assert "Skipping invalid cmd #42600" in said and "Skipping invalid cmd #193" in said
    reached = {e.data["seq"] for e in sim.autopilot.events if e.kind == EventKind.ITEM_REACHED}
    assert {1, 2, 3, 4, 6} <= reached and 5 not in reached       # the nav command is skipped, not flown
    assert sim.autopilot.runner.nav_seq == 6


def test_loiter_to_alt_and_attitude_time():
    items = [HOME_ITEM, MissionItem(1, 22, z=5), at(2, C.NAV_LOITER_TO_ALT, n=15, alt=12),
             MissionItem(3, C.NAV_ATTITUDE_TIME, 2, param1=4, param2=0, param3=-8, param4=90, x=1.0),
             at(4, 16, n=0, alt=12)]
    sim = airborne_auto(items, 0)
    ap = sim.autopilot
    assert sim.run_until(lambda s: s.autopilot.runner.nav_seq == 3, 60)
    assert abs(ap.altitude_above_home_m - 12.0) < 0.3
    start, t0 = sim.truth_relative_to_autopilot(), sim.time_s
    assert sim.run_until(lambda s: s.autopilot.runner.nav_seq == 4, 10)
    assert 4.0 <= sim.time_s - t0 <= 4.1
    moved = sim.truth_relative_to_autopilot() - start
    assert moved[1] > 2.0 and moved[2] < -2.0          # pitched down facing east: east; climbing 1 m/s
    assert abs(math.degrees(sim.aircraft.euler[2]) - 90) < 10


def test_servo_relay_and_repeat_events_drive_the_outputs():
    items = [HOME_ITEM, MissionItem(1, 22, z=5), MissionItem(2, C.DO_SET_SERVO, 2, param1=10, param2=1700),
             MissionItem(3, C.DO_SET_SERVO, 2, param1=1, param2=1900),          # a motor output: refused
             MissionItem(4, C.DO_SET_RELAY, 2, param1=2, param2=1),
             MissionItem(5, C.DO_REPEAT_SERVO, 2, param1=11, param2=1200, param3=3, param4=2.0),
             at(6, 16, alt=5)]
    sim = airborne_auto(items, 0.0)
    sv = sim.autopilot.servos
    # the repeat: 1200 at once, the trim (1500) a half cycle later, 1200 again a cycle on, 3 cycles
    seen = []
    for _ in range(8 * 25):
        sim.run_for(0.04)
        seen.append((round(sim.time_s, 2), sv.pwm[10]))
    assert sv.pwm[9] == 1700 and sv.relays[2] and "ServoRelayEvent: Channel 1 is already in use" in texts(sim)
    changes = [t for (t, a), (_, b) in zip(seen, seen[1:]) if a != b]
    assert seen[0][1] == 1200 and seen[-1][1] == 1500 and len(changes) == 5
    assert np.allclose(np.diff(changes), 1.0, atol=0.05), changes


def test_gripper_release_drives_its_output_and_reports_released_after_the_servo_moves():
    cfg = {"params": {"GRIP_ENABLE": 1, "SERVO9_FUNCTION": 28}}
    items = [HOME_ITEM, MissionItem(1, 22, z=5), at(2, 19, n=0, alt=5, param1=3),
             at(3, 19, n=0, alt=5, param1=3), MissionItem(4, C.DO_GRIPPER, 2, param1=1, param2=0)]
    sim = airborne_auto(items, 1.0, **cfg)
    g = sim.autopilot.servos.gripper
    assert sim.autopilot.servos.pwm[8] == 1500 and not g.released()          # GRIP_NEUTRAL
    assert sim.run_until(lambda s: s.autopilot.servos.pwm[8] == 1100, 30)
    assert not g.released()
    sim.run_for(0.6)
    assert g.released() and "Gripper Released" in texts(sim)


def test_parachute_enable_and_release_from_the_mission():
    items = [HOME_ITEM, MissionItem(1, 22, z=15), at(2, 16, alt=15),    # the do commands start as item 2 does
             MissionItem(3, C.DO_PARACHUTE, 2, param1=2),                 # disabled: nothing
             MissionItem(4, C.DO_PARACHUTE, 2, param1=1), MissionItem(5, C.DO_PARACHUTE, 2, param1=2),
             at(6, 16, alt=15)]
    sim = airborne_auto(items, 0.5, params={"SERVO10_FUNCTION": 27})
    assert sim.autopilot.servos.pwm[9] == 1100
    assert sim.run_until(lambda s: s.autopilot.servos.parachute.released, 30)
    assert sim.autopilot.servos.pwm[9] == 1300 and texts(sim).count("Parachute: Released") == 1
    assert sim.autopilot.altitude_above_home_m >= 10.0        # CHUTE_ALT_MIN


def test_fence_enable_and_camera_commands_of_a_mission():
    items = [HOME_ITEM, MissionItem(1, 22, z=5), MissionItem(2, C.DO_FENCE_ENABLE, 2, param1=1),
             MissionItem(3, C.DO_DIGICAM_CONTROL, 2, x=1.0),
             MissionItem(4, C.IMAGE_START_CAPTURE, 2, param2=1.5, param3=4), at(5, 19, n=0, alt=5, param1=20)]
    sim = airborne_auto(items, 30)
    assert sim.autopilot.params["FENCE_ENABLE"] == 1
    shots = [e for e in sim.autopilot.events if e.kind == EventKind.CAMERA]
    # one from DIGICAM_CONTROL, four 1.5 s apart from IMAGE_START_CAPTURE
    assert [e.data["index"] for e in shots] == [1, 2, 3, 4, 5]
    gaps = np.diff([e.time_s for e in shots[1:]])
    assert np.allclose(gaps, 1.5, atol=0.021), gaps


def test_condition_distance_holds_the_do_commands_behind_it():
    """The camera starts only within 15 m of the waypoint (CONDITION_DISTANCE), and each
    photo is one CAM1_TRIGG_DIST from the last."""
    items = [HOME_ITEM, MissionItem(1, 22, z=10), at(2, 16, n=60), MissionItem(3, C.CONDITION_DISTANCE, 2, param1=15),
             MissionItem(4, C.DO_SET_CAM_TRIGG_DIST, 2, param1=3), at(5, 16, n=60, e=30)]
    sim = airborne_auto(items, 45)
    shots = [e for e in sim.autopilot.events if e.kind == EventKind.CAMERA]
    assert len(shots) >= 6
    first = shots[0].data
    target = HOME.moved(60, 0)
    assert Location(first["lat"], first["lon"], 0).distance_m(target) <= 15.0 + 0.3
    est = [Location(e.data["lat"], e.data["lon"], 0) for e in shots]
    steps = [a.distance_m(b) for a, b in zip(est, est[1:])]
    assert min(steps) >= 3.0 and max(steps) < 3.0 + 0.25, steps
    # as ArduPilot's set() without a save: the parameter (and a parameter file) keep theirs
    assert sim.autopilot.params["CAM1_TRIGG_DIST"] == 0


def test_nav_delay_holds_the_given_time():
    items = [HOME_ITEM, MissionItem(1, 22, z=8), MissionItem(2, C.NAV_DELAY, 2, param1=6), at(3, 16, alt=8)]
    sim = airborne_auto(items, 40)
    ev = {(e.kind, e.data.get("seq")): e.time_s for e in sim.autopilot.events
          if e.kind in (EventKind.MISSION_CURRENT, EventKind.ITEM_REACHED)}
    held = ev[(EventKind.ITEM_REACHED, 2)] - ev[(EventKind.MISSION_CURRENT, 2)]
    assert 6.0 <= held <= 6.1 and "Delaying 6 sec" in texts(sim)


def test_guided_enable_hands_over_until_the_guided_limit():
    items = [HOME_ITEM, MissionItem(1, 22, z=8), MissionItem(2, C.DO_GUIDED_LIMITS, 2, param1=4),
             at(3, 16, n=10, alt=8), MissionItem(4, C.NAV_GUIDED_ENABLE, 2, param1=1), at(5, 16, n=0, alt=8)]
    sim = airborne_auto(items, 0)
    ap = sim.autopilot
    assert sim.run_until(lambda s: s.autopilot.runner.nav_seq == 4, 60)
    t0 = sim.time_s
    # an external computer steers meanwhile: a guided position target 5 m east
    here = ap.position_ned
    ap.mode_obj.guided.set_position_target(here + np.array([0.0, 5.0, 0.0]))
    assert sim.run_until(lambda s: s.autopilot.runner.nav_seq == 5, 20)
    assert 4.0 <= sim.time_s - t0 <= 4.1 and "Guided limit: time" in texts(sim)
    assert ap.position_ned[1] - here[1] > 3.0


def test_pause_and_continue_stop_and_release_the_target():
    items = [HOME_ITEM, MissionItem(1, 22, z=8), at(2, 16, n=80, alt=8)]
    sim = airborne_auto(items, 0)
    ap = sim.autopilot
    assert sim.run_until(lambda s: s.autopilot.runner.nav_seq == 2 and
                         np.hypot(*s.autopilot.velocity_ned[0:2]) > 5.0, 60)
    assert ap.mode_obj.pause() and not ap.mode_obj.pause()
    sim.run_for(8)
    stopped = ap.position_ned
    sim.run_for(3)
    assert np.hypot(*(ap.position_ned - stopped)[0:2]) < 0.3 and ap.runner.nav_seq == 2
    assert ap.mode_obj.resume()
    sim.run_for(20)
    assert np.hypot(*(ap.position_ned - stopped)[0:2]) > 10.0


# ------------------------------------------------------------------ the gimbal controller
@pytest.mark.parametrize("attitude", [(0.0, 0.0, 0.0), (0.2, -0.1, 1.0), (-0.3, 0.25, -2.5)])
def test_gimbal_joint_targets_hold_the_camera_level_in_the_earth_frame(attitude):
    """A stabilised camera: vehicle attitude turned by the joint targets = the earth-frame
    target (pitch -30 deg, yaw relative 0), whatever the vehicle leans."""
    body = dcm_321(*attitude)
    camera = dcm_321(0.0, math.radians(-30), attitude[2])
    joints = relative_euler_321(body, camera)
    back = np.array(body) @ np.array(dcm_321(*joints))
    assert np.allclose(back, np.array(camera), atol=1e-9)
