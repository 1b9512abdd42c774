"""What the do and condition commands of a mission do: one small class per command family,
chosen from :data:`DO_HANDLERS` by MAV_CMD (ArduPilot's AP_Mission ``start_command`` /
``verify_command`` and the vehicle's own handlers of ArduCopter's mode_auto.cpp).

A handler is built when the runner reaches its item; ``start()`` acts once, ``verify()``
says whether it is done (do commands at once, conditions when their condition holds).
They act through the autopilot's devices (``ap.camera``, ``ap.mount``, ``ap.servos``) and
through the small vocabulary every navigating flight mode offers (``change_speed``,
``set_fixed_yaw``, ``set_roi``, ``wp_distance_m`` ...; see
:class:`autopilot.copter.modes.base.FlightMode`), so the table serves any vehicle.
"""
from __future__ import annotations

import logging
from typing import Any

import autopilot.mission.commands as C
from autopilot.io import Severity
from autopilot.location import Location
from autopilot.mission.items import MissionItem, home_from_item

log = logging.getLogger(__name__)
GIMBAL_MANAGER_FLAGS_RETRACT, GIMBAL_MANAGER_FLAGS_NEUTRAL = 1, 2
GIMBAL_MANAGER_FLAGS_YAW_LOCK = 16
SWITCH_LOW, SWITCH_MIDDLE, SWITCH_HIGH = 0, 1, 2
AUX_CAMERA_TRIGGER, AUX_GRIPPER, AUX_PARACHUTE_RELEASE = 9, 19, 27
FENCE_DISABLE, FENCE_ENABLE = 0, 1


def item_location(item: MissionItem, ap) -> Location | None:
    """The item's position (AMSL) in its frame, or None when it has none (lat = lon = 0)."""
    if not item.has_position:
        return None
    if item.relative_alt:
        base = ap.home if ap.home is not None else ap.origin
        alt = (base.alt_m if base is not None else 0.0) + item.z
    else:
        alt = item.z
    return Location(item.x, item.y, alt)


class DoCommand:
    """A do command: acts in ``start``, done at once."""

    def __init__(self, runner: Any, item: MissionItem) -> None:
        """``runner``: the :class:`autopilot.mission.runner.MissionRunner` that reached it."""
        self.runner = runner
        self.ap = runner.ap
        self.item = item

    def start(self) -> None:
        pass

    def verify(self) -> bool:
        return True


class SkipCommand(DoCommand):
    """A command ArduPilot stores but this vehicle does not act on (ArduCopter's
    verify_command default)."""

    def verify(self) -> bool:
        self.ap.text(f"Skipping invalid cmd #{self.item.command}", Severity.WARNING)
        return True


class ConditionDelay(DoCommand):
    def start(self) -> None:
        self.until_s = self.ap.time_s + self.item.param1

    def verify(self) -> bool:
        return self.ap.time_s >= self.until_s


class ConditionDistance(DoCommand):
    """Done once the vehicle is within param1 m of the navigation command's destination."""

    def verify(self) -> bool:
        return self.ap.mode_obj.wp_distance_m() < max(0.0, self.item.param1)


class ConditionYaw(DoCommand):
    """Turn to param1 deg (absolute, or relative when param4 = 1, direction param3) at param2
    deg/s (0: default); done within 2 deg of it."""

    def start(self) -> None:
        it = self.item
        self.ap.mode_obj.set_fixed_yaw(it.param1, it.param2, it.param3, it.param4 > 0)

    def verify(self) -> bool:
        return self.ap.mode_obj.fixed_yaw_reached()


class ChangeSpeed(DoCommand):
    def start(self) -> None:
        it = self.item
        if it.param2 > 0:
            self.ap.mode_obj.change_speed(it.param1, it.param2)
            self.ap.text(f"Mission: speed {it.param2:g} m/s")


class SetHome(DoCommand):
    """Here (param1 = 1, or lat = lon = 0), else the item's location in its frame
    (:func:`home_from_item`); a refusal is reported and the mission goes on, as in
    ArduPilot."""

    def start(self) -> None:
        ap, item = self.ap, self.item
        if item.param1 == 1 or not item.has_position:
            if ap.location is None:
                ap.text(f"Mission: {item.seq} DO_SET_HOME refused: no position estimate", Severity.WARNING)
                return
            ap.set_home_here()
            return
        loc, why = home_from_item(item, ap.home, ap.origin)
        result = ap.set_home(loc) if loc is not None else None
        if result is None or not result.ok:
            reason = why if loc is None else result.reason
            ap.text(f"Mission: {item.seq} DO_SET_HOME refused: {reason}", Severity.WARNING)


