"""ArduPilot's mission command set: which MAV_CMD a mission may hold and what its fields mean.

The table follows AP_Mission (``mavlink_int_to_mission_cmd``, ``stored_in_location``,
``sanity_check_params``, ``is_nav_cmd``) of ArduPilot master: every command listed here is
stored when uploaded, any other is refused with MAV_MISSION_UNSUPPORTED.  Storing is not
acting: which of them a vehicle executes is its mission executor's business (the do and
condition handlers of :mod:`autopilot.mission.do_commands`, the navigation handlers of a
vehicle room); the rest are stored, skipped in flight, and reported as ArduPilot does.

Vehicle independent -- the fixed-wing room reads the same table.
"""
from __future__ import annotations

from dataclasses import dataclass

NAV, DO, CONDITION = "nav", "do", "condition"

# MAV_CMD values (MAVLink common / ardupilotmega)
NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_LOITER_TURNS, NAV_LOITER_TIME = 16, 17, 18, 19
NAV_RETURN_TO_LAUNCH, NAV_LAND, NAV_TAKEOFF = 20, 21, 22
NAV_CONTINUE_AND_CHANGE_ALT, NAV_LOITER_TO_ALT = 30, 31
NAV_SPLINE_WAYPOINT, NAV_ALTITUDE_WAIT, NAV_VTOL_TAKEOFF, NAV_VTOL_LAND = 82, 83, 84, 85
NAV_GUIDED_ENABLE, NAV_DELAY, NAV_PAYLOAD_PLACE = 92, 93, 94
NAV_SET_YAW_SPEED, NAV_SCRIPT_TIME, NAV_ATTITUDE_TIME = 213, 42702, 42703
CONDITION_DELAY, CONDITION_DISTANCE, CONDITION_YAW = 112, 114, 115
DO_JUMP, DO_CHANGE_SPEED, DO_SET_HOME = 177, 178, 179
DO_SET_RELAY, DO_REPEAT_RELAY, DO_SET_SERVO, DO_REPEAT_SERVO = 181, 182, 183, 184
DO_RETURN_PATH_START, DO_LAND_START, DO_GO_AROUND = 188, 189, 191
DO_PAUSE_CONTINUE, DO_SET_REVERSE = 193, 194
DO_SET_ROI_LOCATION, DO_SET_ROI_WPNEXT_OFFSET, DO_SET_ROI_NONE, DO_SET_ROI = 195, 196, 197, 201
DO_DIGICAM_CONFIGURE, DO_DIGICAM_CONTROL, DO_MOUNT_CONTROL = 202, 203, 205
DO_SET_CAM_TRIGG_DIST, DO_FENCE_ENABLE, DO_PARACHUTE = 206, 207, 208
DO_INVERTED_FLIGHT, DO_GRIPPER, DO_AUTOTUNE_ENABLE = 210, 211, 212
DO_SET_RESUME_REPEAT_DIST, DO_SPRAYER, DO_SEND_SCRIPT_MESSAGE, DO_AUX_FUNCTION = 215, 216, 217, 218
DO_GUIDED_LIMITS, DO_ENGINE_CONTROL = 222, 223
SET_CAMERA_ZOOM, SET_CAMERA_FOCUS, SET_CAMERA_SOURCE = 531, 532, 534
DO_GIMBAL_MANAGER_PITCHYAW = 1000
IMAGE_START_CAPTURE, IMAGE_STOP_CAPTURE = 2000, 2001
VIDEO_START_CAPTURE, VIDEO_STOP_CAPTURE = 2500, 2501
DO_VTOL_TRANSITION, DO_WINCH = 3000, 42600


@dataclass(frozen=True)
class Command:
    """One mission command as AP_Mission stores it.

    ``location``: x/y/z are latitude/longitude/altitude in the item's frame (ArduPilot's
    ``stored_in_location``: the position is checked and the frame must be a global one);
    the other commands' x/y carry plain numbers (a shooting command, angle offsets, flags),
    sent as they are in MISSION_ITEM_INT -- as MAVProxy does (MAVLink's ``hasLocation``)
    and QGroundControl for its MAV_FRAME_MISSION items.  ``nan_params``: the params (1-4)
    that may be NaN, "unchanged" (``sanity_check_params``)."""

    id: int
    name: str
    kind: str
    location: bool = False
    nan_params: tuple[int, ...] = ()


def _table(*commands: Command) -> dict[int, Command]:
    return {c.id: c for c in commands}


