"""COMMAND_LONG / COMMAND_INT (and the SET_MODE message) -> the autopilot -> COMMAND_ACK.

Results follow ArduCopter's handlers (GCS_Common.cpp, GCS_Mavlink.cpp): ACCEPTED; FAILED
when the vehicle refuses now (pre-arm failure, mode change refused -- the reason goes out
as STATUSTEXT); DENIED for invalid parameters; TEMPORARILY_REJECTED when it cannot act
yet (no position, armed); UNSUPPORTED for unknown commands.  Each command names the
parameters it uses: a NaN or inf there is DENIED before anything acts on it, while the
parameters it ignores may hold anything (MAVSDK and QGroundControl send NaN for
"unchanged", e.g. DO_REPOSITION's yaw).  The acknowledgement targets the sender.
"""
from __future__ import annotations

import math

import numpy as np

from autopilot import Mode
from autopilot.copter.fence import destination_within
from autopilot.location import Location
from sitl.mavlink.codec import mavlink as M
from sitl.mavlink.device_commands import DeviceCommands
from sitl.mavlink.inputs import MAX_TARGET_DISTANCE_M
from sitl.mavlink.messages import home_position, mission_current
from sitl.mavlink.streams import DEFAULT_INTERVALS_US, supported

FORCE_DISARM = 21196                 # ArduPilot magic_force_disarm_value (param2)
FORCE_ARM = (2989, 21196)            # ArduPilot magic_force_arm_value; 21196 as MAVSDK/PX4 send it
EKF_ORIGIN_MAX_ALT_M = 50_000.0      # ArduCopter far_from_EKF_origin: home within 50 km vertically
MAX_SPEED_M_S = 50.0
INTERVAL_STOP_US, INTERVAL_MAX_US = -1, 60_000_000     # SET_MESSAGE_INTERVAL -1: stop; capped at 60 s
SPEED_MODES = {Mode.GUIDED, Mode.AUTO}                  # modes that take DO_CHANGE_SPEED
A = M.MAV_RESULT_ACCEPTED
DENIED, TEMP, FAILED, UNSUPPORTED = (M.MAV_RESULT_DENIED, M.MAV_RESULT_TEMPORARILY_REJECTED,
                                     M.MAV_RESULT_FAILED, M.MAV_RESULT_UNSUPPORTED)
GLOBAL_FRAMES = {M.MAV_FRAME_GLOBAL: False, M.MAV_FRAME_GLOBAL_INT: False,
                 M.MAV_FRAME_GLOBAL_RELATIVE_ALT: True, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: True}
# COMMAND_LONG carries no frame: ArduPilot's convert_COMMAND_LONG_to_COMMAND_INT picks one
LONG_FRAME = {M.MAV_CMD_DO_SET_HOME: M.MAV_FRAME_GLOBAL}