class RegionOfInterest(DoCommand):
    """DO_SET_ROI / DO_SET_ROI_LOCATION / DO_SET_ROI_NONE: the gimbal points at the
    location and, when it cannot pan, the vehicle turns to it (ArduCopter AutoYaw::set_roi);
    no location turns the ROI off."""

    def start(self) -> None:
        loc = None if self.item.command == C.DO_SET_ROI_NONE else item_location(self.item, self.ap)
        self.ap.mount.set_roi_target(loc)
        self.ap.mode_obj.set_roi(loc, vehicle_yaws=not self.ap.mount.has_pan_control)


class RoiNextWaypoint(DoCommand):
    """DO_SET_ROI_WPNEXT_OFFSET: point at the next waypoint, offset by x = pitch, y = roll,
    z = yaw degrees (the yaw by the vehicle when the gimbal cannot pan)."""

    def start(self) -> None:
        it = self.item
        self.ap.mount.set_roi_next_waypoint(it.x, it.y, it.z)
        pan = self.ap.mount.has_pan_control
        self.ap.mode_obj.set_roi_next_waypoint(0.0 if pan else it.z, vehicle_yaws=not pan)


class MountControl(DoCommand):
    """DO_MOUNT_CONTROL: param1 pitch, param2 roll, param3 yaw (body frame), degrees; a
    gimbal that cannot pan leaves the yaw to the vehicle (ArduCopter do_mount_control)."""

    def start(self) -> None:
        it, mount = self.item, self.ap.mount
        if mount.present and not mount.has_pan_control and it.param3 != 0.0:
            self.ap.mode_obj.set_fixed_yaw(abs(it.param3), 0.0, 1.0 if it.param3 > 0 else -1.0, True)
        mount.set_angle_target(it.param2, it.param1, it.param3, earth_frame_yaw=False)


class GimbalPitchYaw(DoCommand):
    """DO_GIMBAL_MANAGER_PITCHYAW: angles (param1 pitch, param2 yaw) or rates (param3,
    param4), flags in x (retract, neutral, yaw lock)."""

    def start(self) -> None:
        it, mount = self.item, self.ap.mount
        flags = int(it.x)
        if flags & GIMBAL_MANAGER_FLAGS_RETRACT:
            mount.set_mode(mount.RETRACT)
        elif flags & GIMBAL_MANAGER_FLAGS_NEUTRAL:
            mount.set_mode(mount.NEUTRAL)
        elif abs(it.param1) <= 90.0 and abs(it.param2) <= 360.0:
            mount.set_angle_target(0.0, it.param1, it.param2, bool(flags & GIMBAL_MANAGER_FLAGS_YAW_LOCK))
        else:
            mount.set_rate_target(it.param3, it.param4, bool(flags & GIMBAL_MANAGER_FLAGS_YAW_LOCK))


class CameraTriggerDistance(DoCommand):
    """DO_SET_CAM_TRIGG_DIST: a photo every param1 m (0: stop); param3 = 1 takes one now."""

    def start(self) -> None:
        cam = self.ap.camera
        cam.set_trigger_distance(self.item.param1)
        if self.item.param3 == 1:
            cam.take_picture()


class DigicamControl(DoCommand):
    """DO_DIGICAM_CONTROL: x (shooting command) = 1 takes a photo."""

    def start(self) -> None:
        if int(self.item.x) == 1:
            self.ap.camera.take_picture()


class ImageCapture(DoCommand):
    """IMAGE_START_CAPTURE (param2 interval s, param3 images: 1 or 0 with no interval = one
    photo, 0 = until stopped) and IMAGE_STOP_CAPTURE."""

    def start(self) -> None:
        it, cam = self.item, self.ap.camera
        if it.command == C.IMAGE_STOP_CAPTURE:
            cam.stop_capture()
        elif it.param3 == 1 or (it.param3 == 0 and it.param2 == 0):
            cam.take_picture()
        else:
            cam.take_multiple_pictures(it.param2, int(it.param3) if it.param3 > 0 else -1)


class ServoRelay(DoCommand):
    """DO_SET_SERVO / DO_REPEAT_SERVO / DO_SET_RELAY / DO_REPEAT_RELAY (AP_ServoRelayEvents)."""

    def start(self) -> None:
        it, sv = self.item, self.ap.servos
        if it.command == C.DO_SET_SERVO:
            sv.set_servo(int(it.param1), int(it.param2))
        elif it.command == C.DO_REPEAT_SERVO:
            sv.repeat_servo(int(it.param1), int(it.param2), int(it.param3), it.param4)
        elif it.command == C.DO_SET_RELAY:
            sv.set_relay(int(it.param1), int(it.param2))
        else:
            sv.repeat_relay(int(it.param1), int(it.param2), it.param3)


