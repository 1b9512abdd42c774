"""Mission files: QGC WPL 110 (what MAVProxy and Mission Planner save, read and written
with pymavlink's ``mavwp``) and QGroundControl's ``.plan`` JSON (:mod:`sitl.qgcplan`, which
also carries a geofence and rally points); converted to the autopilot's MissionItem."""
from __future__ import annotations

from pathlib import Path

from pymavlink import mavwp

from autopilot.mission import MissionItem, validate
from sitl.qgcplan import Plan, load_plan as _load_qgc_plan
from skyloop.errors import MissionError


def _is_plan(path: Path) -> bool:
    try:
        with path.open("rb") as fh:
            head = fh.read(256).lstrip()
    except OSError:
        return False
    return head.startswith(b"{")


def load_plan(path: str | Path) -> Plan:
    """Mission, fence and rally lists of a mission file, validated (a WPL file has only a
    mission); MissionError names the problem."""
    path = Path(path)
    if path.is_dir():
        raise MissionError(f"{path}: is a directory, not a mission file")
    if not path.is_file():
        raise MissionError(f"{path}: no such mission file")
    plan = _load_qgc_plan(path) if _is_plan(path) else Plan(_load_wpl(path))
    if not plan.mission:
        raise MissionError(f"{path}: mission has no items")
    try:
        validate(plan.mission)
        validate(plan.fence, "fence")
        validate(plan.rally, "rally")
    except MissionError as exc:
        raise MissionError(f"{path}: {exc}") from None
    return plan


def load_mission(path: str | Path) -> list[MissionItem]:
    """Items of a QGC WPL or .plan file (seq 0 = home), validated; MissionError names the problem."""
    return load_plan(path).mission


def _load_wpl(path: Path) -> list[MissionItem]:
    loader = mavwp.MAVWPLoader()
    try:
        loader.load(str(path))
    except (mavwp.MAVWPError, ValueError, IndexError) as exc:
        raise MissionError(f"{path}: not a QGC WPL mission file: {exc}") from None
    return [MissionItem(seq=w.seq, command=w.command, frame=w.frame, param1=w.param1,
                        param2=w.param2, param3=w.param3, param4=w.param4, x=w.x, y=w.y, z=w.z,
                        current=w.current, autocontinue=w.autocontinue)
            for w in (loader.wp(i) for i in range(loader.count()))]


def save_mission(path: str | Path, items: list[MissionItem]) -> None:
    """Write items as QGC WPL 110."""
    lines = ["QGC WPL 110"]
    for it in items:
        lines.append("\t".join(str(v) for v in (
            it.seq, it.current, it.frame, it.command, f"{it.param1:.8f}", f"{it.param2:.8f}",
            f"{it.param3:.8f}", f"{it.param4:.8f}", f"{it.x:.8f}", f"{it.y:.8f}", f"{it.z:.6f}",
            it.autocontinue)))
    Path(path).write_text("\n".join(lines) + "\n")
