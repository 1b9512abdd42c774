"""The shipped QGroundControl plans flown headless: a survey (camera triggering by distance
over a polygon, then RTL) and a structure scan (layers round a building, the camera turned
to it).  Every item is executed; the photos come one trigger distance apart (within 10 %)
in calm air and in a light wind, over several seeds; ``skyloop fly`` records the photos,
``skyloop analyze`` reports the survey and ``skyloop export --geotags`` writes them."""
import csv
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from autopilot.mission import commands as C
from sitl.fly import Exit, fly
from sitl.missionfile import load_plan
from sitl.simulation import SimConfig
from tests.paths import MISSIONS
from vehicles import WindSpec

SURVEY = MISSIONS / "survey.plan"
STRUCTURE = MISSIONS / "structure_scan.plan"


def fly_plan(path, seed: int, wind: float = 0.0):
    plan = load_plan(path)
    state = {}
    report = fly(plan.mission, SimConfig(seed=seed, wind=WindSpec(wind, 230.0)), fence=plan.fence,
                 sim_hook=lambda sim: state.setdefault("sim", sim))
    return plan, report, state["sim"].devices.photos


def regular_spacings(plan, report, photos) -> tuple[float, np.ndarray]:
    """(trigger distance, horizontal true distances between consecutive photos both taken by
    the distance trigger): a photo taken at once by a DO_SET_CAM_TRIGG_DIST (param3 = 1, at
    the start or the stop of triggering) is not spaced by distance."""
    triggers = [it for it in plan.mission if it.command == C.DO_SET_CAM_TRIGG_DIST]
    distance = max(it.param1 for it in triggers)
    immediate = {it.seq for it in triggers if it.param3 == 1}
    at_once = [r.time_s for r in report.items if r.seq in immediate and r.passes]
    pos = [np.array(p.true_position_ned_m) for p in photos]
    out = []
    for a, b, pb in zip(pos, pos[1:], photos[1:]):
        if any(abs(pb.t_us * 1e-6 - t) < 0.05 for t in at_once):
            continue
        out.append(math.hypot(*(b - a)[0:2]))
    return distance, np.array(out)


CASES = [(SURVEY, 1, 0.0), (SURVEY, 2, 0.0), (SURVEY, 3, 0.0), (SURVEY, 4, 3.0),
         (STRUCTURE, 1, 0.0), (STRUCTURE, 2, 0.0), (STRUCTURE, 3, 3.0)]


@pytest.mark.parametrize("path,seed,wind", CASES, ids=[f"{p.stem}-seed{s}-wind{w:g}" for p, s, w in CASES])
def test_plan_flown_every_item_executed_and_photos_one_trigger_distance_apart(path, seed, wind):
    plan, report, photos = fly_plan(path, seed, wind)
    assert report.exit is Exit.COMPLETED, report.to_dict()
    # every item executed: each place reached, each do/condition command (n/a in the
    # report: nothing to reach) run -- ArduCopter says "Reached command #N" for those too
    unreached = [(r.seq, r.name) for r in report.items if r.reached is False]
    assert unreached == [], unreached
    not_run = [(r.seq, r.name) for r in report.items if r.reached is None and r.passes < 1]
    assert not_run == [], not_run
    distance, spacing = regular_spacings(plan, report, photos)
    assert len(spacing) >= 25
    assert np.all(np.abs(spacing / distance - 1.0) <= 0.10), (distance, spacing.min(), spacing.max())
    # the photos' geotags (the autopilot's estimate) lie within a metre of the truth
    errs = [math.hypot((p.estimate["lat"] - p.true_latitude_deg) * 111_320.0,
                       (p.estimate["lon"] - p.true_longitude_deg) * 111_320.0 * math.cos(math.radians(p.true_latitude_deg)))
            for p in photos]
    assert max(errs) < 1.0


def test_structure_scan_camera_faces_the_structure():
    plan, report, photos = fly_plan(STRUCTURE, 5)
    scan = json.loads(STRUCTURE.read_text())["mission"]["items"][2]
    from autopilot.location import Location
    home = Location(*json.loads(STRUCTURE.read_text())["mission"]["plannedHomePosition"])
    building = np.array([home.offset_ned(Location(a, b, 0))[0:2] for a, b in scan["polygon"]])
    center = building.mean(axis=0)
    bad = []
    for p in photos:
        pos = np.array(p.true_position_ned_m)[0:2]
        yaw = p.true_camera_euler_rad[2]
        look = np.array([math.cos(yaw), math.sin(yaw)])
        to_center = (center - pos) / np.linalg.norm(center - pos)
        # along an edge the camera looks square at the wall: within 50 deg of the centre line
        if float(look @ to_center) < math.cos(math.radians(50)):
            bad.append((p.index, math.degrees(math.acos(float(look @ to_center)))))
    assert len(bad) <= len(photos) // 10, bad
    assert abs(np.median([p.true_camera_euler_rad[1] for p in photos])) < math.radians(3)   # GimbalPitch 0


def test_skyloop_fly_analyze_and_export_geotags_of_a_survey(tmp_path):
    run = lambda *args: subprocess.run([sys.executable, "-m", "skyloop", *args], capture_output=True,
                                       text=True, timeout=600, cwd=tmp_path)
    proc = run("fly", "--mission", str(SURVEY), "--seed", "6", "--log", "survey.mcap")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "DO_SET_CAM_TRIGG_DIST" in proc.stdout
    proc = run("analyze", "survey.mcap", "--json")
    assert proc.returncode == 0, proc.stderr
    photos = json.loads(proc.stdout)["photos"]
    cam = json.loads(SURVEY.read_text())["mission"]["items"][3]["TransectStyleComplexItem"]["CameraCalc"]
    assert photos["count"] >= 35 and photos["lines"] >= 4
    assert photos["along_track_m"]["median"] == pytest.approx(cam["AdjustedFootprintFrontal"], rel=0.05)
    assert photos["across_track_m"]["median"] == pytest.approx(cam["AdjustedFootprintSide"], rel=0.05)
    assert photos["frontal_overlap"]["median"] == pytest.approx(cam["FrontalOverlap"] / 100, abs=0.05)
    text = run("analyze", "survey.mcap").stdout
    assert "photos:" in text and "along-track spacing" in text and "side overlap" in text
    proc = run("export", "survey.mcap", "--geotags", "geotags.csv")
    assert proc.returncode == 0 and f"{photos['count']} photos in geotags.csv" in proc.stdout
    with open(tmp_path / "geotags.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == photos["count"]
    assert [int(r["image"]) for r in rows] == list(range(1, len(rows) + 1))
    assert all(float(r["error_m"]) < 1.0 for r in rows)
    assert abs(float(rows[5]["camera_pitch_deg"]) + 90) < 5           # the camera looks down
