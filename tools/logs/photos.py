"""Photos of a flight (the ``/camera/photos`` channel): how a survey turned out -- count,
spacing along and across the lines, ground-footprint overlap, geotag error -- and the
geotags as CSV.

Lines: runs of at least ``MIN_LINE_PHOTOS`` consecutive photos whose direction from one to
the next stays within ``LINE_TURN_DEG`` of the run's first step.  Along-track spacing is
the distance between consecutive photos of a line; across-track spacing the distance
between neighbouring parallel lines (their perpendicular offsets); frontal overlap the
shared area of consecutive footprints of a line over a footprint's area, side overlap that
of each photo with the nearest photo of the next parallel line.  Footprints are where the
image corners' rays meet flat ground at home, from the true camera attitude; distances
are true, horizontal.  Geotag error: the estimate the autopilot reported at the shutter
(what CAMERA_FEEDBACK carried) against where the camera truly was.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from skyloop.errors import LogError
from tools.logs.reader import FlightLog

TOPIC = "/camera/photos"
LINE_TURN_DEG = 20.0
MIN_LINE_PHOTOS = 3
EARTH_RADIUS_M = 6378137.0


def photos(flight: FlightLog) -> list[dict]:
    return flight.json(TOPIC) if TOPIC in flight.channels else []


def _stats(values) -> dict | None:
    v = np.asarray(values, float)
    if not len(v):
        return None
    return {"n": int(len(v)), "min": float(v.min()), "median": float(np.median(v)), "max": float(v.max())}


def lines_of(points: np.ndarray) -> list[list[int]]:
    """Indices of the straight runs (lines) in a sequence of NE points."""
    lines, run, heading = [], [0], None
    for i in range(1, len(points)):
        step = points[i] - points[i - 1]
        h = math.atan2(step[1], step[0]) if float(np.hypot(*step)) > 1e-6 else heading
        if heading is None or abs((h - heading + math.pi) % (2 * math.pi) - math.pi) <= math.radians(LINE_TURN_DEG):
            heading = h if heading is None else heading
            run.append(i)
            continue
        if len(run) >= MIN_LINE_PHOTOS:
            lines.append(run)
        run, heading = [i - 1, i], h
    if len(run) >= MIN_LINE_PHOTOS:
        lines.append(run)
    return lines


def _area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def _clip(subject: list, clip: np.ndarray) -> list:
    """Sutherland-Hodgman: the part of polygon ``subject`` inside convex polygon ``clip``."""
    sign = 1.0 if float(np.sum(clip[:, 0] * np.roll(clip[:, 1], -1) - np.roll(clip[:, 0], -1) * clip[:, 1])) > 0 else -1.0
    out = list(subject)
    for a, b in zip(clip, np.roll(clip, -1, axis=0)):
        def inside(p, a=a, b=b):
            return sign * ((b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])) >= 0.0
        src, out = out, []
        for k, p in enumerate(src):
            q = src[k - 1]
            if inside(p):
                if not inside(q):
                    out.append(_cross_point(q, p, a, b))
                out.append(p)
            elif inside(q):
                out.append(_cross_point(q, p, a, b))
        if not out:
            break
    return out


def _cross_point(p, q, a, b):
    d1, d2 = np.subtract(q, p), np.subtract(b, a)
    den = d1[0] * d2[1] - d1[1] * d2[0]
    t = ((a[0] - p[0]) * d2[1] - (a[1] - p[1]) * d2[0]) / den if den else 0.0
    return np.asarray(p, float) + d1 * t


def overlap(f1: np.ndarray, f2: np.ndarray) -> float:
    """Shared area of two convex footprints over the first one's area, 0..1."""
    a = _area(f1)
    inter = _clip(list(f1), f2)
    return _area(np.array(inter)) / a if a > 0 and len(inter) >= 3 else 0.0


def geotag_error_m(p: dict) -> float:
    e = p["estimate"]
    dn = math.radians(e["lat"] - p["true_latitude_deg"]) * EARTH_RADIUS_M
    de = math.radians(e["lon"] - p["true_longitude_deg"]) * EARTH_RADIUS_M * math.cos(math.radians(p["true_latitude_deg"]))
    return math.sqrt(dn * dn + de * de + (e["alt_msl"] - p["true_altitude_m"]) ** 2)


