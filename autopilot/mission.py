"""Missions: items, validation, and the executor AUTO mode runs.

Items use MAVLink's numeric MAV_CMD / MAV_FRAME values (the mission semantics every
ground station shares) without depending on a MAVLink library.  Sequence 0 is home, as
in ArduPilot; execution starts at 1.

Execution follows ArduPilot's AP_Mission: one navigation command at a time; the "do" and
"condition" commands after it run while it flies (a CONDITION_DELAY holds back the do
commands behind it); when the navigation command completes, unexecuted do commands are
skipped and the next navigation command starts.  DO_JUMP is followed while looking for
the next navigation command, with its repeat count (-1 = forever).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.api import AutopilotApi
from autopilot.io import Severity
from autopilot.location import Location
from skyloop.errors import MissionError

# MAV_CMD values
NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_LOITER_TIME, NAV_RETURN_TO_LAUNCH = 16, 17, 19, 20
NAV_LAND, NAV_TAKEOFF = 21, 22
CONDITION_DELAY = 112
DO_JUMP, DO_CHANGE_SPEED, DO_SET_HOME = 177, 178, 179
FENCE_RETURN_POINT, FENCE_POLYGON_INCLUSION, FENCE_POLYGON_EXCLUSION = 5000, 5001, 5002
FENCE_CIRCLE_INCLUSION, FENCE_CIRCLE_EXCLUSION, RALLY_POINT = 5003, 5004, 5100
NAV_COMMANDS = {NAV_WAYPOINT: "WAYPOINT", NAV_LOITER_UNLIM: "LOITER_UNLIM",
                NAV_LOITER_TIME: "LOITER_TIME", NAV_RETURN_TO_LAUNCH: "RETURN_TO_LAUNCH",
                NAV_LAND: "LAND", NAV_TAKEOFF: "TAKEOFF"}
OTHER_COMMANDS = {CONDITION_DELAY: "CONDITION_DELAY", DO_JUMP: "DO_JUMP",
                  DO_CHANGE_SPEED: "DO_CHANGE_SPEED", DO_SET_HOME: "DO_SET_HOME"}
SUPPORTED = {**NAV_COMMANDS, **OTHER_COMMANDS}
FENCE_COMMANDS = {FENCE_RETURN_POINT, FENCE_POLYGON_INCLUSION, FENCE_POLYGON_EXCLUSION,
                  FENCE_CIRCLE_INCLUSION, FENCE_CIRCLE_EXCLUSION}
# MAV_FRAME values
FRAME_GLOBAL, FRAME_MISSION, FRAME_GLOBAL_RELATIVE_ALT = 0, 2, 3
FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT_INT = 5, 6
GLOBAL_FRAMES = {FRAME_GLOBAL, FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT_INT}
RELATIVE_FRAMES = {FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_RELATIVE_ALT_INT}
# frames a DO_SET_HOME location may use: AP_Mission stores MAV_FRAME_MISSION as absolute
HOME_FRAMES = GLOBAL_FRAMES | {FRAME_MISSION}
EKF_ORIGIN_MAX_ALT_M = 50_000.0     # ArduCopter far_from_EKF_origin: home within 50 km vertically


@dataclass(frozen=True)
class MissionItem:
    """One mission item; x/y are latitude/longitude in degrees, z altitude in metres."""

    seq: int
    command: int
    frame: int = FRAME_GLOBAL_RELATIVE_ALT
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    current: int = 0
    autocontinue: int = 1

    @property
    def is_nav(self) -> bool:
        return self.command in NAV_COMMANDS

    @property
    def name(self) -> str:
        return SUPPORTED.get(self.command, str(self.command))

    @property
    def has_position(self) -> bool:
        return self.x != 0.0 or self.y != 0.0


class MissionItemError(MissionError):
    """A mission item that cannot be flown: which item, which field, why."""

    def __init__(self, seq: int, field: str, reason: str, name: str = "") -> None:
        super().__init__(f"item {seq}{f' ({name})' if name else ''}: {reason}")
        self.seq = seq
        self.field = field          # command, frame, sequence, x, y, z, param1..param4, value
        self.reason = reason


def item_problem(item: MissionItem, count: int, kind: str = "mission") -> tuple[str, str] | None:
    """(field, reason) of why ``item`` cannot be flown, or None: unsupported command, bad
    frame, value out of range."""
    values = (item.param1, item.param2, item.param3, item.param4, item.x, item.y, item.z)
    if not all(math.isfinite(v) for v in values):
        return "value", "non-finite parameter"
    if kind == "fence":
        if item.command not in FENCE_COMMANDS:
            return "command", f"command {item.command} is not a fence item"
    elif kind == "rally":
        if item.command != RALLY_POINT:
            return "command", f"command {item.command} is not a rally point"
    elif item.command not in SUPPORTED:
        return "command", f"unsupported command {item.command}"
    if item.command in NAV_COMMANDS or kind != "mission" or item.command == DO_SET_HOME:
        if item.has_position and not -90.0 <= item.x <= 90.0:
            return "x", f"latitude out of range ({item.x})"
        if item.has_position and not -180.0 <= item.y <= 180.0:
            return "y", f"longitude out of range ({item.y})"
    if item.command in NAV_COMMANDS and item.frame not in GLOBAL_FRAMES:
        return "frame", f"frame {item.frame} not supported for navigation (use a global frame)"
    if item.command == DO_SET_HOME and item.param1 != 1 and item.has_position \
            and item.frame not in HOME_FRAMES:
        return "frame", f"frame {item.frame} not supported for DO_SET_HOME (use a global frame)"
    if item.command == NAV_TAKEOFF and item.z <= 0.0:
        return "z", f"takeoff altitude must be positive, got {item.z}"
    if item.command == NAV_WAYPOINT and item.param1 < 0.0:
        return "param1", "waypoint hold time must be >= 0"
    if item.command == NAV_WAYPOINT and item.param2 < 0.0:
        return "param2", "waypoint acceptance radius must be >= 0"
    if item.command == NAV_LOITER_TIME and item.param1 < 0.0:
        return "param1", f"loiter time must be >= 0, got {item.param1}"
    if item.command == CONDITION_DELAY and item.param1 < 0.0:
        return "param1", f"delay must be >= 0, got {item.param1}"
    if item.command == DO_JUMP:
        target = int(item.param1)
        if not 1 <= target < count or target == item.seq:
            return "param1", f"jump target {target} is not another item of this mission"
        if item.param2 < -1:
            return "param2", f"jump repeat count must be >= -1, got {item.param2}"
    if item.command == DO_CHANGE_SPEED and item.param2 != -1 and not 0.0 < item.param2 <= 50.0:
        return "param2", f"speed must be in (0, 50] m/s (or -1: unchanged), got {item.param2}"
    return None


def home_from_item(item: MissionItem, home: Location | None,
                   origin: Location | None) -> tuple[Location | None, str]:
    """The new home a DO_SET_HOME item with a position asks for, or (None, why not).

    As ArduPilot (Location::change_alt_frame to absolute, then Copter::set_home): in a
    relative-altitude frame z is above the *current* home, in GLOBAL / GLOBAL_INT (and
    MISSION, which AP_Mission stores as absolute) it is AMSL; a home farther than
    50 km vertically from the EKF origin is refused (far_from_EKF_origin).  (param1 = 1
    or lat = lon = 0 mean "here": the caller handles those.)"""
    if item.frame not in HOME_FRAMES:
        return None, f"frame {item.frame} not supported"
    if origin is None:
        return None, "no position estimate yet"
    if item.frame in RELATIVE_FRAMES:
        if home is None:
            return None, "relative altitude but no home yet"
        alt_m = home.alt_m + item.z
    else:
        alt_m = item.z
    if abs(alt_m - origin.alt_m) > EKF_ORIGIN_MAX_ALT_M:
        return None, (f"altitude {alt_m:.1f} m AMSL is more than {EKF_ORIGIN_MAX_ALT_M / 1000:g} km "
                      f"from the EKF origin's {origin.alt_m:.1f} m")
    return Location(item.x, item.y, alt_m), ""


def validate(items: list[MissionItem], kind: str = "mission") -> None:
    """Raise MissionItemError naming the first invalid item (sequence, field, reason)."""
    for i, item in enumerate(items):
        if item.seq != i:
            raise MissionItemError(i, "sequence", f"sequence number {item.seq}, expected {i}")
        if i == 0 and kind == "mission":
            continue            # home: any content
        problem = item_problem(item, len(items), kind)
        if problem:
            raise MissionItemError(i, problem[0], problem[1], item.name)


class Mission:
    """The stored mission (home at seq 0); replaced atomically only by a valid list."""

    def __init__(self) -> None:
        self.items: list[MissionItem] = []

    def replace(self, items: list[MissionItem]) -> None:
        """Store ``items`` if every one is valid; otherwise raise and keep the old mission."""
        validate(items)
        self.items = list(items)

    def clear(self) -> None:
        self.items = []

    @property
    def count(self) -> int:
        return len(self.items)

    def nav_items(self) -> list[MissionItem]:
        return [it for it in self.items[1:] if it.is_nav]


class MissionRunner:
    """Cursor over the mission: which navigation command flies and what do-commands run."""

    def __init__(self, ap: AutopilotApi) -> None:
        self.ap = ap
        self.reset()

    def reset(self, start: int = 1) -> None:
        self.nav_seq = 0
        self.next_seq = max(1, start)
        self.do_seq = 0
        self.delay_until_s: float | None = None
        self.jump_counts: dict[int, int] = {}
        self.finished = False

    @property
    def items(self) -> list[MissionItem]:
        return self.ap.mission.items

    def set_current(self, seq: int) -> bool:
        if not 1 <= seq < len(self.items):
            return False
        self.reset(seq)
        return True

    def next_nav(self) -> MissionItem | None:
        """Advance to the next navigation command (following DO_JUMPs); None at the end."""
        seq = self.next_seq
        guard = 0
        while seq < len(self.items) and guard < 10000:
            guard += 1
            item = self.items[seq]
            if item.command == DO_JUMP:
                done = self.jump_counts.get(seq, 0)
                repeat = int(item.param2)
                if repeat == -1 or done < repeat:
                    self.jump_counts[seq] = done + 1
                    seq = int(item.param1)
                    continue
                seq += 1
                continue
            if item.is_nav:
                self.nav_seq = seq
                self.next_seq = seq + 1
                self.do_seq = seq + 1
                self.delay_until_s = None
                return item
            seq += 1
        self.finished = True
        return None

    def peek_next_nav(self) -> MissionItem | None:
        """The navigation command after the current one, without advancing (jumps ignored)."""
        for item in self.items[self.next_seq:]:
            if item.command == DO_JUMP:
                return None
            if item.is_nav:
                return item
        return None

    def run_do_commands(self) -> None:
        """Execute the do/condition commands after the current navigation command."""
        ap = self.ap
        while self.do_seq < len(self.items):
            item = self.items[self.do_seq]
            if item.is_nav or item.command == DO_JUMP:
                return
            if item.command == CONDITION_DELAY:
                if self.delay_until_s is None:
                    self.delay_until_s = ap.time_s + item.param1
                if ap.time_s < self.delay_until_s:
                    return
                self.delay_until_s = None
            elif item.command == DO_CHANGE_SPEED:
                if item.param2 > 0:
                    ap.mode_obj.change_speed(item.param1, item.param2)
                    ap.text(f"Mission: speed {item.param2:g} m/s")
            elif item.command == DO_SET_HOME:
                self._set_home(item)
            self.do_seq += 1

    def _set_home(self, item: MissionItem) -> None:
        """DO_SET_HOME: here (param1 = 1, or lat = lon = 0), else the item's location in
        its frame (:func:`home_from_item`); a refusal is reported and the mission goes on,
        as in ArduPilot."""
        ap = self.ap
        if item.param1 == 1 or not item.has_position:
            if ap.location is None:
                ap.text(f"Mission: {item.seq} DO_SET_HOME refused: no position estimate", Severity.WARNING)
                return
            ap.set_home_here()
            return
        loc, why = home_from_item(item, ap.home, ap.origin)
        result = ap.set_home(loc) if loc is not None else None
        if result is None or not result.ok:
            reason = why if loc is None else result.reason
            ap.text(f"Mission: {item.seq} DO_SET_HOME refused: {reason}", Severity.WARNING)
