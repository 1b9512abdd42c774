"""AUTO's navigation commands in flight (``skyloop fly`` in lockstep, truth sampled at 50 Hz):
spline waypoints pass through their waypoints smoothly, loiter turns hold their radius,
a region of interest turns the nose (and the camera) to it, a released payload lightens
the vehicle, a payload is placed on the ground."""
import math
from dataclasses import dataclass, field

import numpy as np
import pytest

from autopilot.layout import S_HOVER_THR
from autopilot.location import Location
from autopilot.mission import MissionItem
from autopilot.mission import commands as C
from sitl.fly import Exit, fly
from sitl.simulation import SimConfig
from vehicles import WindSpec
from vehicles.payload import PayloadSpec

HOME = Location(-35.363261, 149.165230, 584.0)
HOME_ITEM = MissionItem(0, 16, 0, x=HOME.lat_deg, y=HOME.lon_deg, z=HOME.alt_m)
SPEED = 10.0                                  # WPNAV_SPEED default, m/s


def at(seq: int, cmd: int, n: float, e: float, alt: float = 15.0, **kw) -> MissionItem:
    loc = HOME.moved(n, e)
    return MissionItem(seq, cmd, 3, x=loc.lat_deg, y=loc.lon_deg, z=alt, **kw)


@dataclass
class Track:
    """Truth at 50 Hz: time, NED position/velocity from home, yaw, the flying item, and
    the autopilot's hover-thrust estimate; the flight report and the simulation."""

    rows: list = field(default_factory=list)
    sim: object = None
    report: object = None

    def column(self, k: int) -> np.ndarray:
        return np.array([r[k] for r in self.rows])

    @property
    def t(self):
        return self.column(0)

    @property
    def pos(self):
        return np.array([r[1] for r in self.rows])

    @property
    def vel(self):
        return np.array([r[2] for r in self.rows])

    @property
    def yaw(self):
        return self.column(3)

    @property
    def seq(self):
        return self.column(4)

    @property
    def hover(self):
        return self.column(5)

    @property
    def est(self):
        """The autopilot's position estimate, in the simulation's NED frame (NaN before
        it has an origin)."""
        return np.array([r[6] for r in self.rows])


def flown(items, seed: int = 1, wind: float = 0.0, **cfg) -> Track:
    track = Track()

    def hook(sim):
        track.sim = sim

        def sample(s):
            ac = s.aircraft
            est = np.full(3, np.nan)
            if s.autopilot.origin is not None:
                est = s.autopilot.position_ned + ac.position_ned - s.truth_relative_to_autopilot()
            track.rows.append((s.time_s, ac.position_ned, ac.velocity_ned, float(ac.euler[2]),
                               s.autopilot.runner.nav_seq, float(s.autopilot.st[S_HOVER_THR]), est))
        sim.observe(sample, 8 * sim.ap_period_us)
    track.report = fly(items, SimConfig(seed=seed, wind=WindSpec(wind, 60.0), **cfg), sim_hook=hook)
    assert track.report.exit is Exit.COMPLETED, track.report.to_dict()
    return track


# ------------------------------------------------------------------ splines
SPLINE_POINTS = [(0, 40), (40, 70), (80, 40), (40, 10)]


def spline_mission(cmd: int):
    items = [HOME_ITEM, MissionItem(1, 22, 3, z=15)]
    items += [at(2 + k, cmd, n, e) for k, (n, e) in enumerate(SPLINE_POINTS)]
    return items + [MissionItem(len(items) + 4 - 4, 20, 3)]


@pytest.mark.parametrize("seed,wind", [(1, 0.0), (2, 0.0), (3, 0.0), (4, 4.0)])
def test_spline_waypoints_pass_through_each_waypoint_without_stopping(seed, wind):
    track = flown(spline_mission(C.NAV_SPLINE_WAYPOINT), seed, wind)
    pos, vel = track.pos, track.vel
    speed = np.hypot(vel[:, 0], vel[:, 1])
    for k, (n, e) in enumerate(SPLINE_POINTS[:-1]):
        d = np.hypot(pos[:, 0] - n, pos[:, 1] - e)
        i = int(np.argmin(d))
        assert d[i] < 1.0, f"spline waypoint {k + 2}: passed {d[i]:.2f} m off"
        assert speed[i] > 0.25 * SPEED, f"spline waypoint {k + 2}: slowed to {speed[i]:.1f} m/s"
    # smooth: between the first and the last spline waypoint the direction of travel turns
    # gradually (no corner) and the acceleration stays moderate
    on = (track.seq >= 3) & (track.seq <= 5)
    heading = np.unwrap(np.arctan2(vel[on, 1], vel[on, 0]))
    turn_rate = np.abs(np.diff(heading)) / 0.02
    acc = np.linalg.norm(np.diff(vel[on, 0:2], axis=0), axis=1) / 0.02
    assert np.percentile(turn_rate, 99) < math.radians(45), np.degrees(np.percentile(turn_rate, 99))
    assert np.percentile(acc, 99) < 3.0, np.percentile(acc, 99)