class Gripper(DoCommand):
    """DO_GRIPPER: param2 = 0 releases, 1 grabs (one gripper: param1 is ignored)."""

    def start(self) -> None:
        gripper = self.ap.servos.gripper
        if int(self.item.param2) == 0:
            gripper.release()
            self.ap.text("Gripper Released")
        elif int(self.item.param2) == 1:
            gripper.grab()
            self.ap.text("Gripper Grabbed")


class Parachute(DoCommand):
    """DO_PARACHUTE: param1 0 disable, 1 enable, 2 release."""

    def start(self) -> None:
        chute = self.ap.servos.parachute
        action = int(self.item.param1)
        if action in (0, 1):
            chute.enabled = bool(action)
        elif action == 2:
            chute.release()


class FenceEnable(DoCommand):
    """DO_FENCE_ENABLE: param1 0 disables, 1 enables the fence (2, the floor only: no floor
    here)."""

    def start(self) -> None:
        action = int(self.item.param1)
        if action in (FENCE_DISABLE, FENCE_ENABLE):
            self.ap.params.set("FENCE_ENABLE", action)
            self.ap.text(f"Fence {'enabled' if action else 'disabled'}")


class AuxFunction(DoCommand):
    """DO_AUX_FUNCTION: param1 the RCx_OPTION function, param2 the switch position."""

    def start(self) -> None:
        ap = self.ap
        function, pos = int(self.item.param1), int(self.item.param2)
        if pos not in (SWITCH_LOW, SWITCH_MIDDLE, SWITCH_HIGH):
            return
        high = pos == SWITCH_HIGH
        if function == AUX_CAMERA_TRIGGER and high:
            ap.camera.take_picture()
        elif function == AUX_GRIPPER and pos != SWITCH_MIDDLE:
            (ap.servos.gripper.grab if high else ap.servos.gripper.release)()
        elif function == AUX_PARACHUTE_RELEASE and high:
            ap.servos.parachute.release()
        else:
            log.debug("aux function %d (switch %d) does nothing here", function, pos)


class GuidedLimits(DoCommand):
    """DO_GUIDED_LIMITS for the next NAV_GUIDED_ENABLE: param1 timeout s, param2/3 altitude
    min/max m (above home), param4 horizontal distance m (0: no limit)."""

    def start(self) -> None:
        lim = self.runner.guided_limits
        it = self.item
        lim.timeout_s, lim.alt_min_m, lim.alt_max_m, lim.horiz_max_m = it.param1, it.param2, it.param3, it.param4


class ResumeRepeatDistance(DoCommand):
    def start(self) -> None:
        self.ap.text(f"Resume repeat dist set to {max(0, int(self.item.param1))} m")


DO_HANDLERS: dict[int, type[DoCommand]] = {
    C.CONDITION_DELAY: ConditionDelay, C.CONDITION_DISTANCE: ConditionDistance,
    C.CONDITION_YAW: ConditionYaw, C.DO_CHANGE_SPEED: ChangeSpeed, C.DO_SET_HOME: SetHome,
    C.DO_SET_ROI: RegionOfInterest, C.DO_SET_ROI_LOCATION: RegionOfInterest,
    C.DO_SET_ROI_NONE: RegionOfInterest, C.DO_SET_ROI_WPNEXT_OFFSET: RoiNextWaypoint,
    C.DO_MOUNT_CONTROL: MountControl, C.DO_GIMBAL_MANAGER_PITCHYAW: GimbalPitchYaw,
    C.DO_SET_CAM_TRIGG_DIST: CameraTriggerDistance, C.DO_DIGICAM_CONTROL: DigicamControl,
    C.DO_DIGICAM_CONFIGURE: DoCommand, C.IMAGE_START_CAPTURE: ImageCapture,
    C.IMAGE_STOP_CAPTURE: ImageCapture, C.DO_SET_SERVO: ServoRelay, C.DO_REPEAT_SERVO: ServoRelay,
    C.DO_SET_RELAY: ServoRelay, C.DO_REPEAT_RELAY: ServoRelay, C.DO_GRIPPER: Gripper,
    C.DO_PARACHUTE: Parachute, C.DO_FENCE_ENABLE: FenceEnable, C.DO_AUX_FUNCTION: AuxFunction,
    C.DO_GUIDED_LIMITS: GuidedLimits, C.DO_LAND_START: DoCommand, C.DO_RETURN_PATH_START: DoCommand,
    C.DO_SET_RESUME_REPEAT_DIST: ResumeRepeatDistance, C.DO_SPRAYER: DoCommand,
    C.DO_SEND_SCRIPT_MESSAGE: DoCommand,
}
