"""QGroundControl ``.plan`` files (its native JSON format, "Plan File Format" of the QGC dev
guide and src/MissionManager): the mission's simple items, the items its complex items
carry, the geofence and the rally points, as the MissionItems QGC would upload.

* ``SimpleItem``: command, frame, params (``null`` = NaN, "unchanged"), autoContinue; a
  DO_JUMP's param1 names the target's ``doJumpId`` and becomes its sequence number, as
  QGC's MissionController does on load.
* ``survey`` and ``CorridorScan`` (TransectStyleComplexItem): their generated items,
  saved under ``TransectStyleComplexItem.Items``.  A plan holding only the definition
  (polygon, camera) is refused with a clear error: skyloop does not re-plan transects.
* ``StructureScan``: QGC never saves its items; they are generated here the way
  StructureScanComplexItem::appendMissionItems does (the polygon pushed out by the camera
  distance, an entrance waypoint, DO_SET_ROI_WPNEXT_OFFSET toward the structure, layers of
  waypoints with the camera triggering by distance, DO_SET_ROI_NONE, the exit waypoint).
* ``geoFence``: inclusion/exclusion polygons and circles; ``rallyPoints``: points with
  altitudes above home.

Sequence 0 is the planned home position (``plannedHomePosition``).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from autopilot.location import Location
from autopilot.mission import (DO_JUMP, FENCE_CIRCLE_EXCLUSION, FENCE_CIRCLE_INCLUSION,
                               FENCE_POLYGON_EXCLUSION, FENCE_POLYGON_INCLUSION, FENCE_RETURN_POINT,
                               FRAME_GLOBAL, FRAME_GLOBAL_RELATIVE_ALT, FRAME_MISSION, RALLY_POINT,
                               MissionItem, zero_unset_params)
from autopilot.mission import commands as C
from skyloop.errors import MissionError

TRANSECT_TYPES = ("survey", "CorridorScan")
STRUCTURE_SCAN = "StructureScan"
NAN = float("nan")


@dataclass
class Plan:
    """A plan's lists: mission (seq 0 = home), fence and rally items (seq from 0)."""

    mission: list[MissionItem]
    fence: list[MissionItem] = field(default_factory=list)
    rally: list[MissionItem] = field(default_factory=list)


