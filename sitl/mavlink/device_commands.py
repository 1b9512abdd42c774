"""COMMAND_LONG / COMMAND_INT for the mission devices, answered as ArduCopter's handlers do
(GCS_Common.cpp, AP_Mount, AP_Camera, AP_ServoRelayEvents, GCS_MAVLINK_Copter):

pause / continue (DO_PAUSE_CONTINUE), regions of interest (DO_SET_ROI, _LOCATION, _NONE),
the gimbal (DO_MOUNT_CONTROL, DO_GIMBAL_MANAGER_PITCHYAW), the camera (DO_DIGICAM_CONTROL,
DO_SET_CAM_TRIGG_DIST, IMAGE_START/STOP_CAPTURE), outputs and relays (DO_SET_SERVO,
DO_REPEAT_SERVO, DO_SET_RELAY, DO_REPEAT_RELAY), the gripper, the parachute, the fence
(DO_FENCE_ENABLE) and DO_AUX_FUNCTION.  The devices are the autopilot's
(:mod:`autopilot.devices`), the same the mission's do commands work.
"""
from __future__ import annotations

import math

from autopilot.mission import MissionItem
from autopilot.mission import commands as C
from autopilot.mission.do_commands import AuxFunction
from sitl.mavlink.codec import mavlink as M

A, DENIED, FAILED, UNSUPPORTED = (M.MAV_RESULT_ACCEPTED, M.MAV_RESULT_DENIED, M.MAV_RESULT_FAILED,
                                  M.MAV_RESULT_UNSUPPORTED)