class CommandService:
    """Dispatch table: command id -> (handler(peer, p[0..6], frame) -> MAV_RESULT, indices of
    the parameters the handler reads, which must be finite)."""

    def __init__(self, link, streams, text, send_autopilot_version, reboot=None) -> None:
        self.link = link
        self.streams = streams
        self.text = text
        self.send_autopilot_version = send_autopilot_version
        self.reboot = reboot                 # reboot() after this ACK (sitl.mavlink.reboot)
        self.table = {
            M.MAV_CMD_COMPONENT_ARM_DISARM: (self.arm_disarm, (0, 1)),
            M.MAV_CMD_DO_SET_MODE: (self.set_mode_cmd, (0, 1)),
            M.MAV_CMD_NAV_TAKEOFF: (self.takeoff, (6,)),
            M.MAV_CMD_NAV_LAND: (self.land, ()),
            M.MAV_CMD_NAV_RETURN_TO_LAUNCH: (self.rtl, ()),
            M.MAV_CMD_MISSION_START: (self.mission_start, (0,)),
            M.MAV_CMD_DO_SET_MISSION_CURRENT: (self.set_mission_current, (0,)),
            M.MAV_CMD_DO_REPOSITION: (self.reposition, (1, 6)),
            M.MAV_CMD_DO_CHANGE_SPEED: (self.change_speed, (0, 1)),
            M.MAV_CMD_DO_SET_HOME: (self.set_home, (0,)),
            M.MAV_CMD_GET_HOME_POSITION: (self.get_home, ()),
            M.MAV_CMD_SET_MESSAGE_INTERVAL: (self.set_interval, (0, 1)),
            M.MAV_CMD_REQUEST_MESSAGE: (self.request_message, (0,)),
            M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: (self.capabilities, ()),
            M.MAV_CMD_PREFLIGHT_CALIBRATION: (self.calibration, ()),
            M.MAV_CMD_CONDITION_YAW: (self.condition_yaw, (0, 1, 2, 3)),
            M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN: (self.reboot_shutdown, ()),
            M.MAV_CMD_RUN_PREARM_CHECKS: (self.run_prearm_checks, ()),
        }
        self.table.update(DeviceCommands(link, text, self._location).table())

    # -- dispatch -----------------------------------------------------------------------
    def handle(self, peer, msg) -> bool:
        kind = msg.get_type()
        if kind == "SET_MODE":
            if msg.target_system in (0, self.link.sysid):
                self.set_mode_message(peer, msg)
            return True
        if kind == "AUTOPILOT_VERSION_REQUEST":       # the deprecated message (Mission Planner)
            if self.link.for_us(msg):
                self.send_autopilot_version(peer)
            return True
        if kind not in ("COMMAND_LONG", "COMMAND_INT"):
            return False
        if not self.link.for_us(msg):
            return True
        if kind == "COMMAND_INT":
            p = (msg.param1, msg.param2, msg.param3, msg.param4, msg.x / 1e7, msg.y / 1e7, msg.z)
            frame = msg.frame
        else:
            p = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
            frame = LONG_FRAME.get(msg.command, M.MAV_FRAME_GLOBAL_RELATIVE_ALT)
        entry = self.table.get(msg.command)
        if entry is None:
            result = UNSUPPORTED
        elif not all(math.isfinite(p[i]) for i in entry[1]):
            result = DENIED
            self.text(peer, M.MAV_SEVERITY_WARNING, f"Command {msg.command}: non-finite parameter")
        else:
            result = entry[0](peer, p, frame)
        peer.send(self.link.encoder.command_ack(msg.command, result, 0, 0, peer.sysid, peer.compid))
        return True

    def set_mode_message(self, peer, msg) -> None:
        """SET_MODE, answered -- as ArduPilot does -- with a COMMAND_ACK whose command is the
        SET_MODE message id."""
        result = self._mode_common(peer, msg.base_mode, msg.custom_mode)
        peer.send(self.link.encoder.command_ack(M.MAVLINK_MSG_ID_SET_MODE, result, 0, 0,
                                                peer.sysid, peer.compid))

    # -- handlers ----------------------------------------------------------------------------
    def arm_disarm(self, peer, p, frame):
        ap = self.link.ap
        if p[0] == 1:
            return A if ap.arm(force=int(p[1]) in FORCE_ARM).ok else FAILED   # "PreArm: ..." text
        if p[0] == 0:
            r = ap.disarm("GCS command", force=int(p[1]) == FORCE_DISARM)
            if not r.ok:
                self.text(peer, M.MAV_SEVERITY_WARNING, f"Disarm refused: {r.reason}")
            return A if r.ok else FAILED
        return UNSUPPORTED

    def _mode(self, peer, custom_mode: int) -> int:
        """ArduPilot answers a refused mode change with FAILED (the reason as STATUSTEXT)."""
        return A if self.link.ap.set_mode(int(custom_mode), "GCS command").ok else FAILED

    def _mode_common(self, peer, base_mode: float, custom_mode: float) -> int:
        """GCS_MAVLINK::_set_mode_common: only custom modes."""
        if int(base_mode) & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED == 0:
            self.text(peer, M.MAV_SEVERITY_WARNING, "Set mode: only custom modes are supported")
            return DENIED
        return self._mode(peer, custom_mode)

    def set_mode_cmd(self, peer, p, frame):
        return self._mode_common(peer, p[0], p[1])

    def takeoff(self, peer, p, frame):
        r = self.link.ap.takeoff(float(p[6]))
        if not r.ok:
            self.text(peer, M.MAV_SEVERITY_WARNING, f"Takeoff: {r.reason}")
        return A if r.ok else FAILED

    def land(self, peer, p, frame):
        land = getattr(self.link.modes, "LAND", None)
        return UNSUPPORTED if land is None else self._mode(peer, land)   # ArduPlane: no LAND mode

    def rtl(self, peer, p, frame):
        return self._mode(peer, self.link.modes.RTL)

    def mission_start(self, peer, p, frame):
        ap = self.link.ap
        first = int(p[0])
        if first > 0 and not ap.runner.set_current(first):
            return DENIED
        if ap.mode == self.link.modes.AUTO:
            ap.mode_obj.enter()
            return A
        return self._mode(peer, self.link.modes.AUTO)

    def set_mission_current(self, peer, p, frame):
        """MAV_CMD_DO_SET_MISSION_CURRENT (what MAVProxy and MAVSDK use for 'set current')."""
        ap = self.link.ap
        if not ap.runner.set_current(int(p[0])):
            return DENIED
        if ap.mode == self.link.modes.AUTO:
            ap.mode_obj.enter()
        peer.send(mission_current(self.link))
        return A

    def _location(self, p, frame) -> Location | None:
        """Lat/lon/alt of a command in a global frame (alt made AMSL); lat = lon = 0 is
        'here' (ArduPilot's Location::sanitize); None if the frame or position is invalid."""
        ap = self.link.ap
        relative = GLOBAL_FRAMES.get(frame)
        lat, lon, alt = p[4], p[5], p[6]
        if relative is None or ap.location is None or not math.isfinite(alt):
            return None
        if (lat == 0 and lon == 0) or not (math.isfinite(lat) and math.isfinite(lon)):
            lat, lon = ap.location.lat_deg, ap.location.lon_deg
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            return None
        if relative:
            alt = (ap.home.alt_m if ap.home is not None else ap.origin.alt_m) + alt
        return Location(lat, lon, alt)

    def reposition(self, peer, p, frame):
        """DO_REPOSITION: GUIDED to a location (param2 bit 1: change mode first); the speed
        (param1 > 0) is used, the yaw (param4) when finite and non-zero."""
        ap = self.link.ap
        if ap.origin is None:
            return TEMP
        change_mode = int(p[1]) & M.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE
        if ap.mode != self.link.modes.GUIDED and not change_mode:
            return DENIED
        loc = self._location(p, frame)
        if loc is None:
            return DENIED
        target = ap.ned_of(loc, relative_alt=False)
        if math.hypot(*target) > MAX_TARGET_DISTANCE_M:
            self.text(peer, M.MAV_SEVERITY_WARNING, "Reposition refused: too far from the EKF origin")
            return DENIED
        if not destination_within(ap, ap.failsafe.regions, target):
            return FAILED                   # ArduCopter: set_destination refused before any mode change
        if ap.mode != self.link.modes.GUIDED and self._mode(peer, self.link.modes.GUIDED) != A:
            return FAILED
        if math.isfinite(p[0]) and 0 < p[0] <= MAX_SPEED_M_S:
            ap.mode_obj.change_speed(1, p[0])
        yaw = math.radians(p[3]) if math.isfinite(p[3]) and p[3] != 0 else None
        return A if ap.mode_obj.goto(target, yaw) else FAILED

    def change_speed(self, peer, p, frame):
        """DO_CHANGE_SPEED: ground speed (type 0/1) in the navigation modes; FAILED otherwise
        (ArduCopter: set_speed_xy refused), DENIED for an absurd speed."""
        if p[1] > MAX_SPEED_M_S:
            return DENIED
        ap = self.link.ap
        if self.link.sim.is_plane:          # ArduPlane: an airspeed in any mode, AIRSPEED_MIN..MAX
            return A if ap.mode_obj.change_speed(p[0], p[1]) else FAILED
        if p[1] <= 0 or int(p[0]) not in (0, 1) or ap.mode not in SPEED_MODES:
            return FAILED
        ap.mode_obj.change_speed(p[0], p[1])
        return A

    def set_home(self, peer, p, frame):
        """DO_SET_HOME: here (param1 = 1, or lat = lon = 0), else the location given."""
        ap = self.link.ap
        if p[0] == 1 or (p[4] == 0 and p[5] == 0):
            if ap.location is None:
                return FAILED
            ap.set_home_here()
        else:
            loc = self._location(p, frame)
            if loc is None:
                return DENIED
            if ap.origin is None or abs(loc.alt_m - ap.origin.alt_m) > EKF_ORIGIN_MAX_ALT_M:
                return FAILED
            if not ap.set_home(loc).ok:
                return FAILED
        data = home_position(self.link)
        if data:
            peer.send(data)
        return A

    def get_home(self, peer, p, frame):
        data = home_position(self.link)
        if data is None:
            return FAILED
        peer.send(data)
        return A

    def set_interval(self, peer, p, frame):
        """SET_MESSAGE_INTERVAL as GCS_MAVLINK::set_message_interval: 0 = default rate
        (FAILED when the message has none), -1 = stop, below 1 ms = as fast as possible,
        capped at 60 s; a message it cannot send is FAILED."""
        mid = int(p[0])
        if not supported(mid):
            self.text(peer, M.MAV_SEVERITY_INFO, f"No ap_message for mavlink id ({mid})")
            return FAILED
        interval = int(max(-2**31, min(2**31 - 1, p[1])))       # the int32 cast
        if interval == 0 and mid not in DEFAULT_INTERVALS_US:
            return FAILED
        if interval == INTERVAL_STOP_US:
            interval = -1
        elif interval != 0:
            interval = min(max(interval, 1), INTERVAL_MAX_US)
        self.streams.schedule(peer).set_interval(mid, interval, self.link.time_us)
        return A

    def request_message(self, peer, p, frame):
        mid = int(p[0])
        if mid == M.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            self.send_autopilot_version(peer)
            return A
        if not supported(mid):
            return FAILED
        data = self.streams.build(mid)
        if data is None:
            return FAILED
        peer.send(data)
        return A

    def capabilities(self, peer, p, frame):
        self.send_autopilot_version(peer)
        return A

    def calibration(self, peer, p, frame):
        ap = self.link.ap
        if ap.armed:
            return TEMP
        self.text(peer, M.MAV_SEVERITY_INFO, "Calibration: simulated sensors need none")
        return A

    def reboot_shutdown(self, peer, p, frame):
        """GCS_MAVLINK::handle_preflight_reboot: refused armed (FAILED, no text); param1 1
        (reboot) or 3 (reboot to the bootloader: in SITL the same) reboots after the ACK;
        anything else -- shutdown, a NaN -- is UNSUPPORTED."""
        if self.link.ap.armed:
            return FAILED
        if p[0] not in (1.0, 3.0) or self.reboot is None:
            return UNSUPPORTED
        self.reboot()
        return A

    def run_prearm_checks(self, peer, p, frame):
        """MAV_CMD_RUN_PREARM_CHECKS: every failing check as "PreArm: ..." (armed: later)."""
        ap = self.link.ap
        if ap.armed:
            return TEMP
        ap.prearm.report()
        return A

    def condition_yaw(self, peer, p, frame):
        """CONDITION_YAW: angle 0..360 deg, direction -1/1, relative (1) or absolute (0)."""
        ap = self.link.ap
        if self.link.sim.is_plane:           # ArduPlane has no CONDITION_YAW outside a mission
            return UNSUPPORTED
        if not (0.0 <= p[0] <= 360.0 and p[3] in (0.0, 1.0)):
            return FAILED
        if ap.mode != self.link.modes.GUIDED:
            return DENIED
        target = math.radians(p[0])
        if p[3] != 0:
            direction = -1.0 if p[2] < 0 else 1.0
            target = ap.euler[2] + direction * target
        ap.mode_obj.set_yaw(float(np.arctan2(math.sin(target), math.cos(target))))
        return A
