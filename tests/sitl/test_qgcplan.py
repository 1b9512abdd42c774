"""QGroundControl .plan files: what they hold becomes the items QGC would upload (simple
items, the generated items of surveys and corridor scans, structure scans generated as QGC
does, DO_JUMP targets by doJumpId, the geofence and the rally points); a plan holding only
a complex item's definition is refused clearly."""
import copy
import json
import math

import pytest

from autopilot.location import Location
from autopilot.mission import commands as C
from sitl.missionfile import load_mission, load_plan
from sitl.qgcplan import offset_polygon, plan_from_json
from skyloop.errors import MissionError
from tests.paths import MISSIONS

SURVEY = MISSIONS / "survey.plan"
STRUCTURE = MISSIONS / "structure_scan.plan"


def simple(cmd, frame, params, jump_id):
    return {"autoContinue": True, "command": cmd, "doJumpId": jump_id, "frame": frame, "params": params,
            "type": "SimpleItem"}


def plan(items, **extra):
    return {"fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
            "mission": {"items": items, "plannedHomePosition": [-35.363261, 149.16523, 584.0], "version": 2},
            **extra}


def test_simple_items_jump_ids_and_unset_params():
    items = [simple(22, 3, [0, 0, 0, None, -35.3632, 149.1652, 10], 1),
             simple(16, 3, [0, 0, 0, None, -35.3630, 149.1652, 10], 2),
             simple(206, 2, [5, 0, 1, 0, 0, 0, 0], 7),
             simple(177, 2, [2, 3, 0, 0, 0, 0, 0], 8),         # jump to doJumpId 2 = seq 2
             simple(20, 2, [0, 0, 0, 0, 0, 0, 0], 9)]
    p = plan_from_json(plan(items), "t.plan")
    m = p.mission
    assert [it.command for it in m] == [16, 22, 16, 206, 177, 20]
    assert m[0].frame == 0 and m[0].z == 584.0                   # plannedHomePosition as seq 0
    assert m[4].param1 == 2 and m[4].param2 == 3
    assert m[1].param4 == 0.0 and m[2].param4 == 0.0             # null yaw: not stored
    assert m[3].param1 == 5 and m[3].param3 == 1
    bad = copy.deepcopy(items)
    bad[3]["params"][0] = 42
    with pytest.raises(MissionError, match="no item has doJumpId 42"):
        plan_from_json(plan(bad), "t.plan")


def test_a_complex_item_without_its_generated_items_is_refused_clearly(tmp_path):
    data = json.loads(SURVEY.read_text())
    survey = data["mission"]["items"][3]
    assert survey["complexItemType"] == "survey"
    survey["TransectStyleComplexItem"]["Items"] = []
    f = tmp_path / "definition_only.plan"
    f.write_text(json.dumps(data))
    with pytest.raises(MissionError, match=r"mission item 4: the survey holds only its definition .*"
                                           r"TransectStyleComplexItem\.Items"):
        load_mission(f)
    data["mission"]["items"][3] = {"type": "ComplexItem", "complexItemType": "fwLandingPattern"}
    f.write_text(json.dumps(data))
    with pytest.raises(MissionError, match="complex item type 'fwLandingPattern' is not supported"):
        load_mission(f)
    f.write_text("{ not json")
    with pytest.raises(MissionError, match="not JSON"):
        load_mission(f)


def test_a_nan_where_arducopter_refuses_one_is_refused(tmp_path):
    items = [simple(22, 3, [0, 0, 0, None, -35.3632, 149.1652, 10], 1),
             simple(206, 2, [None, 0, 1, 0, 0, 0, 0], 2)]
    f = tmp_path / "nan.plan"
    f.write_text(json.dumps(plan(items)))
    with pytest.raises(MissionError, match="item 2 .DO_SET_CAM_TRIGG_DIST.: non-finite parameter"):
        load_mission(f)


def test_the_shipped_survey_plan():
    p = load_plan(SURVEY)
    data = json.loads(SURVEY.read_text())
    generated = data["mission"]["items"][3]["TransectStyleComplexItem"]["Items"]
    m = p.mission
    assert len(m) == 1 + 3 + len(generated) + 1                  # home, 3 simple, the survey's, RTL
    cams = [it for it in m if it.command == C.DO_SET_CAM_TRIGG_DIST]
    cam_calc = data["mission"]["items"][3]["TransectStyleComplexItem"]["CameraCalc"]
    assert cams[0].param1 == cam_calc["AdjustedFootprintFrontal"] and cams[-1].param1 == 0
    assert [it.command for it in p.fence] == [5001] * 4          # FENCE_POLYGON_VERTEX_INCLUSION
    assert all(it.param1 == 4 for it in p.fence)
    assert len(p.rally) == 1 and p.rally[0].command == 5100 and p.rally[0].z == 20


def test_structure_scan_items_are_generated_as_qgroundcontrol_does():
    data = json.loads(STRUCTURE.read_text())
    scan = data["mission"]["items"][2]
    p = load_plan(STRUCTURE)
    m = p.mission
    scan_items = m[3:-1]
    n, layers = len(scan["polygon"]), scan["Layers"]
    # StructureScanComplexItem::lastSequenceNumber: per layer a waypoint per vertex + 1 and
    # two camera triggers, the ROI pair, the entrance and exit waypoints
    assert len(scan_items) == layers * (n + 1 + 2) + 2 + 2
    assert scan_items[1].command == C.DO_SET_ROI_WPNEXT_OFFSET and scan_items[1].z == 90
    assert scan_items[1].x == scan["GimbalPitch"]
    assert scan_items[-2].command == C.DO_SET_ROI_NONE
    wps = [it for it in scan_items if it.command == 16]
    assert wps[0].z == wps[-1].z == scan["EntranceAltitude"]
    frontal = scan["CameraCalc"]["AdjustedFootprintFrontal"]
    alts = sorted({it.z for it in wps[1:-1]})
    assert alts == [scan["ScanBottomAlt"] + frontal / 2 + k * frontal for k in range(layers)]
    trig = [it for it in scan_items if it.command == C.DO_SET_CAM_TRIGG_DIST]
    assert [t.param1 for t in trig] == [scan["CameraCalc"]["AdjustedFootprintSide"], 0] * layers
    # the flight polygon: each side DistanceToSurface out from the structure's
    d = scan["CameraCalc"]["DistanceToSurface"]
    origin = Location(*scan["polygon"][0], 0.0)
    building = [origin.offset_ned(Location(a, b, 0))[0:2] for a, b in scan["polygon"]]
    flight = [origin.offset_ned(Location(it.x, it.y, 0))[0:2] for it in wps[1:n + 1]]
    for (fn, fe), (bn, be) in zip(flight, building):
        assert math.hypot(fn - bn, fe - be) == pytest.approx(d * math.sqrt(2), abs=0.05)


def test_polygon_offset_goes_outward_whatever_the_winding():
    home = Location(-35.36, 149.16, 0.0)
    tri = [home.moved(0, 0), home.moved(30, 0), home.moved(0, 40)]          # counter-clockwise? both ways
    for poly in (tri, tri[::-1]):
        out = offset_polygon([(p.lat_deg, p.lon_deg) for p in poly], 5.0)
        ne = [home.offset_ned(Location(a, b, 0))[0:2] for a, b in out]
        area = lambda pts: abs(sum(pts[i][0] * pts[i - 1][1] - pts[i - 1][0] * pts[i][1] for i in range(len(pts)))) / 2
        assert area(ne) > area([home.offset_ned(p)[0:2] for p in poly]) + 100
