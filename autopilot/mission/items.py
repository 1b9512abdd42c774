"""Mission items, their validation, and the stored mission.

Items use MAVLink's numeric MAV_CMD / MAV_FRAME values (the mission semantics every
ground station shares) without depending on a MAVLink library.  Sequence 0 is home, as
in ArduPilot; execution starts at 1.  Which commands a mission may hold, and what their
fields mean, is the table of :mod:`autopilot.mission.commands`; an item is stored as it
was uploaded, so a download returns it unchanged.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.location import Location
from autopilot.mission.commands import (COMMANDS, CONDITION_DELAY, DO_CHANGE_SPEED, DO_JUMP,
                                        DO_SET_HOME, LOCATION_ALT_MAX_M, NAV, NAV_LOITER_TIME,
                                        NAV_TAKEOFF, NAV_WAYPOINT, command_name)
from skyloop.errors import MissionError

FENCE_RETURN_POINT, FENCE_POLYGON_INCLUSION, FENCE_POLYGON_EXCLUSION = 5000, 5001, 5002
FENCE_CIRCLE_INCLUSION, FENCE_CIRCLE_EXCLUSION, RALLY_POINT = 5003, 5004, 5100
SUPPORTED = {c.id: c.name for c in COMMANDS.values()}
FENCE_COMMANDS = {FENCE_RETURN_POINT, FENCE_POLYGON_INCLUSION, FENCE_POLYGON_EXCLUSION,
                  FENCE_CIRCLE_INCLUSION, FENCE_CIRCLE_EXCLUSION}
# MAV_FRAME values
FRAME_GLOBAL, FRAME_MISSION, FRAME_GLOBAL_RELATIVE_ALT = 0, 2, 3
FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT_INT = 5, 6
GLOBAL_FRAMES = {FRAME_GLOBAL, FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT_INT}
RELATIVE_FRAMES = {FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_RELATIVE_ALT_INT}
# frames a location may use: AP_Mission stores MAV_FRAME_MISSION as absolute (AMSL)
HOME_FRAMES = GLOBAL_FRAMES | {FRAME_MISSION}
LOCATION_FRAMES = HOME_FRAMES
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
        c = COMMANDS.get(self.command)
        return c is not None and c.kind == NAV

    @property
    def name(self) -> str:
        return command_name(self.command)

    @property
    def relative_alt(self) -> bool:
        """z is above home (a relative-altitude frame), else AMSL."""
        return self.frame in RELATIVE_FRAMES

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
    """(field, reason) of why ``item`` cannot be stored, or None: a command ArduPilot does
    not store, a non-finite value where none is allowed, a position or frame it refuses,
    a value out of range."""
    if kind == "fence":
        if not all(math.isfinite(v) for v in _values(item)):
            return "value", "non-finite parameter"
        if item.command not in FENCE_COMMANDS:
            return "command", f"command {item.command} is not a fence item"
        return _position_problem(item)
    if kind == "rally":
        if not all(math.isfinite(v) for v in _values(item)):
            return "value", "non-finite parameter"
        if item.command != RALLY_POINT:
            return "command", f"command {item.command} is not a rally point"
        return _position_problem(item)
    spec = COMMANDS.get(item.command)
    if spec is None:
        return "command", f"unsupported command {item.command}"
    for i, v in enumerate((item.param1, item.param2, item.param3, item.param4), 1):
        if math.isinf(v) or (math.isnan(v) and i not in spec.nan_params):
            return "value", "non-finite parameter"
    if not all(math.isfinite(v) for v in (item.x, item.y, item.z)):
        return "value", "non-finite parameter"
    if spec.location:
        problem = _position_problem(item)
        if problem:
            return problem
    if spec.location and abs(item.z) >= LOCATION_ALT_MAX_M:
        return "z", f"altitude {item.z:g} m beyond +-{LOCATION_ALT_MAX_M:g} m"
    if spec.location and item.frame not in LOCATION_FRAMES and item.command != DO_SET_HOME:
        what = "navigation" if spec.kind == NAV else item.name
        return "frame", f"frame {item.frame} not supported for {what} (use a global frame)"
    return _value_problem(item, count)


def _values(item: MissionItem) -> tuple[float, ...]:
    return (item.param1, item.param2, item.param3, item.param4, item.x, item.y, item.z)


def _position_problem(item: MissionItem) -> tuple[str, str] | None:
    if item.has_position and not -90.0 <= item.x <= 90.0:
        return "x", f"latitude out of range ({item.x})"
    if item.has_position and not -180.0 <= item.y <= 180.0:
        return "y", f"longitude out of range ({item.y})"
    return None


def _value_problem(item: MissionItem, count: int) -> tuple[str, str] | None:
    """The checks of values skyloop made before it knew the whole command set (kept: a
    mission that relies on them would fly nonsense)."""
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


def zero_unset_params(item: MissionItem) -> MissionItem:
    """The item with its NaN "unchanged" params (those its command allows to be NaN, e.g. a
    waypoint's yaw) as 0: ArduCopter does not store them, so a download reads 0."""
    spec = COMMANDS.get(item.command)
    if spec is None or not spec.nan_params:
        return item
    values = [item.param1, item.param2, item.param3, item.param4]
    changed = False
    for i in spec.nan_params:
        if math.isnan(values[i - 1]):
            values[i - 1] = 0.0
            changed = True
    if not changed:
        return item
    return MissionItem(item.seq, item.command, item.frame, *values, item.x, item.y, item.z,
                       item.current, item.autocontinue)
