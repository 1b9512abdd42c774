"""Inputs from clients that are not commands: heartbeats (GCS presence), guided targets
(SET_POSITION_TARGET_LOCAL_NED / _GLOBAL_INT, SET_ATTITUDE_TARGET), pilot input
(MANUAL_CONTROL, RC_CHANNELS_OVERRIDE), TIMESYNC.

GCS presence: a heartbeat from SYSID_MYGCS (255 by default; ArduPilot counts only that
system) marks its peer alive; :mod:`sitl.mavlink.presence` counts each peer's silence on
the clock it is paced on (simulation time, or the wall clock for a real-time client at a
speed-up) and the autopilot's GCS failsafe counts FS_GCS_TIMEOUT of that silence, once.
"""
from __future__ import annotations

import math

from autopilot.location import Location
from sitl.mavlink.codec import finite, mavlink as M
from sitl.mavlink.presence import GcsPresence

# SET_POSITION_TARGET type_mask bits
IGNORE_POS = 0x7
IGNORE_VEL = 0x38
IGNORE_ACC = 0x1C0
IGNORE_YAW = 0x400
IGNORE_YAW_RATE = 0x800
RC_RELEASE, RC_IGNORE = 0, 65535
AXIS_UNUSED = 32767                      # MANUAL_CONTROL: INT16_MAX = this axis is not given
ATT_IGNORE_THRUST, ATT_IGNORE_ATTITUDE = 0x40, 0x80        # SET_ATTITUDE_TARGET type_mask
# sanity limits on guided targets: ArduCopter's old EKF_ORIGIN_MAX_DIST_M (a home 50 km from
# the origin was refused) and the fastest a multirotor is asked to fly
MAX_TARGET_DISTANCE_M = 50_000.0
MAX_TARGET_SPEED_M_S = 50.0
RC_OVERRIDE_TIMEOUT_S = 3.0              # ArduPilot RC_OVERRIDE_TIME default


