"""Vehicle definition files (TOML) -> validated spec dataclasses.

A vehicle is found by name among the files shipped in ``vehicles/data`` or given as a
path to a ``.toml`` file.  Every problem is reported as :class:`VehicleConfigError`
naming the file and the dotted field, with what was expected and what arrived.
Unknown fields are errors too (a misspelt key would otherwise be silently ignored).

The top-level ``kind`` picks the parser: ``multirotor`` here, ``fixedwing`` in
:mod:`vehicles.fixedwing` (imported on demand).
"""
from __future__ import annotations

import importlib
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from skyloop.errors import VehicleConfigError
from vehicles.battery import BatterySpec
from vehicles.frames import CCW, CW, LAYOUTS, RotorGeometry
from vehicles.payload import PayloadSpec
from vehicles.spec import DragSpec, GroundSpec, MultirotorSpec, PropulsionSpec

DATA_DIR = Path(__file__).resolve().parent / "data"
DEFAULT_VEHICLE = "quad-x"
# kind -> "module:function" taking (Fields, name) and returning a spec
PARSERS = {"multirotor": "vehicles.loader:parse_multirotor",
           "fixedwing": "vehicles.fixedwing.loader:parse_fixedwing"}


class Fields:
    """A view of one TOML table that remembers its file and dotted path for errors."""

    def __init__(self, data: dict[str, Any], file: str, path: str = "") -> None:
        self.data = data
        self.file = file
        self.path = path
        self.used: set[str] = set()

    def _name(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def error(self, key: str, message: str) -> VehicleConfigError:
        return VehicleConfigError(f"{self.file}: field '{self._name(key)}': {message}")

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, default: Any = ...) -> Any:
        if key not in self.data:
            if default is ...:
                raise self.error(key, "missing (required)")
            return default
        self.used.add(key)
        return self.data[key]

    def table(self, key: str, required: bool = True) -> "Fields":
        value = self.raw(key, ... if required else {})
        if not isinstance(value, dict):
            raise self.error(key, f"expected a table, got {type(value).__name__}")
        return Fields(value, self.file, self._name(key))

    def tables(self, key: str) -> list["Fields"]:
        value = self.raw(key)
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.error(key, "expected an array of tables ([[...]])")
        return [Fields(v, self.file, f"{self._name(key)}[{i}]") for i, v in enumerate(value)]

    def string(self, key: str, default: Any = ...) -> str:
        value = self.raw(key, default)
        if not isinstance(value, str):
            raise self.error(key, f"expected a string, got {value!r}")
        return value

    def number(self, key: str, default: Any = ..., *, min_value: float | None = None,
               max_value: float | None = None, positive: bool = False) -> float:
        value = self.raw(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.error(key, f"expected a finite number, got {value!r}")
        value = float(value)
        if positive and not value > 0.0:
            raise self.error(key, f"expected a positive number, got {value}")
        if min_value is not None and value < min_value:
            raise self.error(key, f"expected a number >= {min_value}, got {value}")
        if max_value is not None and value > max_value:
            raise self.error(key, f"expected a number <= {max_value}, got {value}")
        return value

    def vector(self, key: str, length: int, default: Any = ..., *, nonnegative: bool = False) -> tuple:
        value = self.raw(key, default)
        if (not isinstance(value, (list, tuple)) or len(value) != length
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                           and math.isfinite(v) for v in value)):
            raise self.error(key, f"expected a list of {length} finite numbers, got {value!r}")
        if nonnegative and any(v < 0 for v in value):
            raise self.error(key, f"expected values >= 0, got {value!r}")
        return tuple(float(v) for v in value)

    def expect_only(self, keys) -> None:
        """Fail on any key outside ``keys`` (before reading, so a misspelt key is named)."""
        unknown = sorted(set(self.data) - set(keys))
        if unknown:
            raise self.error(unknown[0], f"unknown field (expected some of {sorted(keys)})")

    def check_unknown(self) -> None:
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            raise self.error(unknown[0], f"unknown field (known here: {sorted(self.used)})")


