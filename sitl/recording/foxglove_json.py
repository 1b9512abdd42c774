"""Foxglove's well-known schemas (JSON-schema encoding) and the skyloop JSON channels.

Foxglove recognises ``foxglove.LocationFix`` (Map panel), ``foxglove.FrameTransforms``
(3D panel), ``foxglove.PoseInFrame`` (3D) and ``foxglove.Log`` (Log panel) by schema name;
the JSON schemas here follow the published ones field for field.

3D frames: ``map`` is east-north-up (Foxglove's default up axis), ``ned`` is the
simulation's earth frame at home (rotated from ``map`` by 180 deg about the NE diagonal),
``base_link`` is the vehicle body FRD (pose = truth position and attitude in ``ned``).
"""
from __future__ import annotations

import json
import math

import numpy as np
from numba import njit

from vehicles.geodesy import GeoPoint, ecef_to_geodetic, ned_to_ecef

_TIME = {"type": "object", "title": "time",
         "properties": {"sec": {"type": "integer", "minimum": 0},
                        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}}
_VEC3 = {"type": "object", "properties": {k: {"type": "number"} for k in "xyz"}}
_QUAT = {"type": "object", "properties": {k: {"type": "number"} for k in "xyzw"}}


def _schema(name: str, description: str, properties: dict) -> bytes:
    return json.dumps({"title": name, "description": description, "type": "object",
                       "properties": properties}).encode()


LOCATION_FIX = _schema("foxglove.LocationFix", "A navigation satellite fix", {
    "timestamp": _TIME, "frame_id": {"type": "string"}, "latitude": {"type": "number"},
    "longitude": {"type": "number"}, "altitude": {"type": "number"},
    "position_covariance": {"type": "array", "items": {"type": "number"}, "minItems": 9, "maxItems": 9},
    "position_covariance_type": {"type": "integer"}})
_FRAME_TRANSFORM = {"type": "object", "title": "foxglove.FrameTransform", "properties": {
    "timestamp": _TIME, "parent_frame_id": {"type": "string"}, "child_frame_id": {"type": "string"},
    "translation": _VEC3, "rotation": _QUAT}}
FRAME_TRANSFORMS = _schema("foxglove.FrameTransforms", "An array of FrameTransform messages",
                           {"transforms": {"type": "array", "items": _FRAME_TRANSFORM}})
POSE_IN_FRAME = _schema("foxglove.PoseInFrame", "A timestamped pose in a named frame", {
    "timestamp": _TIME, "frame_id": {"type": "string"},
    "pose": {"type": "object", "properties": {"position": _VEC3, "orientation": _QUAT}}})
LOG = _schema("foxglove.Log", "A log message", {
    "timestamp": _TIME, "level": {"type": "integer", "description": "1 debug 2 info 3 warning 4 error 5 fatal"},
    "message": {"type": "string"}, "name": {"type": "string"}, "file": {"type": "string"},
    "line": {"type": "integer", "minimum": 0}})
EVENT = _schema("skyloop.Event", "An autopilot event: arming, mode, mission, failsafe, text", {
    "t_us": {"type": "integer"}, "time_s": {"type": "number"}, "kind": {"type": "string"},
    "text": {"type": "string"}, "severity": {"type": "integer"}, "data": {"type": "object"}})
PARAMETER = _schema("skyloop.Parameter", "A parameter value at start or after a change", {
    "t_us": {"type": "integer"}, "name": {"type": "string"}, "value": {"type": "number"},
    "source": {"type": "string", "enum": ["start", "change"]}})
MISSION = _schema("skyloop.Mission", "The mission held by the autopilot (seq 0 = home)", {
    "t_us": {"type": "integer"}, "items": {"type": "array", "items": {"type": "object"}}})
ORIGIN = _schema("skyloop.Origin", "EKF origin, and where it lies in the truth NED frame", {
    "t_us": {"type": "integer"}, "latitude_deg": {"type": "number"}, "longitude_deg": {"type": "number"},
    "altitude_m": {"type": "number"}, "offset_ned_m": {"type": "array", "items": {"type": "number"}}})

