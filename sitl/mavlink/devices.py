"""The camera's and the gimbal's MAVLink: CAMERA_FEEDBACK (ArduPilot's, one per photo,
with the autopilot's estimate at the shutter) and CAMERA_TRIGGER (PX4's shutter message,
which ground stations also log), and GIMBAL_DEVICE_ATTITUDE_STATUS -- what ArduPilot's
AP_Mount sends in the EXTRA3 stream (MOUNT_STATUS is gone since 4.3).  The gimbal's
attitude is the simulated device's (truth): roll and pitch in the earth frame, yaw
relative to the vehicle, as ArduPilot flags it."""
from __future__ import annotations

import math

from sitl.mavlink.codec import mavlink as M
from sitl.mavlink.state import VehicleLink, deg_e7
from vehicles.rotation import euler_to_quat

GIMBAL_DEVICE_ID = 1            # ArduPilot: instance + 1
CAMERA_INDEX = 0


def camera_feedback(link: VehicleLink, photo: dict) -> bytes:
    """CAMERA_FEEDBACK of a photo's event data (estimated position, vehicle attitude in deg)."""
    yaw_deg = math.degrees(photo["yaw"]) % 360.0
    return link.encoder.camera_feedback(
        int(round(photo["time_s"] * 1e6)), 0, CAMERA_INDEX, int(photo["index"]),
        deg_e7(photo["lat"]), deg_e7(photo["lon"]), float(photo["alt_msl"]), float(photo["alt_rel"]),
        math.degrees(photo["roll"]), math.degrees(photo["pitch"]), yaw_deg, 0.0,
        M.CAMERA_FEEDBACK_PHOTO, int(photo["index"]))


def camera_trigger(link: VehicleLink, photo: dict) -> bytes:
    return link.encoder.camera_trigger(int(round(photo["time_s"] * 1e6)), int(photo["index"]))


def gimbal_device_attitude_status(link: VehicleLink) -> bytes | None:
    ap = link.ap
    if not ap.mount.present:
        return None
    roll, pitch, cam_yaw = link.sim.devices.camera_attitude()
    yaw_bf = (cam_yaw - link.sim.aircraft.euler[2] + math.pi) % (2 * math.pi) - math.pi
    q = euler_to_quat(roll, pitch, yaw_bf)
    flags = (M.GIMBAL_DEVICE_FLAGS_ROLL_LOCK | M.GIMBAL_DEVICE_FLAGS_PITCH_LOCK
             | M.GIMBAL_DEVICE_FLAGS_YAW_IN_VEHICLE_FRAME)
    if ap.mount.mode == ap.mount.RETRACT:
        flags |= M.GIMBAL_DEVICE_FLAGS_RETRACT
    elif ap.mount.mode == ap.mount.NEUTRAL:
        flags |= M.GIMBAL_DEVICE_FLAGS_NEUTRAL
    nan = float("nan")
    return link.encoder.gimbal_device_attitude_status(0, 0, link.time_boot_ms, flags, [float(v) for v in q],
                                                      nan, nan, nan, 0, nan, nan, GIMBAL_DEVICE_ID)