class InputService:
    def __init__(self, link, text) -> None:
        self.link = link
        self.text = text
        self.override: dict[int, int] = {}
        self.override_time = -1e9
        self.presence = GcsPresence(link)

    def handle(self, peer, msg) -> bool:
        kind = msg.get_type()
        fn = {"HEARTBEAT": self.heartbeat, "SET_POSITION_TARGET_LOCAL_NED": self.target_local,
              "SET_POSITION_TARGET_GLOBAL_INT": self.target_global,
              "SET_ATTITUDE_TARGET": self.attitude_target, "MANUAL_CONTROL": self.manual_control,
              "RC_CHANNELS_OVERRIDE": self.rc_override, "TIMESYNC": self.timesync}.get(kind)
        if fn is None:
            return False
        fn(peer, msg)
        return True

    # -- presence -----------------------------------------------------------------------
    def heartbeat(self, peer, msg) -> None:
        if msg.type == M.MAV_TYPE_GCS or msg.get_srcSystem() == int(self.link.ap.params["SYSID_MYGCS"]):
            peer.is_gcs = True
        if msg.get_srcSystem() == int(self.link.ap.params["SYSID_MYGCS"]):
            peer.last_heartbeat_wall = self.link.wall()
            self.presence.heartbeat(peer)

    # -- guided ---------------------------------------------------------------------------
    def _guided(self, peer) -> bool:
        return self._controller() is not None

    def _controller(self):
        """What takes guided targets: GUIDED, or AUTO's NAV_GUIDED_ENABLE (ArduCopter's
        in_guided_mode), else None."""
        ap = self.link.ap
        if ap.mode == self.link.modes.GUIDED:
            return ap.mode_obj
        return getattr(ap.mode_obj, "guided", None)

    def _used_finite(self, peer, msg, position) -> bool:
        """The fields the type_mask uses must be finite (unused ones may be NaN, as PX4-style
        clients send them); a refusal is said as STATUSTEXT."""
        mask = msg.type_mask
        used = []
        if not mask & IGNORE_POS:
            used += position
        if not mask & IGNORE_VEL:
            used += [msg.vx, msg.vy, msg.vz]
        if not mask & IGNORE_YAW:
            used.append(msg.yaw)
        if not mask & IGNORE_YAW_RATE:
            used.append(msg.yaw_rate)
        if finite(*used):
            return True
        self.text(peer, M.MAV_SEVERITY_WARNING, f"{msg.get_type()}: non-finite value ignored")
        return False

    def target_local(self, peer, msg) -> None:
        if not self.link.for_us(msg) or not self._guided(peer):
            return
        if not self._used_finite(peer, msg, [msg.x, msg.y, msg.z]):
            return
        ap = self.link.ap
        frame = msg.coordinate_frame
        pos = [msg.x, msg.y, msg.z]
        vel = [msg.vx, msg.vy, msg.vz]
        yaw_now = ap.euler[2]
        if frame in (M.MAV_FRAME_BODY_NED, M.MAV_FRAME_BODY_OFFSET_NED, M.MAV_FRAME_BODY_FRD):
            c, s = math.cos(yaw_now), math.sin(yaw_now)
            pos = [c * pos[0] - s * pos[1], s * pos[0] + c * pos[1], pos[2]]
            vel = [c * vel[0] - s * vel[1], s * vel[0] + c * vel[1], vel[2]]
        if frame in (M.MAV_FRAME_LOCAL_OFFSET_NED, M.MAV_FRAME_BODY_NED, M.MAV_FRAME_BODY_OFFSET_NED,
                     M.MAV_FRAME_BODY_FRD):
            here = ap.position_ned
            pos = [here[0] + pos[0], here[1] + pos[1], here[2] + pos[2]]
        elif frame not in (M.MAV_FRAME_LOCAL_NED,):
            self.text(peer, M.MAV_SEVERITY_WARNING, f"SET_POSITION_TARGET: frame {frame} unsupported")
            return
        self._apply(peer, msg.type_mask, pos, vel, msg.yaw, msg.yaw_rate)

    def target_global(self, peer, msg) -> None:
        if not self.link.for_us(msg) or not self._guided(peer):
            return
        if not self._used_finite(peer, msg, [msg.alt]):
            return
        ap = self.link.ap
        if ap.origin is None:
            return
        if msg.coordinate_frame not in (M.MAV_FRAME_GLOBAL_INT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                        M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_RELATIVE_ALT):
            self.text(peer, M.MAV_SEVERITY_WARNING,
                      f"SET_POSITION_TARGET_GLOBAL_INT: frame {msg.coordinate_frame} unsupported")
            return
        lat, lon = msg.lat_int / 1e7, msg.lon_int / 1e7
        if msg.type_mask & IGNORE_POS:
            lat, lon = ap.location.lat_deg, ap.location.lon_deg      # velocity/yaw only
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            self.text(peer, M.MAV_SEVERITY_WARNING, "SET_POSITION_TARGET_GLOBAL_INT: bad latitude/longitude")
            return
        rel = msg.coordinate_frame in (M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT)
        alt = msg.alt if not msg.type_mask & IGNORE_POS else 0.0
        pos = list(ap.ned_of(Location(lat, lon, alt), relative_alt=rel))
        self._apply(peer, msg.type_mask, pos, [msg.vx, msg.vy, msg.vz], msg.yaw, msg.yaw_rate)

    def _apply(self, peer, mask: int, pos, vel, yaw, yaw_rate) -> None:
        """Hand a checked target to GUIDED: positions within MAX_TARGET_DISTANCE_M of the EKF
        origin, speeds up to MAX_TARGET_SPEED_M_S (else refused with a STATUSTEXT); the yaw
        rate limited to ATC_RATE_Y_MAX as ArduPilot's attitude controller does."""
        ap = self.link.ap
        guided = self._controller()
        use_pos = not mask & IGNORE_POS
        use_vel = not mask & IGNORE_VEL
        yaw_v = None if mask & IGNORE_YAW else yaw
        if self.link.sim.is_plane and not use_pos:
            # ArduPlane's GUIDED takes a location (a loiter there), not a velocity or a yaw
            self.text(peer, M.MAV_SEVERITY_WARNING, "Guided target refused: a plane needs a position")
            return
        if use_pos and math.hypot(*pos) > MAX_TARGET_DISTANCE_M:
            self.text(peer, M.MAV_SEVERITY_WARNING, "Guided target refused: too far from the EKF origin")
            return
        if use_vel and math.hypot(*vel) > MAX_TARGET_SPEED_M_S:
            self.text(peer, M.MAV_SEVERITY_WARNING, "Guided target refused: velocity too high")
            return
        if self.link.sim.is_plane:
            if math.hypot(*pos) <= MAX_TARGET_DISTANCE_M:
                guided.set_position_target(pos)
            return
        rate_max = math.radians(ap.params["ATC_RATE_Y_MAX"]) or math.inf      # 0: no limit
        yaw_rate = max(-rate_max, min(rate_max, yaw_rate)) if math.isfinite(yaw_rate) else 0.0
        if use_pos:
            if not guided.set_position_target(pos, vel if use_vel else (0.0, 0.0, 0.0), yaw_v):
                return                      # outside the fence: ignored, as ArduCopter (no reply)
        elif use_vel:
            rate = None if mask & IGNORE_YAW_RATE else yaw_rate
            guided.set_velocity(vel, yaw_v, rate)
        if not mask & IGNORE_YAW_RATE and (use_pos or not use_vel) and yaw_v is None:
            guided.set_yaw(None, yaw_rate)

    def attitude_target(self, peer, msg) -> None:
        """SET_ATTITUDE_TARGET with an attitude (type_mask bit 7 clear); the thrust (bit 6
        clear) is, as ArduCopter's default GUID_OPTIONS, a climb-rate demand: 0.5 holds."""
        if not self.link.for_us(msg) or not self._guided(peer):
            return
        if msg.type_mask & ATT_IGNORE_ATTITUDE:
            self.text(peer, M.MAV_SEVERITY_WARNING, "SET_ATTITUDE_TARGET: body rates only are unsupported")
            return
        if self.link.sim.is_plane:
            self.text(peer, M.MAV_SEVERITY_WARNING, "SET_ATTITUDE_TARGET: unsupported on a plane")
            return
        thrust = 0.5 if msg.type_mask & ATT_IGNORE_THRUST else msg.thrust
        q = list(msg.q)
        n = math.sqrt(sum(v * v for v in q)) if finite(*q, thrust) else 0.0
        if not 1e-3 < n < 1e3 or not 0.0 <= thrust <= 1.0:
            self.text(peer, M.MAV_SEVERITY_WARNING, "SET_ATTITUDE_TARGET: bad quaternion or thrust ignored")
            return
        q = [v / n for v in q]
        climb_up = (thrust - 0.5) * 2.0 * self.link.ap.param_m("PILOT_SPEED_UP")
        self._controller().set_attitude(q, -climb_up)

    # -- pilot ------------------------------------------------------------------------------
    def manual_control(self, peer, msg) -> None:
        """MANUAL_CONTROL as ArduCopter: x/y/r in -1000..1000, z (throttle) 0..1000; an axis
        at INT16_MAX is not overridden; a negative z (Copter has no reverse thrust) drops
        the message."""
        if msg.target not in (0, self.link.sysid) or msg.z < 0:
            return
        pilot = self.link.sim.pilot
        clip = lambda v: max(-1.0, min(1.0, v / 1000.0))
        if msg.x != AXIS_UNUSED:
            pilot.pitch = -clip(msg.x)               # x forward = nose down
        if msg.y != AXIS_UNUSED:
            pilot.roll = clip(msg.y)
        if msg.z != AXIS_UNUSED:
            pilot.throttle = max(0.0, clip(msg.z))
            pilot.raw_throttle_us = None
        if msg.r != AXIS_UNUSED:
            pilot.yaw = clip(msg.r)
        self._override_frame(pilot)

    def rc_override(self, peer, msg) -> None:
        if not self.link.for_us(msg):
            return
        chans = [msg.chan1_raw, msg.chan2_raw, msg.chan3_raw, msg.chan4_raw]
        pilot = self.link.sim.pilot
        for i, raw in enumerate(chans):
            if raw in (RC_RELEASE, RC_IGNORE) or not 800 <= raw <= 2200:
                continue
            if i == 0:
                pilot.roll = (raw - 1500) / 500.0
            elif i == 1:
                pilot.pitch = (raw - 1500) / 500.0
            elif i == 2:
                pilot.throttle = min(1.0, max(0.0, (raw - 1000) / 1000.0))
                pilot.raw_throttle_us = float(raw) if raw < 1000 else None
            else:
                pilot.yaw = (raw - 1500) / 500.0
        self._override_frame(pilot)

    def _override_frame(self, pilot) -> None:
        """An override is RC input (ArduPilot's RC_Channels::read_input counts new
        overrides as a frame): it keeps the RC failsafe away while it lasts."""
        self.override_time = self.link.sim.time_s
        pilot.time_s = self.link.sim.time_s

    def timesync(self, peer, msg) -> None:
        if msg.tc1 == 0:
            peer.send(self.link.encoder.timesync(self.link.time_us * 1000, msg.ts1))