# MAV_SEVERITY (0 emergency .. 7 debug) -> foxglove.Log level (1 debug .. 5 fatal)
LOG_LEVEL = {0: 5, 1: 5, 2: 5, 3: 4, 4: 3, 5: 2, 6: 2, 7: 1}
_HALF_SQRT2 = math.sqrt(0.5)
_STAMP = '{"sec":%d,"nsec":%d}'
_LOCATION = ('{"timestamp":' + _STAMP + ',"frame_id":"ned","latitude":%.9f,"longitude":%.9f,'
             '"altitude":%.3f,"position_covariance":[0,0,0,0,0,0,0,0,0],"position_covariance_type":0}')
_MAP_NED = ('{"timestamp":' + _STAMP + ',"parent_frame_id":"map","child_frame_id":"ned",'
            '"translation":{"x":0,"y":0,"z":0},"rotation":{"x":' + repr(_HALF_SQRT2) + ',"y":'
            + repr(_HALF_SQRT2) + ',"z":0,"w":0}}')
_BODY = ('{"timestamp":' + _STAMP + ',"parent_frame_id":"ned","child_frame_id":"base_link",'
         '"translation":{"x":%.4f,"y":%.4f,"z":%.4f},"rotation":{"x":%.6f,"y":%.6f,"z":%.6f,"w":%.6f}}')
_POSE = ('{"timestamp":' + _STAMP + ',"frame_id":"ned","pose":{"position":{"x":%.4f,"y":%.4f,"z":%.4f},'
         '"orientation":{"x":%.6f,"y":%.6f,"z":%.6f,"w":%.6f}}}')


def _stamp(t_us: int) -> tuple[int, int]:
    return t_us // 1_000_000, (t_us % 1_000_000) * 1000


@njit(cache=True)
def ned_to_geodetic_nb(lat0_deg: float, lon0_deg: float, alt0_m: float, ned: np.ndarray) -> np.ndarray:
    """(N, 3) NED m from a home -> (N, 3) [lat deg, lon deg, alt m]:
    :func:`vehicles.geodesy.ned_to_geodetic` over a batch, on the same compiled pieces."""
    out = np.empty((len(ned), 3))
    for i in range(len(ned)):
        x, y, z = ned_to_ecef(lat0_deg, lon0_deg, alt0_m, ned[i, 0], ned[i, 1], ned[i, 2])
        out[i, 0], out[i, 1], out[i, 2] = ecef_to_geodetic(x, y, z)
    return out


def location_fixes(home: GeoPoint, t_us: np.ndarray, pos_ned: np.ndarray) -> list[bytes]:
    """foxglove.LocationFix of each truth position (N,), (N, 3) NED m from ``home``."""
    geo = ned_to_geodetic_nb(home.lat_deg, home.lon_deg, home.alt_m, np.ascontiguousarray(pos_ned))
    return [(_LOCATION % (*_stamp(t), la, lo, al)).encode()
            for t, (la, lo, al) in zip(t_us.tolist(), geo.tolist())]


def frame_transforms(t_us: np.ndarray, pos_ned: np.ndarray, q: np.ndarray) -> list[bytes]:
    """foxglove.FrameTransforms: map -> ned (static) and ned -> base_link (truth pose)."""
    out = []
    for t, p, qq in zip(t_us.tolist(), pos_ned.tolist(), q.tolist()):
        s = _stamp(t)
        body = _BODY % (*s, p[0], p[1], p[2], qq[1], qq[2], qq[3], qq[0])
        out.append(('{"transforms":[' + _MAP_NED % s + "," + body + "]}").encode())
    return out


def poses(t_us: np.ndarray, pos_ned: np.ndarray, q: np.ndarray) -> list[bytes]:
    """foxglove.PoseInFrame in ``ned`` (the estimate, moved into the truth frame)."""
    return [(_POSE % (*_stamp(t), p[0], p[1], p[2], qq[1], qq[2], qq[3], qq[0])).encode()
            for t, p, qq in zip(t_us.tolist(), pos_ned.tolist(), q.tolist())]


def log_line(t_us: int, severity: int, text: str, name: str) -> bytes:
    sec, nsec = _stamp(t_us)
    return json.dumps({"timestamp": {"sec": sec, "nsec": nsec}, "level": LOG_LEVEL.get(severity, 2),
                       "message": text, "name": name, "file": "", "line": 0}).encode()


def dumps(obj: dict) -> bytes:
    """Compact JSON of a plain object (NaN/inf become null: JSON has neither)."""
    return json.dumps(obj, separators=(",", ":"), default=_default).encode()


def _default(value):
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating,)):
        return float(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    if hasattr(value, "value"):
        return value.value
    return str(value)