class _Items:
    """Collects the flattened mission items with their doJumpIds."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.rows: list[tuple[int | None, MissionItem]] = []

    def add(self, command: int, frame: int, params, autocontinue: bool = True, jump_id=None) -> None:
        p = [NAN if v is None else float(v) for v in params]
        if len(p) != 7:
            raise MissionError(f"{self.source}: mission item {len(self.rows) + 1}: expected 7 params, got {len(p)}")
        seq = len(self.rows) + 1
        self.rows.append((jump_id, MissionItem(seq, int(command), int(frame), *p, autocontinue=int(bool(autocontinue)))))


def _err(source: str, where: str, what: str) -> MissionError:
    return MissionError(f"{source}: {where}: {what}")


def _simple(items: _Items, obj: dict, where: str) -> None:
    try:
        items.add(obj["command"], obj.get("frame", FRAME_MISSION), obj["params"],
                  obj.get("autoContinue", True), obj.get("doJumpId"))
    except (KeyError, TypeError, ValueError) as exc:
        raise _err(items.source, where, f"not a QGC SimpleItem ({type(exc).__name__}: {exc})") from None


def _complex(items: _Items, obj: dict, where: str) -> None:
    kind = obj.get("complexItemType", "?")
    if kind in TRANSECT_TYPES:
        generated = (obj.get("TransectStyleComplexItem") or {}).get("Items") or []
        if not generated:
            raise _err(items.source, where,
                       f"the {kind} holds only its definition (polygon, camera) and not the mission items "
                       f"QGroundControl generates from it (TransectStyleComplexItem.Items); skyloop does not "
                       f"plan transects itself -- open the plan in QGroundControl and save it again")
        for k, sub in enumerate(generated):
            _simple(items, sub, f"{where} ({kind} item {k + 1})")
    elif kind == STRUCTURE_SCAN:
        for command, frame, params in structure_scan_items(obj, items.source, where):
            items.add(command, frame, params)
    else:
        raise _err(items.source, where, f"complex item type {kind!r} is not supported "
                   f"(survey, CorridorScan and StructureScan are)")


def _home(mission: dict, source: str) -> MissionItem:
    home = mission.get("plannedHomePosition")
    if not (isinstance(home, list) and len(home) == 3 and all(isinstance(v, (int, float)) for v in home)):
        raise MissionError(f"{source}: mission.plannedHomePosition: expected [latitude, longitude, altitude AMSL]")
    return MissionItem(0, C.NAV_WAYPOINT, FRAME_GLOBAL, x=float(home[0]), y=float(home[1]), z=float(home[2]))


def mission_items(data: dict, source: str) -> list[MissionItem]:
    mission = data.get("mission")
    if not isinstance(mission, dict) or not isinstance(mission.get("items"), list):
        raise MissionError(f"{source}: no mission.items list: not a QGC plan")
    items = _Items(source)
    for k, obj in enumerate(mission["items"]):
        where = f"mission item {k + 1}"
        kind = obj.get("type") if isinstance(obj, dict) else None
        if kind == "SimpleItem":
            _simple(items, obj, where)
        elif kind == "ComplexItem":
            _complex(items, obj, where)
        else:
            raise _err(source, where, f"unknown item type {kind!r} (SimpleItem or ComplexItem)")
    by_jump_id = {jid: it.seq for jid, it in items.rows if jid is not None}
    out = [_home(mission, source)]
    for _, it in items.rows:
        if it.command == DO_JUMP:
            target = by_jump_id.get(int(it.param1))
            if target is None:
                raise _err(source, f"mission item {it.seq} (DO_JUMP)", f"no item has doJumpId {int(it.param1)}")
            it = MissionItem(it.seq, it.command, it.frame, float(target), it.param2, it.param3, it.param4,
                             it.x, it.y, it.z, autocontinue=it.autocontinue)
        out.append(zero_unset_params(it))
    return out


def fence_items(data: dict, source: str) -> list[MissionItem]:
    fence = data.get("geoFence") or {}
    out: list[MissionItem] = []
    try:
        for poly in fence.get("polygons", []):
            cmd = FENCE_POLYGON_INCLUSION if poly.get("inclusion", True) else FENCE_POLYGON_EXCLUSION
            pts = poly["polygon"]
            for lat, lon in pts:
                out.append(MissionItem(len(out), cmd, FRAME_GLOBAL, param1=float(len(pts)), x=lat, y=lon))
        for circ in fence.get("circles", []):
            cmd = FENCE_CIRCLE_INCLUSION if circ.get("inclusion", True) else FENCE_CIRCLE_EXCLUSION
            c = circ["circle"]
            out.append(MissionItem(len(out), cmd, FRAME_GLOBAL, param1=float(c["radius"]),
                                   x=float(c["center"][0]), y=float(c["center"][1])))
        breach = fence.get("breachReturn")
        if breach:
            out.append(MissionItem(len(out), FENCE_RETURN_POINT, FRAME_GLOBAL_RELATIVE_ALT,
                                   x=float(breach[0]), y=float(breach[1]), z=float(breach[2]) if len(breach) > 2 else 0.0))
    except (KeyError, TypeError, ValueError) as exc:
        raise MissionError(f"{source}: geoFence: {type(exc).__name__}: {exc}") from None
    return out


def rally_items(data: dict, source: str) -> list[MissionItem]:
    rally = data.get("rallyPoints") or {}
    try:
        return [MissionItem(i, RALLY_POINT, FRAME_GLOBAL_RELATIVE_ALT, x=float(p[0]), y=float(p[1]), z=float(p[2]))
                for i, p in enumerate(rally.get("points", []))]
    except (IndexError, TypeError, ValueError) as exc:
        raise MissionError(f"{source}: rallyPoints: {type(exc).__name__}: {exc}") from None


def plan_from_json(data, source: str = "plan") -> Plan:
    if not isinstance(data, dict) or data.get("fileType") != "Plan":
        raise MissionError(f"{source}: not a QGC plan (fileType is not \"Plan\")")
    return Plan(mission_items(data, source), fence_items(data, source), rally_items(data, source))


def load_plan(path: str | Path) -> Plan:
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise MissionError(f"{path}: cannot read: {exc}") from None
    except json.JSONDecodeError as exc:
        raise MissionError(f"{path}: not JSON ({exc})") from None
    return plan_from_json(data, str(path))


# -- structure scans ------------------------------------------------------------------------
def _need(obj: dict, key: str, source: str, where: str):
    if key not in obj:
        raise _err(source, where, f"StructureScan without {key!r}")
    return obj[key]


def offset_polygon(vertices: list[tuple[float, float]], distance_m: float) -> list[tuple[float, float]]:
    """QGCMapPolygon::offset: each edge moved ``distance_m`` outward (the polygon made
    clockwise first), the new vertices where consecutive moved edges meet (lat, lon)."""
    origin = Location(vertices[0][0], vertices[0][1], 0.0)
    ne = [origin.offset_ned(Location(lat, lon, 0.0))[0:2] for lat, lon in vertices]
    area2 = sum(ne[i][1] * ne[(i + 1) % len(ne)][0] - ne[(i + 1) % len(ne)][1] * ne[i][0] for i in range(len(ne)))
    if area2 > 0:                          # counter-clockwise seen from above: walk it the other way
        ne = [ne[0]] + ne[:0:-1]
    edges = []
    for i in range(len(ne)):
        (n0, e0), (n1, e1) = ne[i], ne[(i + 1) % len(ne)]
        length = math.hypot(n1 - n0, e1 - e0)
        if length < 1e-6:
            continue
        # outward for a clockwise polygon: the left of the direction of travel
        on, oe = (e1 - e0) / length * distance_m, -(n1 - n0) / length * distance_m
        edges.append(((n0 + on, e0 + oe), (n1 + on, e1 + oe)))
    out = []
    for i in range(len(edges)):
        (a0, a1), (b0, b1) = edges[i - 1], edges[i]
        da, db = (a1[0] - a0[0], a1[1] - a0[1]), (b1[0] - b0[0], b1[1] - b0[1])
        den = da[0] * db[1] - da[1] * db[0]
        if abs(den) < 1e-9:
            n, e = b0
        else:
            t = ((b0[0] - a0[0]) * db[1] - (b0[1] - a0[1]) * db[0]) / den
            n, e = a0[0] + da[0] * t, a0[1] + da[1] * t
        loc = origin.moved(n, e)
        out.append((loc.lat_deg, loc.lon_deg))
    return out


def structure_scan_items(obj: dict, source: str, where: str) -> list[tuple[int, int, list]]:
    """(command, frame, params) of a StructureScan, as QGC generates them (version 3)."""
    cam = _need(obj, "CameraCalc", source, where)
    polygon = _need(obj, "polygon", source, where)
    if not isinstance(polygon, list) or len(polygon) < 3:
        raise _err(source, where, "StructureScan polygon needs at least 3 vertices")
    layers = int(_need(obj, "Layers", source, where))
    height = float(_need(obj, "StructureHeight", source, where))
    bottom = float(_need(obj, "ScanBottomAlt", source, where))
    entrance = float(_need(obj, "EntranceAltitude", source, where))
    pitch = float(obj.get("GimbalPitch", 0.0))
    from_top = bool(obj.get("StartFromTop", False))
    frontal = float(_need(cam, "AdjustedFootprintFrontal", source, where + " CameraCalc"))
    side = float(_need(cam, "AdjustedFootprintSide", source, where + " CameraCalc"))
    distance = float(_need(cam, "DistanceToSurface", source, where + " CameraCalc"))
    if layers < 1 or frontal <= 0 or side <= 0 or distance <= 0:
        raise _err(source, where, "StructureScan needs Layers >= 1 and positive footprints and distance")
    flight = offset_polygon([(float(p[0]), float(p[1])) for p in polygon], distance)
    rel, mission = FRAME_GLOBAL_RELATIVE_ALT, FRAME_MISSION

    def waypoint(vertex: tuple[float, float], alt: float) -> tuple[int, int, list]:
        return C.NAV_WAYPOINT, rel, [0, 0, 0, None, vertex[0], vertex[1], alt]

    out = [waypoint(flight[0], entrance),
           (C.DO_SET_ROI_WPNEXT_OFFSET, mission, [0, 0, 0, 0, pitch, 0, 90])]
    alt = (height - frontal / 2.0) if from_top else (bottom + frontal / 2.0)
    for _ in range(layers):
        for k in range(len(flight) + 1):
            out.append(waypoint(flight[k % len(flight)], alt))
            if k == 0:
                out.append((C.DO_SET_CAM_TRIGG_DIST, mission, [side, 0, 1, 0, 0, 0, 0]))
        out.append((C.DO_SET_CAM_TRIGG_DIST, mission, [0, 0, 0, 0, 0, 0, 0]))
        alt += -frontal if from_top else frontal
    out.append((C.DO_SET_ROI_NONE, mission, [0, 0, 0, 0, 0, 0, 0]))
    out.append(waypoint(flight[0], entrance))
    return out