@dataclass(frozen=True)
class VehicleInfo:
    """One line of ``skyloop vehicles``."""

    name: str
    kind: str
    description: str
    file: str


def vehicle_path(name_or_path: str) -> Path:
    """The TOML file of a shipped vehicle name, or the given path if it is a file."""
    candidate = Path(name_or_path)
    if candidate.suffix == ".toml" and candidate.is_file():
        return candidate
    shipped = DATA_DIR / f"{name_or_path}.toml"
    if shipped.is_file():
        return shipped
    if candidate.suffix == ".toml" or len(candidate.parts) > 1:     # a path, not a name
        what = "is a directory, not a vehicle .toml file" if candidate.is_dir() else "no such file"
        raise VehicleConfigError(f"vehicle file {name_or_path}: {what}")
    known = ", ".join(v.name for v in list_vehicles())
    raise VehicleConfigError(f"unknown vehicle {name_or_path!r}: expected one of {known} "
                             f"or a path to a .toml file")


def list_vehicles() -> list[VehicleInfo]:
    """Vehicles shipped in vehicles/data, sorted by name."""
    out = []
    for path in sorted(DATA_DIR.glob("*.toml")):
        with path.open("rb") as fh:
            data = tomllib.load(fh)
        out.append(VehicleInfo(data.get("name", path.stem), data.get("kind", "?"),
                               data.get("description", ""), str(path)))
    return out