def survey(photo_list: list[dict]) -> dict:
    """Photo count, along/across-track spacing (m), frontal/side overlap (0..1), geotag error (m)."""
    if not photo_list:
        return {"count": 0}
    ne = np.array([p["true_position_ned_m"][0:2] for p in photo_list], float)
    feet = [np.array(p["footprint_ne_m"]) if len(p["footprint_ne_m"]) == 4 else None for p in photo_list]
    lines = lines_of(ne)
    along, frontal = [], []
    for line in lines:
        for i, j in zip(line[:-1], line[1:]):
            along.append(float(np.hypot(*(ne[j] - ne[i]))))
            if feet[i] is not None and feet[j] is not None:
                frontal.append(overlap(feet[i], feet[j]))
    across, side = [], []
    for l1, l2 in zip(lines[:-1], lines[1:]):
        u1, u2 = ne[l1[-1]] - ne[l1[0]], ne[l2[-1]] - ne[l2[0]]
        u1, u2 = u1 / np.hypot(*u1), u2 / np.hypot(*u2)
        if abs(float(u1 @ u2)) < math.cos(math.radians(LINE_TURN_DEG)):
            continue                                  # not neighbouring lines of one grid
        normal = np.array([-u1[1], u1[0]])
        across.append(abs(float(np.median(ne[l2] @ normal) - np.median(ne[l1] @ normal))))
        for i in l1:
            j = min(l2, key=lambda k: abs(float((ne[k] - ne[i]) @ u1)))
            if feet[i] is not None and feet[j] is not None:
                side.append(overlap(feet[i], feet[j]))
    return {"count": len(photo_list), "lines": len(lines), "along_track_m": _stats(along),
            "across_track_m": _stats(across), "frontal_overlap": _stats(frontal),
            "side_overlap": _stats(side), "geotag_error_m": _stats([geotag_error_m(p) for p in photo_list])}


def format_survey(s: dict) -> list[str]:
    if not s.get("count"):
        return []
    out = [f"  photos: {s['count']} in {s['lines']} lines"]
    for key, label, scale, unit in (("along_track_m", "along-track spacing", 1, "m"),
                                    ("across_track_m", "across-track spacing", 1, "m"),
                                    ("frontal_overlap", "frontal overlap", 100, "%"),
                                    ("side_overlap", "side overlap", 100, "%"),
                                    ("geotag_error_m", "geotag error", 1, "m")):
        st = s.get(key)
        if st:
            out.append(f"    {label}: median {st['median'] * scale:.2f} {unit} "
                       f"(min {st['min'] * scale:.2f}, max {st['max'] * scale:.2f}, n {st['n']})")
    return out


GEOTAG_COLUMNS = ["image", "time_s", "latitude_deg", "longitude_deg", "altitude_msl_m", "altitude_rel_m",
                  "roll_deg", "pitch_deg", "yaw_deg", "true_latitude_deg", "true_longitude_deg",
                  "true_altitude_msl_m", "camera_roll_deg", "camera_pitch_deg", "camera_yaw_deg", "error_m"]


def export_geotags(flight: FlightLog, out: Path) -> int:
    """One CSV row per photo: the geotag as the autopilot reported it (estimate; vehicle
    attitude), then the truth (camera position and attitude) and the difference."""
    rows = photos(flight)
    if not rows:
        raise LogError(f"{flight.path}: no photos recorded (no {TOPIC} channel), nothing to export")
    try:
        with open(out, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(GEOTAG_COLUMNS)
            for p in rows:
                e = p["estimate"]
                w.writerow([p["index"], f"{p['t_us'] * 1e-6:.3f}", f"{e['lat']:.8f}", f"{e['lon']:.8f}",
                            f"{e['alt_msl']:.3f}", f"{e['alt_rel']:.3f}",
                            *(f"{math.degrees(e[k]):.3f}" for k in ("roll", "pitch", "yaw")),
                            f"{p['true_latitude_deg']:.8f}", f"{p['true_longitude_deg']:.8f}",
                            f"{p['true_altitude_m']:.3f}",
                            *(f"{math.degrees(v):.3f}" for v in p["true_camera_euler_rad"]),
                            f"{geotag_error_m(p):.3f}"])
    except OSError as exc:
        raise LogError(f"--geotags {out}: cannot write: {exc.strerror or exc}") from None
    return len(rows)