def test_straight_waypoints_cut_the_same_corners_that_splines_pass_through():
    """The contrast: straight pass-through waypoints round their corners inside the
    acceptance radius and never reach the corner point itself.  The path navigated (the
    estimate's) keeps 0.83-0.86 m off the corner over seeds 1-6; the true one adds the
    GPS wander (0.15 m per axis, 0.2-0.3 m horizontal rms in flight): 0.51-0.80 m."""
    track = flown(spline_mission(C.NAV_WAYPOINT), seed=1)
    n, e = SPLINE_POINTS[1]
    est = track.est[np.isfinite(track.est[:, 0])]
    assert np.hypot(est[:, 0] - n, est[:, 1] - e).min() > 0.6
    assert np.hypot(track.pos[:, 0] - n, track.pos[:, 1] - e).min() > 0.3


# ------------------------------------------------------------------ loiter turns
@pytest.mark.parametrize("seed,wind,radius", [(1, 0.0, 12.0), (2, 0.0, -20.0), (3, 5.0, 12.0), (4, 0.0, 30.0)])
def test_loiter_turns_hold_the_radius_count_the_turns_and_leave_on_the_tangent(seed, wind, radius):
    turns = 2
    items = [HOME_ITEM, MissionItem(1, 22, 3, z=15), at(2, C.NAV_LOITER_TURNS, 50, 0, param1=turns, param3=radius),
             at(3, 16, 50, 80), MissionItem(4, 20, 3)]
    track = flown(items, seed, wind)
    pos, seq = track.pos, track.seq
    dist = np.hypot(pos[:, 0] - 50, pos[:, 1])
    first = int(np.argmax((seq == 2) & (np.abs(dist - abs(radius)) < 1.0)))     # at the edge
    on = np.arange(len(seq)) >= first
    on &= seq == 2
    r = dist[on]
    assert np.all(np.abs(r - abs(radius)) < 2.0), (r.min(), r.max())
    angle = np.unwrap(np.arctan2(pos[on, 1], pos[on, 0] - 50))
    swept = angle[-1] - angle[0]
    assert turns * 2 * math.pi - 0.3 <= abs(swept) <= (turns + 1) * 2 * math.pi
    assert np.sign(swept) == (1 if radius > 0 else -1)      # positive: clockwise seen from above
    # out along the tangent: the direction of travel as the next leg starts points at it
    leave = int(np.argmax(seq == 3))
    v = track.vel[leave]
    to_next = np.array([50.0, 80.0]) - pos[leave, 0:2]
    cos = float(v[0:2] @ to_next / (np.hypot(*v[0:2]) * np.hypot(*to_next)))
    assert cos > math.cos(math.radians(15)) and np.hypot(*v[0:2]) > 1.5
    texts = "\n".join(track.report.events)
    assert f"Mission: starting circle {turns}/{turns}" in texts


