"""Missions: the command set ArduPilot stores (:mod:`~autopilot.mission.commands`), items
and their validation (:mod:`~autopilot.mission.items`), the cursor AUTO modes drive
(:mod:`~autopilot.mission.runner`) and what the do/condition commands do
(:mod:`~autopilot.mission.do_commands`).  Vehicle independent: a vehicle room adds only
its navigation commands."""
from autopilot.mission.commands import (COMMANDS, CONDITION_DELAY, CONDITION_DISTANCE,
                                        CONDITION_YAW, DO_CHANGE_SPEED, DO_DIGICAM_CONTROL,
                                        DO_GRIPPER, DO_JUMP, DO_LAND_START, DO_MOUNT_CONTROL,
                                        DO_SET_CAM_TRIGG_DIST, DO_SET_HOME, DO_SET_ROI,
                                        DO_SET_ROI_LOCATION, DO_SET_ROI_NONE, NAV_COMMANDS,
                                        NAV_DELAY, NAV_GUIDED_ENABLE, NAV_LAND, NAV_LOITER_TIME,
                                        NAV_LOITER_TURNS, NAV_LOITER_UNLIM, NAV_PAYLOAD_PLACE,
                                        NAV_RETURN_TO_LAUNCH, NAV_SPLINE_WAYPOINT, NAV_TAKEOFF,
                                        NAV_WAYPOINT, Command, command_name, xy_is_latlon)
from autopilot.mission.items import (EKF_ORIGIN_MAX_ALT_M, FENCE_CIRCLE_EXCLUSION,
                                     FENCE_CIRCLE_INCLUSION, FENCE_COMMANDS,
                                     FENCE_POLYGON_EXCLUSION, FENCE_POLYGON_INCLUSION,
                                     FENCE_RETURN_POINT, FRAME_GLOBAL, FRAME_GLOBAL_INT,
                                     FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_RELATIVE_ALT_INT,
                                     FRAME_MISSION, GLOBAL_FRAMES, HOME_FRAMES, LOCATION_FRAMES,
                                     RALLY_POINT, RELATIVE_FRAMES, SUPPORTED, Mission,
                                     MissionItem, MissionItemError, home_from_item, item_problem,
                                     validate, zero_unset_params)
from autopilot.mission.runner import GuidedLimits, MissionRunner

__all__ = [n for n in dir() if n.isupper() or n[0].isupper() or n in (
    "command_name", "xy_is_latlon", "home_from_item", "item_problem", "validate", "zero_unset_params")]