def load_vehicle(name_or_path: str = DEFAULT_VEHICLE):
    """Load and validate a vehicle by shipped name or file path; returns its spec."""
    path = vehicle_path(name_or_path)
    try:
        with path.open("rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise VehicleConfigError(f"{path}: not valid TOML: {exc}") from None
    except OSError as exc:
        raise VehicleConfigError(f"{path}: cannot read: {exc}") from None
    root = Fields(data, str(path))
    kind = root.string("kind")
    if kind not in PARSERS:
        raise root.error("kind", f"expected one of {sorted(PARSERS)}, got {kind!r}")
    module, func = PARSERS[kind].split(":")
    parser = getattr(importlib.import_module(module), func)
    return parser(root, path.stem)


def parse_inertia(body: Fields) -> tuple[tuple[float, float, float], ...]:
    """Inertia tensor from ``inertia_kg_m2`` (3x3) or ``ixx/iyy/izz[/ixy/ixz/iyz]_kg_m2``.

    Products of inertia are the positive integrals (``Ixz = int x z dm``), entered in the
    tensor with a minus sign (seeds 000/001).  The tensor must be symmetric, positive
    definite, and its principal moments must satisfy the triangle inequality
    ``I1 + I2 >= I3`` that every real mass distribution obeys.
    """
    if body.has("inertia_kg_m2"):
        value = body.raw("inertia_kg_m2")
        try:
            tensor = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise body.error("inertia_kg_m2", f"expected a 3x3 array of numbers, got {value!r}") from None
        if tensor.shape != (3, 3) or not np.all(np.isfinite(tensor)):
            raise body.error("inertia_kg_m2", f"expected a 3x3 array of finite numbers, got {value!r}")
        key = "inertia_kg_m2"
    else:
        ix, iy, iz = (body.number(k) for k in ("ixx_kg_m2", "iyy_kg_m2", "izz_kg_m2"))
        ixy, ixz, iyz = (body.number(k, 0.0) for k in ("ixy_kg_m2", "ixz_kg_m2", "iyz_kg_m2"))
        tensor = np.array([[ix, -ixy, -ixz], [-ixy, iy, -iyz], [-ixz, -iyz, iz]])
        key = "izz_kg_m2"
    if not np.allclose(tensor, tensor.T, rtol=0, atol=1e-12 * np.abs(tensor).max()):
        raise body.error(key, f"inertia tensor must be symmetric, got {tensor.tolist()}")
    eig = np.linalg.eigvalsh(tensor)
    if eig[0] <= 0.0:
        raise body.error(key, f"inertia tensor must be positive definite; principal moments "
                              f"{eig.tolist()}")
    if eig[0] + eig[1] < eig[2] * (1.0 - 1e-9):
        raise body.error(key, f"principal moments {eig.tolist()} violate I1 + I2 >= I3, which "
                              f"every rigid body satisfies")
    return tuple(tuple(float(v) for v in row) for row in tensor)


def parse_rotors(root: Fields) -> tuple[tuple[RotorGeometry, ...], str]:
    """Rotor table from ``[frame] layout = ...`` or explicit ``[[rotors]]`` (+ ``frame_name``)."""
    if root.has("rotors"):
        rotors = []
        for t in root.tables("rotors"):
            spin = t.string("spin").lower()
            if spin not in ("ccw", "cw"):
                raise t.error("spin", f"expected 'ccw' or 'cw', got {spin!r}")
            axis = t.vector("thrust_axis", 3, (0.0, 0.0, -1.0))
            if math.hypot(*axis) < 1e-9:
                raise t.error("thrust_axis", "expected a non-zero vector")
            rotors.append(RotorGeometry(t.vector("position_m", 3), CCW if spin == "ccw" else CW,
                                        axis, t.number("thrust_scale", 1.0, positive=True,
                                                       max_value=1.0)))
            t.check_unknown()
        frame_name = root.string("frame_name", "custom")
    else:
        frame = root.table("frame")
        frame_name = frame.string("layout")
        if frame_name not in LAYOUTS:
            raise frame.error("layout", f"expected one of {sorted(LAYOUTS)}, got {frame_name!r}")
        builder, keys = LAYOUTS[frame_name]
        frame.expect_only(("layout",) + keys)
        kwargs = {}
        for key in keys:
            if key == "coax_half_gap_m":
                kwargs[key] = frame.number(key, 0.0, min_value=0.0)
            elif key == "coax_loss":
                kwargs[key] = frame.number(key, positive=True, max_value=1.0)
            else:
                kwargs[key] = frame.number(key, positive=True)
        frame.check_unknown()
        rotors = list(builder(**kwargs))
    if len(rotors) < 3:
        raise root.error("rotors", f"expected at least 3 rotors, got {len(rotors)}")
    return tuple(rotors), frame_name


def parse_propulsion(t: Fields) -> PropulsionSpec:
    common = dict(
        omega_max_rad_s=t.number("omega_max_rad_s", positive=True),
        motor_tau_s=t.number("motor_tau_s", positive=True),
        voltage_nominal_v=t.number("voltage_nominal_v", positive=True),
        kb_n_per_rad_s=t.number("kb_n_per_rad_s", 0.0, min_value=0.0),
        rotor_inertia_kg_m2=t.number("rotor_inertia_kg_m2", 0.0, min_value=0.0),
        efficiency=t.number("efficiency", 0.75, positive=True, max_value=1.0),
        pwm_min_us=t.number("pwm_min_us", 1000.0, positive=True),
        pwm_max_us=t.number("pwm_max_us", 2000.0, positive=True),
    )
    if common["pwm_max_us"] <= common["pwm_min_us"]:
        raise t.error("pwm_max_us", f"expected > pwm_min_us ({common['pwm_min_us']}), "
                                    f"got {common['pwm_max_us']}")
    if t.has("ct"):
        spec = PropulsionSpec.from_blade_element(t.number("ct", positive=True),
                                                 t.number("cq", positive=True),
                                                 t.number("radius_m", positive=True), **common)
    else:
        spec = PropulsionSpec(ka_n_per_rad2_s2=t.number("ka_n_per_rad2_s2", positive=True),
                              ktau_nm_per_rad2_s2=t.number("ktau_nm_per_rad2_s2", positive=True),
                              **common)
    t.check_unknown()
    return spec


def parse_drag(t: Fields) -> DragSpec:
    spec = DragSpec(*(t.vector(k, 3, (0.0, 0.0, 0.0), nonnegative=True)
                      for k in ("linear_n_s_m", "quadratic_n_s2_m2", "rot_linear_nm_s",
                                "rot_quadratic_nm_s2")))
    t.check_unknown()
    return spec


def parse_battery(t: Fields) -> BatterySpec:
    cells = t.number("cells", 4, positive=True)
    if cells != int(cells):
        raise t.error("cells", f"expected a whole number, got {cells}")
    spec = BatterySpec(cells=int(cells), capacity_ah=t.number("capacity_ah", positive=True),
                       internal_resistance_ohm=t.number("internal_resistance_ohm", 0.02, min_value=0.0),
                       avionics_current_a=t.number("avionics_current_a", 0.5, min_value=0.0),
                       initial_soc=t.number("initial_soc", 1.0, min_value=0.0, max_value=1.0))
    t.check_unknown()
    return spec


def parse_ground(t: Fields) -> GroundSpec:
    raw_legs = t.raw("legs_m", [])
    ok = isinstance(raw_legs, list) and len(raw_legs) <= 8 and all(
        isinstance(leg, list) and len(leg) == 3 and all(
            isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in leg)
        for leg in raw_legs)
    if not ok or any(leg[2] <= 0 for leg in raw_legs):
        raise t.error("legs_m", f"expected up to 8 [x, y, z] foot positions in metres, body "
                                f"axes, z > 0 below the CG; got {raw_legs!r}")
    legs = tuple(tuple(float(c) for c in leg) for leg in raw_legs)
    spec = GroundSpec(crash_speed_m_s=t.number("crash_speed_m_s", 3.0, positive=True),
                      crash_tilt_deg=t.number("crash_tilt_deg", 60.0, positive=True, max_value=180.0),
                      legs=legs,
                      leg_radius_fraction=t.number("leg_radius_fraction", 0.8, positive=True, max_value=2.0),
                      leg_depth_fraction=t.number("leg_depth_fraction", 0.35, positive=True, max_value=5.0),
                      friction=t.number("friction", 1.0, positive=True, max_value=2.0))
    t.check_unknown()
    return spec


def parse_payload(t: Fields) -> PayloadSpec:
    output = t.number("release_output", 9, min_value=1, max_value=16)
    if output != int(output):
        raise t.error("release_output", f"expected a whole number, got {output}")
    spec = PayloadSpec(mass_kg=t.number("mass_kg", positive=True),
                       below_cg_m=t.number("below_cg_m", 0.15, min_value=0.0),
                       inertia_kg_m2=t.vector("inertia_kg_m2", 3, (0.0, 0.0, 0.0), nonnegative=True),
                       drop_m=t.number("drop_m", 0.0, min_value=0.0), release_output=int(output),
                       release_below_pwm=t.number("release_below_pwm", 1500.0, min_value=800.0, max_value=2200.0))
    t.check_unknown()
    return spec


def parse_multirotor(root: Fields, stem: str) -> MultirotorSpec:
    """Build a :class:`MultirotorSpec` from a parsed TOML document."""
    body = root.table("body")
    mass = body.number("mass_kg", positive=True)
    inertia = parse_inertia(body)
    body.check_unknown()
    rotors, frame_name = parse_rotors(root)
    propulsion = parse_propulsion(root.table("propulsion"))
    drag = parse_drag(root.table("drag", required=False))
    battery = parse_battery(root.table("battery")) if root.has("battery") else BatterySpec()
    ground = parse_ground(root.table("ground", required=False))
    payload = parse_payload(root.table("payload")) if root.has("payload") else None
    spec = MultirotorSpec(
        name=root.string("name", stem), description=root.string("description", ""),
        source=root.string("source", ""), mass_kg=mass, inertia_kg_m2=inertia, rotors=rotors,
        propulsion=propulsion, drag=drag, battery=battery, ground=ground, payload=payload,
        frame=frame_name, file=root.file)
    root.string("kind")
    root.check_unknown()
    derived = spec.derived()
    if derived["thrust_to_weight"] <= 1.0:
        raise VehicleConfigError(
            f"{root.file}: field 'propulsion.omega_max_rad_s': the rotors' maximum thrust "
            f"{derived['thrust_max_sea_level_n']:.2f} N does not exceed the weight "
            f"{derived['weight_n']:.2f} N, so the vehicle cannot hover")
    return spec