# ------------------------------------------------------------------ region of interest
@pytest.mark.parametrize("seed,wind", [(1, 0.0), (2, 3.0)])
def test_roi_turns_the_nose_and_the_camera_to_it(seed, wind):
    roi = HOME.moved(40, 40)
    # a do command runs while the navigation command before it flies: the ROI from the
    # takeoff on, off as the leg to item 5 starts
    items = [HOME_ITEM, MissionItem(1, 22, 3, z=15),
             MissionItem(2, C.DO_SET_ROI_LOCATION, 3, x=roi.lat_deg, y=roi.lon_deg, z=0.0),
             at(3, 16, 80, 0), at(4, 16, 80, 80), at(5, 16, 0, 80), MissionItem(6, C.DO_SET_ROI_NONE, 2),
             MissionItem(7, 20, 3)]
    photos = []
    track = Track()

    def hook(sim):
        track.sim = sim
        sim.devices.on_photo(photos.append)

        def sample(s):
            ac = s.aircraft
            track.rows.append((s.time_s, ac.position_ned, ac.velocity_ned, float(ac.euler[2]),
                               s.autopilot.runner.nav_seq, s.devices.camera_attitude()))
        sim.observe(sample, 8 * sim.ap_period_us)
    track.report = fly(items, SimConfig(seed=seed, wind=WindSpec(wind, 60.0)), sim_hook=hook)
    assert track.report.ok
    pos, seq, yaw = track.pos, track.seq, track.yaw
    bearing = np.arctan2(40 - pos[:, 1], 40 - pos[:, 0])
    err = np.degrees(np.abs((yaw - bearing + math.pi) % (2 * math.pi) - math.pi))
    settled = (seq == 3) & (track.t > track.t[np.argmax(seq == 3)] + 3.0) | (seq == 4)
    assert np.percentile(err[settled], 95) < 5.0 and err[settled].max() < 8.0, err[settled].max()
    # the camera (the gimbal pitches, the vehicle yaws) looks at the ROI on the ground
    cam = np.array([r[5] for r in track.rows])
    dist = np.hypot(40 - pos[:, 0], 40 - pos[:, 1])
    look_down = np.arctan2(-(0.0 - pos[:, 2]), dist)          # pitch of the line of sight, rad
    pitch_err = np.degrees(np.abs(cam[:, 1] - look_down))
    assert np.percentile(pitch_err[settled], 95) < 5.0
    # after DO_SET_ROI_NONE (it starts with item 5) the nose follows the path again: south
    last = (seq == 5) & (track.t > track.t[np.argmax(seq == 5)] + 4.0)
    assert np.degrees(np.abs((yaw[last] - math.pi + math.pi) % (2 * math.pi) - math.pi)).max() < 5.0


# ------------------------------------------------------------------ payloads
GRIPPER = {"GRIP_ENABLE": 1, "SERVO9_FUNCTION": 28}


@pytest.mark.parametrize("seed,payload_kg", [(1, 0.4), (2, 0.3), (3, 0.5)])
def test_payload_release_lightens_the_vehicle_and_the_hover_throttle_follows(seed, payload_kg):
    items = [HOME_ITEM, MissionItem(1, 22, 3, z=10), at(2, C.NAV_LOITER_TIME, 0, 0, alt=10, param1=40),
             at(3, C.NAV_LOITER_TIME, 0, 0, alt=10, param1=40), MissionItem(4, C.DO_GRIPPER, 2, param1=1, param2=0),
             MissionItem(5, 20, 3)]
    track = flown(items, seed, payload=PayloadSpec(payload_kg), params=GRIPPER)
    t, seq, hover = track.t, track.seq, track.hover
    t_release = t[np.argmax(seq == 3)]
    before = hover[(t > t_release - 10) & (t < t_release)].mean()
    after = hover[(t > t_release + 30) & (t < t_release + 40)].mean()
    mass, bare = 1.5 + payload_kg, 1.5
    # thrust ~ weight: the learnt hover thrust drops by about the weight ratio
    assert after < before
    assert abs(after / before - bare / mass) < 0.05, (before, after, bare / mass)
    assert track.sim.aircraft.mass_kg == pytest.approx(bare)
    assert any("payload released" in n for n in track.report.notes)
    assert any("Gripper Released" in e for e in track.report.events)


def test_payload_place_releases_the_payload_on_the_ground_and_climbs_back():
    drop = PayloadSpec(0.4, drop_m=2.0)
    items = [HOME_ITEM, MissionItem(1, 22, 3, z=12), at(2, C.NAV_PAYLOAD_PLACE, 25, 0, alt=0),
             at(3, 16, 25, 0, alt=12), MissionItem(4, 20, 3)]
    track = flown(items, 2, payload=drop, params=GRIPPER)
    events = "\n".join(track.report.events)
    assert "PayloadPlace: payload release thrust threshold" in events
    assert "PayloadPlace: Releasing the gripper" in events
    notes = " ".join(track.report.notes)
    assert "payload resting" in notes and "payload released" in notes
    # it came down to the payload's hanging height, not to the ground, then back up
    placing = track.seq == 2
    lowest = -track.pos[placing, 2].max()
    assert 1.0 < lowest < 3.0, lowest
    climbed = track.pos[(track.seq == 2)][-1]
    assert -climbed[2] > 11.0 and np.hypot(climbed[0] - 25, climbed[1]) < 1.0
