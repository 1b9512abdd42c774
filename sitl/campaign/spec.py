"""A campaign spec (TOML): read, checked completely before any flight, errors by line.

```toml
[campaign]
name = "square-in-wind"
seed = 2026                 # the campaign seed: every flight's seed derives from it
seeds = 4                   # flights per cell
vehicles = ["quad-x", "hexa-x"]
missions = ["../missions/square.waypoints"]     # relative to this file
timeout_s = 900             # simulated-time limit of a flight (skyloop fly --timeout)
wall_timeout_s = 300        # wall-clock limit of a flight: past it, an error row
min_pass_rate = 1.0         # exit 0 only if this share of flights pass (1.0: all)

[conditions]                # a list is a grid axis, {min, max} is drawn per flight
wind_speed_m_s = [0, 5, 10]
wind_dir_deg = {min = 0, max = 360}
turbulence = ["none", "light"]
[conditions.params]         # autopilot / SIM_ parameters as axes (or drawn)
WPNAV_SPEED = [500, 1000]

[params]                    # every flight
FS_GCS_ENABLE = 1

[failures.none]             # each failure table is a scenario; together one grid axis
[failures.motor1]
fail_motor = {motor = 1, at_s = {min = 10, max = 30}}
[failures.gps_loss]
set_at = [{at_s = 20, name = "SIM_GPS_DISABLE", value = 1}]

[criteria]
completed = 'exit == "completed"'
landing = "landing_error_m < 1.5"
```
Condition keys: ``wind_speed_m_s``, ``wind_dir_deg``, ``turbulence`` (none / light /
moderate / severe or W20 m/s), ``gust_m_s``, ``gust_dir_deg``, ``gust_start_s``,
``gust_duration_s`` (a 1-cosine gust, s after the mission start).  A failure table takes
``fail_motor`` (``"I@T"`` or ``{motor, at_s}``), ``set_at`` (settings at times),
``gcs_loss_s`` and ``params``.  Criteria are expressions over a row's columns
(:mod:`sitl.campaign.criteria`).
"""
from __future__ import annotations

import difflib
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from sitl.campaign.criteria import Criterion, compile_criterion
from sitl.campaign.flights import COLUMNS
from sitl.campaign.tomlines import key_lines, line_of
from skyloop.errors import CampaignError, SkyloopError

SECTIONS = {"campaign", "conditions", "params", "failures", "criteria"}
CAMPAIGN_KEYS = {"name", "seed", "seeds", "vehicles", "missions", "timeout_s", "wall_timeout_s", "min_pass_rate"}
# condition -> (lowest, highest) allowed value
CONDITIONS = {"wind_speed_m_s": (0.0, 50.0), "wind_dir_deg": (-360.0, 720.0), "gust_m_s": (0.0, 50.0),
              "gust_dir_deg": (-360.0, 720.0), "gust_start_s": (0.0, 1e5), "gust_duration_s": (0.01, 600.0)}
CONDITION_DEFAULTS = {"wind_speed_m_s": 0.0, "wind_dir_deg": 0.0, "gust_m_s": 0.0, "gust_dir_deg": 0.0,
                      "gust_start_s": 20.0, "gust_duration_s": 3.0}
FAILURE_KEYS = {"fail_motor", "set_at", "gcs_loss_s", "params"}
DEFAULT_CRITERIA = {"completed": 'exit == "completed"'}
MAX_FLIGHTS = 1_000_000


@dataclass(frozen=True)
class Uniform:
    """A value drawn per flight, uniformly in [low, high] (rounded to 0.01)."""

    low: float
    high: float


@dataclass
class Failure:
    """One failure scenario; numbers may be :class:`Uniform`."""

    name: str
    fail_motor: tuple | None = None                   # (motor, at_s)
    set_at: list[tuple] = field(default_factory=list)  # (at_s, NAME, value)
    gcs_loss_s: object = None
    params: dict = field(default_factory=dict)