COMMANDS: dict[int, Command] = _table(
    Command(NAV_WAYPOINT, "WAYPOINT", NAV, location=True, nan_params=(4,)),
    Command(NAV_LOITER_UNLIM, "LOITER_UNLIM", NAV, location=True),
    Command(NAV_LOITER_TURNS, "LOITER_TURNS", NAV, location=True),
    Command(NAV_LOITER_TIME, "LOITER_TIME", NAV, location=True),
    Command(NAV_RETURN_TO_LAUNCH, "RETURN_TO_LAUNCH", NAV),
    Command(NAV_LAND, "LAND", NAV, location=True, nan_params=(4,)),
    Command(NAV_TAKEOFF, "TAKEOFF", NAV, location=True, nan_params=(4,)),
    Command(NAV_CONTINUE_AND_CHANGE_ALT, "CONTINUE_AND_CHANGE_ALT", NAV, location=True),
    Command(NAV_LOITER_TO_ALT, "LOITER_TO_ALT", NAV, location=True),
    Command(NAV_SPLINE_WAYPOINT, "SPLINE_WAYPOINT", NAV, location=True),
    Command(NAV_ALTITUDE_WAIT, "ALTITUDE_WAIT", NAV),
    Command(NAV_VTOL_TAKEOFF, "VTOL_TAKEOFF", NAV, location=True, nan_params=(4,)),
    Command(NAV_VTOL_LAND, "VTOL_LAND", NAV, location=True, nan_params=(3, 4)),
    Command(NAV_GUIDED_ENABLE, "GUIDED_ENABLE", NAV, location=True),
    Command(NAV_DELAY, "DELAY", NAV),
    Command(NAV_PAYLOAD_PLACE, "PAYLOAD_PLACE", NAV, location=True),
    Command(NAV_SET_YAW_SPEED, "SET_YAW_SPEED", NAV),
    Command(NAV_SCRIPT_TIME, "SCRIPT_TIME", NAV),
    Command(NAV_ATTITUDE_TIME, "ATTITUDE_TIME", NAV),
    Command(CONDITION_DELAY, "CONDITION_DELAY", CONDITION),
    Command(CONDITION_DISTANCE, "CONDITION_DISTANCE", CONDITION),
    Command(CONDITION_YAW, "CONDITION_YAW", CONDITION),
    Command(DO_JUMP, "DO_JUMP", DO),
    Command(DO_CHANGE_SPEED, "DO_CHANGE_SPEED", DO),
    Command(DO_SET_HOME, "DO_SET_HOME", DO, location=True),
    Command(DO_SET_RELAY, "DO_SET_RELAY", DO),
    Command(DO_REPEAT_RELAY, "DO_REPEAT_RELAY", DO),
    Command(DO_SET_SERVO, "DO_SET_SERVO", DO),
    Command(DO_REPEAT_SERVO, "DO_REPEAT_SERVO", DO),
    Command(DO_RETURN_PATH_START, "DO_RETURN_PATH_START", DO, location=True),
    Command(DO_LAND_START, "DO_LAND_START", DO, location=True),
    Command(DO_GO_AROUND, "DO_GO_AROUND", DO, location=True),
    Command(DO_PAUSE_CONTINUE, "DO_PAUSE_CONTINUE", DO),
    Command(DO_SET_REVERSE, "DO_SET_REVERSE", DO),
    Command(DO_SET_ROI_LOCATION, "DO_SET_ROI_LOCATION", DO, location=True),
    Command(DO_SET_ROI_WPNEXT_OFFSET, "DO_SET_ROI_WPNEXT_OFFSET", DO),
    Command(DO_SET_ROI_NONE, "DO_SET_ROI_NONE", DO),
    Command(DO_SET_ROI, "DO_SET_ROI", DO, location=True),
    Command(DO_DIGICAM_CONFIGURE, "DO_DIGICAM_CONFIGURE", DO),
    Command(DO_DIGICAM_CONTROL, "DO_DIGICAM_CONTROL", DO),
    Command(DO_MOUNT_CONTROL, "DO_MOUNT_CONTROL", DO),
    Command(DO_SET_CAM_TRIGG_DIST, "DO_SET_CAM_TRIGG_DIST", DO),
    Command(DO_FENCE_ENABLE, "DO_FENCE_ENABLE", DO),
    Command(DO_PARACHUTE, "DO_PARACHUTE", DO),
    Command(DO_INVERTED_FLIGHT, "DO_INVERTED_FLIGHT", DO),
    Command(DO_GRIPPER, "DO_GRIPPER", DO),
    Command(DO_AUTOTUNE_ENABLE, "DO_AUTOTUNE_ENABLE", DO),
    Command(DO_SET_RESUME_REPEAT_DIST, "DO_SET_RESUME_REPEAT_DIST", DO),
    Command(DO_SPRAYER, "DO_SPRAYER", DO),
    Command(DO_SEND_SCRIPT_MESSAGE, "DO_SEND_SCRIPT_MESSAGE", DO),
    Command(DO_AUX_FUNCTION, "DO_AUX_FUNCTION", DO),
    Command(DO_GUIDED_LIMITS, "DO_GUIDED_LIMITS", DO),
    Command(DO_ENGINE_CONTROL, "DO_ENGINE_CONTROL", DO),
    Command(SET_CAMERA_ZOOM, "SET_CAMERA_ZOOM", DO),
    Command(SET_CAMERA_FOCUS, "SET_CAMERA_FOCUS", DO),
    Command(SET_CAMERA_SOURCE, "SET_CAMERA_SOURCE", DO),
    Command(DO_GIMBAL_MANAGER_PITCHYAW, "DO_GIMBAL_MANAGER_PITCHYAW", DO),
    Command(IMAGE_START_CAPTURE, "IMAGE_START_CAPTURE", DO),
    Command(IMAGE_STOP_CAPTURE, "IMAGE_STOP_CAPTURE", DO),
    Command(VIDEO_START_CAPTURE, "VIDEO_START_CAPTURE", DO),
    Command(VIDEO_STOP_CAPTURE, "VIDEO_STOP_CAPTURE", DO),
    Command(DO_VTOL_TRANSITION, "DO_VTOL_TRANSITION", DO),
    Command(DO_WINCH, "DO_WINCH", DO),
)
NAV_COMMANDS = {c.id: c.name for c in COMMANDS.values() if c.kind == NAV}
LOCATION_ALT_MAX_M = 83_000.0          # ArduPilot LOCATION_ALT_MAX_M: the 24-bit cm altitude


def command(cmd_id: int) -> Command | None:
    return COMMANDS.get(cmd_id)


def command_name(cmd_id: int) -> str:
    c = COMMANDS.get(cmd_id)
    return c.name if c is not None else str(cmd_id)


def xy_is_latlon(cmd_id: int) -> bool:
    """Whether MISSION_ITEM_INT x/y of this command are degE7 coordinates."""
    c = COMMANDS.get(cmd_id)
    return c is None or c.location
