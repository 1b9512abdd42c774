"""The ``/camera/photos`` channel: one JSON message per photo of the simulated camera
(:class:`sitl.devices.Photo`) -- the autopilot's estimate at the shutter beside the truth
and the ground footprint -- what ``skyloop analyze`` measures a survey's spacing and
overlap from and ``skyloop export --geotags`` writes out."""
from __future__ import annotations

import json

from sitl.recording import foxglove_json as FJ

TOPIC = "/camera/photos"
_NUMBERS = {"type": "array", "items": {"type": "number"}}
SCHEMA = json.dumps({
    "title": "skyloop.Photo", "type": "object",
    "description": "A photo: estimate at the shutter (CAMERA_FEEDBACK) and truth; NED from the "
                   "simulation home, m; angles rad (3-2-1); footprint corners NE m on flat ground",
    "properties": {
        "index": {"type": "integer"}, "t_us": {"type": "integer"},
        "estimate": {"type": "object", "description": "lat, lon (deg), alt_msl, alt_rel (m), roll, pitch, yaw (rad), time_s"},
        "true_position_ned_m": _NUMBERS, "true_latitude_deg": {"type": "number"},
        "true_longitude_deg": {"type": "number"}, "true_altitude_m": {"type": "number"},
        "true_vehicle_euler_rad": _NUMBERS, "true_camera_euler_rad": _NUMBERS,
        "gimbal_joints_rad": _NUMBERS,
        "footprint_ne_m": {"type": "array", "items": _NUMBERS}}}).encode()


def encode(photo) -> bytes:
    return FJ.dumps(photo.to_dict())
