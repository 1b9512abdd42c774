"""The geofence (ArduPilot AC_Fence): which fences are on, which are breached, how far
outside, and whether a destination lies inside -- positions relative to home.

FENCE_TYPE bits as AC_FENCE_TYPE_*: 1 maximum altitude above home (FENCE_ALT_MAX), 2 a
circle of FENCE_RADIUS around home, 4 the uploaded inclusion polygons and circles (on
only while some are uploaded, as AC_Fence::present; the vehicle must be inside each, as
AC_PolyFence_loader::breached).  Names in messages are
AC_Fence::get_fence_names' ("Max Alt fence", "Max Alt and Circle fences").
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.api import AutopilotApi

FENCE_ALT_MAX, FENCE_CIRCLE, FENCE_POLYGON = 1, 2, 4
FENCE_NAMES = ((FENCE_ALT_MAX, "Max Alt"), (FENCE_CIRCLE, "Circle"), (FENCE_POLYGON, "Polygon"))
GIVE_UP_DISTANCE_M = 100.0            # AC_FENCE_GIVE_UP_DISTANCE: further outside -> LAND


@dataclass(frozen=True)
class FenceRegion:
    """An inclusion polygon (vertices NE m from home) or circle (centre NE, radius m)."""

    polygon: tuple[tuple[float, float], ...] = ()
    center_ne: tuple[float, float] = (0.0, 0.0)
    radius_m: float = 0.0

    def contains(self, n: float, e: float) -> bool:
        if self.radius_m > 0.0:
            return math.hypot(n - self.center_ne[0], e - self.center_ne[1]) <= self.radius_m
        inside = False
        pts = self.polygon
        j = len(pts) - 1
        for i in range(len(pts)):
            (ni, ei), (nj, ej) = pts[i], pts[j]
            if (ei > e) != (ej > e) and n < (nj - ni) * (e - ei) / (ej - ei) + ni:
                inside = not inside
            j = i
        return inside


def fence_names(mask: int) -> str:
    """'Max Alt fence', 'Max Alt and Circle fences', 'Max Alt, Circle and Polygon fences'."""
    names = [name for bit, name in FENCE_NAMES if mask & bit]
    if not names:
        return ""
    text = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
    return text + (" fences" if len(names) > 1 else " fence")


def enabled_fences(ap: AutopilotApi, regions: list[FenceRegion]) -> int:
    """The FENCE_TYPE bits in force (0 with FENCE_ENABLE off)."""
    prm = ap.params
    if not prm["FENCE_ENABLE"]:
        return 0
    mask = int(prm["FENCE_TYPE"]) & (FENCE_ALT_MAX | FENCE_CIRCLE | FENCE_POLYGON)
    return mask if regions else mask & ~FENCE_POLYGON


def _outside(ap: AutopilotApi, regions, n: float, e: float, alt_m: float, mask: int) -> dict[int, float]:
    """Fence bit -> metres outside it (0 for a polygon) for a point NE from home at
    ``alt_m`` above home; only the breached fences of ``mask``."""
    prm = ap.params
    out: dict[int, float] = {}
    if mask & FENCE_ALT_MAX and alt_m > prm["FENCE_ALT_MAX"]:
        out[FENCE_ALT_MAX] = alt_m - prm["FENCE_ALT_MAX"]
    dist = math.hypot(n, e)
    if mask & FENCE_CIRCLE and dist > prm["FENCE_RADIUS"]:
        out[FENCE_CIRCLE] = dist - prm["FENCE_RADIUS"]
    if mask & FENCE_POLYGON and not all(r.contains(n, e) for r in regions):   # inside each
        out[FENCE_POLYGON] = 0.0
    return out


def breaches(ap: AutopilotApi, regions: list[FenceRegion]) -> dict[int, float]:
    """Breached fences of the vehicle now -> metres outside (empty without home/position)."""
    mask = enabled_fences(ap, regions)
    if not mask or ap.home is None or not ap.position_ok:
        return {}
    rel = ap.position_ned - ap.home_ned
    return _outside(ap, regions, float(rel[0]), float(rel[1]), ap.altitude_above_home_m, mask)


def destination_within(ap: AutopilotApi, regions: list[FenceRegion], pos_ned) -> bool:
    """AC_Fence::check_destination_within_fence for a NED target (from the EKF origin):
    below FENCE_ALT_MAX, within FENCE_RADIUS of home, inside an uploaded region."""
    mask = enabled_fences(ap, regions)
    if not mask or ap.home is None:
        return True
    n, e = pos_ned[0] - ap.home_ned[0], pos_ned[1] - ap.home_ned[1]
    return not _outside(ap, regions, float(n), float(e), float(ap.home_ned[2] - pos_ned[2]), mask)