@dataclass
class CampaignSpec:
    """A checked campaign; :func:`sitl.campaign.grid.flights` expands it to flights."""

    path: Path
    text: str
    name: str
    seed: int
    seeds: int
    vehicles: list[str]
    missions: list[str]                   # as written in the spec
    mission_paths: list[Path]             # the files
    timeout_s: float = 900.0
    wall_timeout_s: float = 600.0
    min_pass_rate: float = 1.0
    conditions: dict = field(default_factory=dict)    # name -> list (axis) or Uniform
    turbulence: list[str] = field(default_factory=lambda: ["none"])
    params: dict = field(default_factory=dict)        # fixed parameters
    param_axes: dict = field(default_factory=dict)    # NAME -> list or Uniform
    failures: list[Failure] = field(default_factory=lambda: [Failure("none")])
    criteria: list[Criterion] = field(default_factory=list)


class _Reader:
    """Typed access to the parsed TOML with errors that name the file and line."""

    def __init__(self, path: Path, text: str) -> None:
        self.path, self.lines = path, key_lines(text)

    def error(self, where: tuple, message: str) -> CampaignError:
        line = line_of(self.lines, where)
        at = f"{self.path}:{line}" if line is not None else str(self.path)
        return CampaignError(f"{at}: {'.'.join(map(str, where))}: {message}")

    def keys(self, table: dict, where: tuple, known: set[str]) -> None:
        for key in table:
            if key not in known:
                close = difflib.get_close_matches(key, sorted(known), n=1)
                hint = f"; did you mean {close[0]!r}?" if close else f"; expected one of {sorted(known)}"
                raise self.error(where + (key,), f"unknown key {key!r}{hint}")

    def number(self, value, where: tuple, low: float = -math.inf, high: float = math.inf,
               integer: bool = False) -> float:
        kind = int if integer else (int, float)
        if isinstance(value, bool) or not isinstance(value, kind) or not math.isfinite(value):
            raise self.error(where, f"expected {'a whole number' if integer else 'a number'}, got {value!r}")
        if not low <= value <= high:
            raise self.error(where, f"{value!r} is impossible: expected {low:g} to {high:g}")
        return value if integer else float(value)

    def value(self, value, where: tuple, low: float, high: float, axis: bool):
        """A number, a {min, max} range (drawn per flight) or, where ``axis``, a list."""
        if isinstance(value, dict):
            self.keys(value, where, {"min", "max"})
            if set(value) != {"min", "max"}:
                raise self.error(where, "a range needs both min and max")
            lo = self.number(value["min"], where + ("min",), low, high)
            hi = self.number(value["max"], where + ("max",), low, high)
            if lo > hi:
                raise self.error(where, f"impossible range: min {lo:g} > max {hi:g}")
            return Uniform(lo, hi)
        if isinstance(value, list):
            if not axis:
                raise self.error(where, "expected a number or {min, max}, not a list")
            if not value:
                raise self.error(where, "an empty list gives no flights")
            return [self.number(v, where, low, high) for v in value]
        number = self.number(value, where, low, high)
        return [number] if axis else number

    def strings(self, value, where: tuple) -> list[str]:
        if isinstance(value, str):
            value = [value]
        if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
            raise self.error(where, f"expected a non-empty list of strings, got {value!r}")
        return value


