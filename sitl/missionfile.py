"""Mission files in the QGC WPL 110 format MAVProxy and Mission Planner save, read and
written with pymavlink's ``mavwp``; converted to the autopilot's MissionItem."""
from __future__ import annotations

from pathlib import Path

from pymavlink import mavwp

from autopilot.mission import MissionItem, validate
from skyloop.errors import MissionError


def load_mission(path: str | Path) -> list[MissionItem]:
    """Items of a QGC WPL file (seq 0 = home), validated; MissionError names the problem."""
    path = Path(path)
    if path.is_dir():
        raise MissionError(f"{path}: is a directory, not a mission file")
    if not path.is_file():
        raise MissionError(f"{path}: no such mission file")
    loader = mavwp.MAVWPLoader()
    try:
        loader.load(str(path))
    except (mavwp.MAVWPError, ValueError, IndexError) as exc:
        raise MissionError(f"{path}: not a QGC WPL mission file: {exc}") from None
    items = [MissionItem(seq=w.seq, command=w.command, frame=w.frame, param1=w.param1,
                         param2=w.param2, param3=w.param3, param4=w.param4, x=w.x, y=w.y, z=w.z,
                         current=w.current, autocontinue=w.autocontinue)
             for w in (loader.wp(i) for i in range(loader.count()))]
    if not items:
        raise MissionError(f"{path}: mission has no items")
    try:
        validate(items)
    except MissionError as exc:
        raise MissionError(f"{path}: {exc}") from None
    return items


def save_mission(path: str | Path, items: list[MissionItem]) -> None:
    """Write items as QGC WPL 110."""
    lines = ["QGC WPL 110"]
    for it in items:
        lines.append("\t".join(str(v) for v in (
            it.seq, it.current, it.frame, it.command, f"{it.param1:.8f}", f"{it.param2:.8f}",
            f"{it.param3:.8f}", f"{it.param4:.8f}", f"{it.x:.8f}", f"{it.y:.8f}", f"{it.z:.6f}",
            it.autocontinue)))
    Path(path).write_text("\n".join(lines) + "\n")