class DeviceCommands:
    """``table()``: command id -> (handler(peer, p, frame) -> MAV_RESULT, finite params),
    merged into :class:`sitl.mavlink.commands.CommandService`'s table.  ``locate(p,
    frame)`` turns a command's params 5-7 into a Location (None if invalid)."""

    def __init__(self, link, text, locate) -> None:
        self.link = link
        self.text = text
        self.locate = locate

    @property
    def ap(self):
        return self.link.ap

    def table(self) -> dict:
        return {
            C.DO_PAUSE_CONTINUE: (self.pause_continue, (0,)),
            C.DO_SET_ROI_LOCATION: (self.roi, ()), C.DO_SET_ROI: (self.roi, ()),
            C.DO_SET_ROI_NONE: (self.roi_none, ()),
            C.DO_MOUNT_CONTROL: (self.mount_control, (0, 1, 2, 6)),
            C.DO_GIMBAL_MANAGER_PITCHYAW: (self.gimbal_pitchyaw, ()),
            C.DO_DIGICAM_CONTROL: (self.digicam_control, (4,)),
            C.DO_SET_CAM_TRIGG_DIST: (self.trigger_distance, (0,)),
            C.IMAGE_START_CAPTURE: (self.image_start, (1, 2)),
            C.IMAGE_STOP_CAPTURE: (self.image_stop, ()),
            C.DO_SET_SERVO: (self.servo, (0, 1)), C.DO_REPEAT_SERVO: (self.servo, (0, 1, 2, 3)),
            C.DO_SET_RELAY: (self.relay, (0, 1)), C.DO_REPEAT_RELAY: (self.relay, (0, 1, 2)),
            C.DO_GRIPPER: (self.gripper, (1,)),
            C.DO_PARACHUTE: (self.parachute, (0,)),
            C.DO_FENCE_ENABLE: (self.fence_enable, (0,)),
            C.DO_AUX_FUNCTION: (self.aux_function, (0, 1)),
        }

    def pause_continue(self, peer, p, frame):
        """GCS_MAVLINK_Copter::handle_command_pause_continue: param1 0 pauses, 1 resumes."""
        mode = self.ap.mode_obj
        if int(p[0]) == 0:
            if mode.pause():
                return A
            self.text(peer, M.MAV_SEVERITY_INFO, "Failed to pause")
            return FAILED
        if int(p[0]) == 1:
            if mode.resume():
                return A
            self.text(peer, M.MAV_SEVERITY_INFO, "Failed to resume")
            return FAILED
        return DENIED

    def roi(self, peer, p, frame):
        if not all(math.isfinite(v) for v in p[4:7]):
            return DENIED
        if p[4] == 0 and p[5] == 0 and p[6] == 0:
            return self.roi_none(peer, p, frame)
        loc = self.locate(p, frame)
        if loc is None:
            return DENIED
        self.ap.mount.set_roi_target(loc)
        self.ap.mode_obj.set_roi(loc, vehicle_yaws=not self.ap.mount.has_pan_control)
        return A

    def roi_none(self, peer, p, frame):
        self.ap.mount.set_roi_target(None)
        self.ap.mode_obj.set_roi(None, vehicle_yaws=True)
        return A

    def mount_control(self, peer, p, frame):
        """AP_Mount::handle_command_do_mount_control: param7 is the mode; in MAVLink
        targeting param1 pitch, param2 roll, param3 yaw (deg, body frame)."""
        mount = self.ap.mount
        if not mount.present:
            return FAILED
        mode = int(p[6])
        if not 0 <= mode <= mount.HOME_LOCATION:
            return DENIED
        if mode == mount.MAVLINK_TARGETING:
            mount.set_angle_target(p[1], p[0], p[2], earth_frame_yaw=False)
        else:
            mount.set_mode(mode)
        return A

    def gimbal_pitchyaw(self, peer, p, frame):
        mount = self.ap.mount
        device = int(p[6]) if math.isfinite(p[6]) else 0      # 0: the primary gimbal, 1: the first
        if not mount.present or device not in (0, 1):
            return FAILED
        flags = int(p[4]) if math.isfinite(p[4]) else 0
        yaw_lock = bool(flags & M.GIMBAL_MANAGER_FLAGS_YAW_LOCK)
        if flags & M.GIMBAL_MANAGER_FLAGS_RETRACT:
            mount.set_mode(mount.RETRACT)
        elif flags & M.GIMBAL_MANAGER_FLAGS_NEUTRAL:
            mount.set_mode(mount.NEUTRAL)
        elif math.isfinite(p[0]) and math.isfinite(p[1]) and abs(p[0]) <= 90 and abs(p[1]) <= 360:
            mount.set_angle_target(0.0, p[0], p[1], yaw_lock)
        elif math.isfinite(p[2]) and math.isfinite(p[3]):
            mount.set_rate_target(p[2], p[3], yaw_lock)
        else:
            return FAILED
        return A

    def _camera(self) -> bool:
        return self.ap.camera.present

    def digicam_control(self, peer, p, frame):
        if not self._camera():
            return UNSUPPORTED
        if int(p[4]) == 1:
            self.ap.camera.take_picture()
        return A

    def trigger_distance(self, peer, p, frame):
        if not self._camera():
            return UNSUPPORTED
        self.ap.camera.set_trigger_distance(p[0])
        if math.isfinite(p[2]) and int(p[2]) == 1:
            self.ap.camera.take_picture()
        return A

    def image_start(self, peer, p, frame):
        if not self._camera():
            return UNSUPPORTED
        cam = self.ap.camera
        if p[2] == 1 or (p[2] == 0 and p[1] == 0):
            return A if cam.take_picture() else FAILED
        cam.take_multiple_pictures(p[1], int(p[2]) if p[2] > 0 else -1)
        return A

    def image_stop(self, peer, p, frame):
        if not self._camera():
            return UNSUPPORTED
        self.ap.camera.stop_capture()
        return A

    def servo(self, peer, p, frame):
        sv = self.ap.servos
        if len(p) > 2 and p[2] and p[3]:        # DO_REPEAT_SERVO carries a count and a cycle
            ok = sv.repeat_servo(int(p[0]), int(p[1]), int(p[2]), p[3])
        else:
            ok = sv.set_servo(int(p[0]), int(p[1]))
        return A if ok else FAILED

    def relay(self, peer, p, frame):
        sv = self.ap.servos
        ok = sv.repeat_relay(int(p[0]), int(p[1]), p[2]) if p[2] else sv.set_relay(int(p[0]), int(p[1]))
        return A if ok else FAILED

    def gripper(self, peer, p, frame):
        gripper = self.ap.servos.gripper
        if not gripper.valid:
            return FAILED
        action = int(p[1])
        if action == 0:
            gripper.release()
            self.text(peer, M.MAV_SEVERITY_INFO, "Gripper Released")
        elif action == 1:
            gripper.grab()
            self.text(peer, M.MAV_SEVERITY_INFO, "Gripper Grabbed")
        else:
            return FAILED
        return A

    def parachute(self, peer, p, frame):
        """0 disable, 1 enable, 2 release (Copter::parachute_manual_release: the motors stop)."""
        ap = self.ap
        chute = ap.servos.parachute
        action = int(p[0])
        if action in (0, 1):
            chute.enabled = bool(action)
            return A
        if action != 2:
            return FAILED
        if not chute.enabled:
            self.text(peer, M.MAV_SEVERITY_INFO, "Parachute: Disabled")
            return A
        if chute.release():
            ap.disarm("parachute release", force=True)
        return A

    def fence_enable(self, peer, p, frame):
        action = int(p[0])
        if action not in (0, 1, 2):
            return FAILED
        if action != 2:
            self.ap.params.set("FENCE_ENABLE", action)
        return A

    def aux_function(self, peer, p, frame):
        if int(p[1]) not in (0, 1, 2):
            return FAILED
        item = MissionItem(0, C.DO_AUX_FUNCTION, 2, param1=p[0], param2=p[1])
        AuxFunction(self.ap.runner, item).start()
        return A