def load_spec(path: str | Path) -> CampaignSpec:
    """Read and check the spec at ``path``; CampaignError (file:line: what) if anything is wrong."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise CampaignError(f"{path}: cannot read the campaign spec: {exc.strerror}") from None
    return parse_spec(text, path)


def parse_spec(text: str, path: Path) -> CampaignSpec:
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CampaignError(f"{path}: not valid TOML: {exc}") from None
    r = _Reader(path, text)
    r.keys(data, (), SECTIONS)
    camp = data.get("campaign")
    if not isinstance(camp, dict):
        raise r.error(("campaign",), "the spec needs a [campaign] table (name, seed, seeds, vehicles, missions)")
    r.keys(camp, ("campaign",), CAMPAIGN_KEYS)
    for key in ("vehicles", "missions"):
        if key not in camp:
            raise r.error(("campaign",), f"missing {key!r}")
    spec = CampaignSpec(
        path=path, text=text, name=str(camp.get("name", path.stem)),
        seed=int(r.number(camp.get("seed", 0), ("campaign", "seed"), 0, 2**63 - 1, integer=True)),
        seeds=int(r.number(camp.get("seeds", 1), ("campaign", "seeds"), 1, MAX_FLIGHTS, integer=True)),
        vehicles=r.strings(camp["vehicles"], ("campaign", "vehicles")),
        missions=r.strings(camp["missions"], ("campaign", "missions")), mission_paths=[],
        timeout_s=r.number(camp.get("timeout_s", 900.0), ("campaign", "timeout_s"), 1.0, 1e6),
        wall_timeout_s=r.number(camp.get("wall_timeout_s", 600.0), ("campaign", "wall_timeout_s"), 0.1, 1e6),
        min_pass_rate=r.number(camp.get("min_pass_rate", 1.0), ("campaign", "min_pass_rate"), 0.0, 1.0))
    _check_vehicles(r, spec)
    _check_missions(r, spec)
    _read_conditions(r, spec, data.get("conditions", {}))
    spec.params = _read_params(r, spec, data.get("params", {}), ("params",), ranges=False)
    if "failures" in data:
        spec.failures = _read_failures(r, spec, data["failures"])
    _read_criteria(r, spec, data.get("criteria", DEFAULT_CRITERIA))
    return spec


def _check_vehicles(r: _Reader, spec: CampaignSpec) -> None:
    from sitl.simulation import flyable_spec
    for name in spec.vehicles:
        try:
            flyable_spec(name)
        except SkyloopError as exc:
            raise r.error(("campaign", "vehicles"), f"vehicle {name!r}: {exc}") from None


def _check_missions(r: _Reader, spec: CampaignSpec) -> None:
    from sitl.missionfile import load_plan
    for name in spec.missions:
        file = (spec.path.parent / name).resolve()
        if not file.is_file():
            raise r.error(("campaign", "missions"), f"mission file {name!r} not found (looked for {file})")
        try:
            load_plan(file)
        except SkyloopError as exc:
            raise r.error(("campaign", "missions"), f"mission {name!r}: {exc}") from None
        spec.mission_paths.append(file)


def _read_conditions(r: _Reader, spec: CampaignSpec, table) -> None:
    if not isinstance(table, dict):
        raise r.error(("conditions",), "expected a table")
    r.keys(table, ("conditions",), set(CONDITIONS) | {"turbulence", "params"})
    for key, (low, high) in CONDITIONS.items():
        spec.conditions[key] = r.value(table.get(key, CONDITION_DEFAULTS[key]), ("conditions", key), low, high, True)
    if "turbulence" in table:
        spec.turbulence = _read_turbulence(r, table["turbulence"])
    spec.param_axes = _read_params(r, spec, table.get("params", {}), ("conditions", "params"), ranges=True)


def _read_turbulence(r: _Reader, value) -> list[str]:
    from vehicles.wind import turbulence_level
    values = value if isinstance(value, list) else [value]
    out = []
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (str, int, float)):
            raise r.error(("conditions", "turbulence"), f"expected a level name or W20 in m/s, got {v!r}")
        try:
            w20 = turbulence_level(v)
        except ValueError as exc:
            raise r.error(("conditions", "turbulence"), str(exc)) from None
        if w20 > 30.0:
            raise r.error(("conditions", "turbulence"), f"W20 {w20:g} m/s is impossible: expected 0 to 30")
        out.append(str(v))
    return out or ["none"]


def _read_params(r: _Reader, spec: CampaignSpec, table, where: tuple, ranges: bool) -> dict:
    from sitl.sim_params import SIM_PARAMS
    from sitl.simulation import flyable_spec, vehicle_table
    if not isinstance(table, dict):
        raise r.error(where, "expected a table of NAME = value")
    tables = [vehicle_table(flyable_spec(v).name, extra=SIM_PARAMS) for v in spec.vehicles]
    out = {}
    for name, value in table.items():
        at = where + (name,)
        if name not in tables[0]:
            close = difflib.get_close_matches(name, tables[0].names(), n=1)
            raise r.error(at, f"unknown parameter {name!r}" + (f"; did you mean {close[0]!r}?" if close else ""))
        got = r.value(value, at, -math.inf, math.inf, axis=ranges) if ranges else r.number(value, at)
        for v in (got if isinstance(got, list) else [got.low, got.high] if isinstance(got, Uniform) else [got]):
            for t in tables:
                try:
                    t.check(name, v)
                except SkyloopError as exc:
                    raise r.error(at, str(exc)) from None
        out[name] = got
    return out


def _read_failures(r: _Reader, spec: CampaignSpec, table) -> list[Failure]:
    if not isinstance(table, dict) or not table:
        raise r.error(("failures",), "expected [failures.NAME] tables (a scenario each)")
    out = []
    motors = min(_motor_count(v) for v in spec.vehicles)
    for name, body in table.items():
        where = ("failures", name)
        if not isinstance(body, dict):
            raise r.error(where, "expected a table")
        r.keys(body, where, FAILURE_KEYS)
        f = Failure(name)
        if "fail_motor" in body:
            f.fail_motor = _read_fail_motor(r, body["fail_motor"], where + ("fail_motor",), motors)
        for i, item in enumerate(body.get("set_at", [])):
            at = where + ("set_at", i)
            if not isinstance(item, dict):
                raise r.error(at, "expected {at_s = T, name = \"NAME\", value = V}")
            r.keys(item, at, {"at_s", "name", "value"})
            if set(item) != {"at_s", "name", "value"}:
                raise r.error(at, "a setting needs at_s, name and value")
            _read_params(r, spec, {item["name"]: item["value"]}, at, ranges=False)
            f.set_at.append((r.value(item["at_s"], at + ("at_s",), 0.0, 1e5, False), item["name"],
                             float(item["value"])))
        if "gcs_loss_s" in body:
            f.gcs_loss_s = r.value(body["gcs_loss_s"], where + ("gcs_loss_s",), 0.01, 1e5, False)
        f.params = _read_params(r, spec, body.get("params", {}), where + ("params",), ranges=False)
        out.append(f)
    return out


def _motor_count(vehicle: str) -> int:
    from sitl.simulation import flyable_spec
    return flyable_spec(vehicle).n_rotors


def _read_fail_motor(r: _Reader, value, where: tuple, motors: int) -> tuple:
    if isinstance(value, str):
        motor_text, _, at_text = value.partition("@")
        try:
            value = {"motor": int(motor_text), "at_s": float(at_text)}
        except ValueError:
            raise r.error(where, f"expected \"MOTOR@SECONDS\" or {{motor, at_s}}, got {value!r}") from None
    if not isinstance(value, dict):
        raise r.error(where, f"expected \"MOTOR@SECONDS\" or {{motor, at_s}}, got {value!r}")
    r.keys(value, where, {"motor", "at_s"})
    motor = r.number(value.get("motor"), where + ("motor",), 1, motors, integer=True)
    return int(motor), r.value(value.get("at_s", 0.0), where + ("at_s",), 0.0, 1e5, False)


def _read_criteria(r: _Reader, spec: CampaignSpec, table) -> None:
    if not isinstance(table, dict) or not table:
        raise r.error(("criteria",), "expected NAME = \"expression\" lines")
    columns = set(COLUMNS)
    for name, text in table.items():
        try:
            spec.criteria.append(compile_criterion(name, text, columns))
        except CampaignError as exc:
            raise r.error(("criteria", name), str(exc)) from None
