"""Fixed-wing vehicle files (TOML) -> :class:`FixedWingSpec`.

Dimensional fields carry their unit in the key, and either SI or imperial may be
written: ``wing_area_m2`` or ``wing_area_ft2``, ``speed_m_s`` or ``speed_ft_s``,
``weight_lbf`` (converted to a mass with standard gravity) or ``mass_kg``, inertias in
``kg_m2`` or ``slug_ft2``, angles in ``rad`` or ``deg``.  Imperial values are converted
once here; the values as written are kept in ``spec.source_values`` (dotted field ->
number).  Errors name the file and the dotted field (:class:`VehicleConfigError`).

Layout (see ``vehicles/data/learjet24.toml`` and ``aerosonde.toml``)::

    name, kind = "fixedwing", description, source
    [body]        mass or weight, ixx/iyy/izz[/ixz] (positive-integral Ixz, seeds 000/001)
    [geometry]    wing_area, mean_chord, span
    [condition]   speed, dynamic_pressure (or altitude_m), alpha, mach, CL1, CD1, CTx1, Cm1, CmT1
    [aero]        axes = "stability"|"body", the coefficients, alpha_stall, stall_blend_per_rad
    [surfaces.elevator|aileron|rudder]  limit, rate, tau_s
    [propulsion]  type = "jet" (static_thrust, density_exponent, CTxu, tau_s)
                  or "electric" (diameter, kv_rpm_per_v, resistance_ohm, no_load_current_a,
                  ct = [CT0, CT1, CT2], cq = [...], tau_s, spin);  [[propulsion.engines]] position
    [battery]
    [ground]      crash_speed_m_s, crash_tilt_deg, rolling_friction, brake_friction,
                  nosewheel_steer (deg|rad, at full rudder), wheelbase (m|ft),
                  main_gear_aft (m|ft, main gear behind the CG)
    [launch]      method = "hand"|"bungee"|"catapult", accel_m_s2, duration_s (optional:
                  a launched aircraft; defaults per method as ArduPilot SIM_Plane's frames)
    [start]       airborne = true, reason = "..." (optional: starts in trimmed flight at
                  the condition; a ground start is refused)
"""
from __future__ import annotations

import math

from skyloop.errors import ParameterError
from vehicles.atmosphere import G0_M_S2, isa
from vehicles.battery import BatterySpec
from vehicles.fixedwing.spec import (AXES, COEFFICIENT_NAMES, LAUNCH_DEFAULTS, AeroCoefficients,
                                     EngineSpec, FixedWingGround, FixedWingSpec, FlightCondition,
                                     Geometry, JetSpec, LaunchSpec, PropellerSpec, StartSpec,
                                     SurfaceSpec)
from vehicles.loader import Fields, parse_battery, parse_ground, parse_inertia

FT_M = 0.3048
LBF_N = 4.4482216152605
SLUG_KG = LBF_N / FT_M                    # 14.5939 kg
LENGTH = {"m": 1.0, "ft": FT_M}
AREA = {"m2": 1.0, "ft2": FT_M ** 2}
SPEED = {"m_s": 1.0, "ft_s": FT_M}
PRESSURE = {"pa": 1.0, "lbf_ft2": LBF_N / FT_M ** 2}
FORCE = {"n": 1.0, "lbf": LBF_N}
INERTIA = {"kg_m2": 1.0, "slug_ft2": SLUG_KG * FT_M ** 2}
ANGLE = {"rad": 1.0, "deg": math.pi / 180.0}
RATE = {"rad_s": 1.0, "deg_s": math.pi / 180.0}


def _dotted(t: Fields, key: str) -> str:
    return f"{t.path}.{key}" if t.path else key


class _Units:
    """Reads ``<base>_<unit>`` fields, converting to SI and recording non-SI originals."""

    def __init__(self) -> None:
        self.source: list[tuple[str, float]] = []

    def get(self, t: Fields, base: str, units: dict[str, float], default=..., *,
            positive: bool = False, min_value: float | None = None) -> float:
        keys = [f"{base}_{u}" for u in units if t.has(f"{base}_{u}")]
        if len(keys) > 1:
            raise t.error(keys[1], f"given twice (also as {keys[0]!r}); use one unit")
        if not keys:
            if default is ...:
                raise t.error(f"{base}_{next(iter(units))}",
                              f"missing (required; units accepted: {', '.join(units)})")
            return default
        key = keys[0]
        factor = units[key[len(base) + 1:]]
        raw = t.number(key, positive=positive, min_value=min_value)
        if factor != 1.0:
            self.source.append((_dotted(t, key), raw))
        return raw * factor


def _geometry(t: Fields, units: _Units) -> Geometry:
    g = Geometry(units.get(t, "wing_area", AREA, positive=True),
                 units.get(t, "mean_chord", LENGTH, positive=True),
                 units.get(t, "span", LENGTH, positive=True))
    t.check_unknown()
    return g


def _mass_and_inertia(t: Fields, units: _Units) -> tuple[float, tuple]:
    if t.has("mass_kg") and t.has("weight_lbf"):
        raise t.error("weight_lbf", "give either mass_kg or weight_lbf, not both")
    if t.has("weight_lbf"):
        w = t.number("weight_lbf", positive=True)
        units.source.append((_dotted(t, "weight_lbf"), w))
        mass = w * LBF_N / G0_M_S2
    else:
        mass = t.number("mass_kg", positive=True)
    si = {}
    for axis in ("ixx", "iyy", "izz", "ixz"):
        si[f"{axis}_kg_m2"] = units.get(t, axis, INERTIA, 0.0 if axis == "ixz" else ...,
                                        positive=axis != "ixz")
    body = Fields(si, t.file, t.path)
    inertia = parse_inertia(body)
    t.check_unknown()
    return mass, inertia


def _condition(t: Fields, units: _Units) -> FlightCondition:
    speed = units.get(t, "speed", SPEED, positive=True)
    if t.has("altitude_m"):
        if any(t.has(f"dynamic_pressure_{u}") for u in PRESSURE):
            raise t.error("altitude_m", "give either altitude_m or dynamic_pressure, not both")
        q = 0.5 * isa(t.number("altitude_m", min_value=-500.0, max_value=20000.0)).density_kg_m3 * speed ** 2
    else:
        q = units.get(t, "dynamic_pressure", PRESSURE, positive=True)
    cond = FlightCondition(
        speed_m_s=speed, dynamic_pressure_pa=q,
        alpha_rad=units.get(t, "alpha", ANGLE, 0.0),
        mach=t.number("mach", 0.0, min_value=0.0),
        **{k: t.number(k, 0.0) for k in ("CL1", "CD1", "CTx1", "Cm1", "CmT1")})
    t.check_unknown()
    try:
        cond.altitude_m
    except ParameterError as exc:
        raise t.error("dynamic_pressure", str(exc)) from None
    return cond


def _aero(t: Fields, units: _Units) -> AeroCoefficients:
    axes = t.string("axes")
    if axes not in AXES:
        raise t.error("axes", f"expected one of {list(AXES)}, got {axes!r}")
    values = {n: t.number(n, 0.0) for n in COEFFICIENT_NAMES}
    aero = AeroCoefficients(**values, axes=axes,
                            alpha_stall_rad=units.get(t, "alpha_stall", ANGLE, positive=True),
                            stall_blend_per_rad=t.number("stall_blend_per_rad", 50.0, positive=True))
    t.check_unknown()
    return aero


def _surface(t: Fields, units: _Units) -> SurfaceSpec:
    s = SurfaceSpec(units.get(t, "limit", ANGLE, positive=True),
                    units.get(t, "rate", RATE, positive=True),
                    t.number("tau_s", positive=True))
    t.check_unknown()
    return s


def _engines(t: Fields, units: _Units) -> tuple[EngineSpec, ...]:
    if not t.has("engines"):
        return (EngineSpec(),)
    out = []
    for e in t.tables("engines"):
        keys = [k for k in ("position_m", "position_ft") if e.has(k)]
        if len(keys) != 1:
            raise e.error("position_m", "expected exactly one of position_m, position_ft")
        pos = e.vector(keys[0], 3)
        if keys[0] == "position_ft":
            units.source.extend((f"{_dotted(e, 'position_ft')}[{i}]", v) for i, v in enumerate(pos))
            pos = tuple(v * FT_M for v in pos)
        out.append(EngineSpec(pos))
        e.check_unknown()
    return tuple(out)


def _propulsion(t: Fields, units: _Units, cond: FlightCondition) -> JetSpec | PropellerSpec:
    kind = t.string("type")
    engines = _engines(t, units)
    if kind == "jet":
        ctxu = t.number("CTxu")
        if cond.CTx1 <= 0.0:
            raise t.error("CTxu", "a jet's speed exponent (CTxu + 2 CTx1)/CTx1 needs "
                                  f"condition.CTx1 > 0, got {cond.CTx1}")
        spec = JetSpec(static_thrust_n=units.get(t, "static_thrust", FORCE, positive=True),
                       density_exponent=t.number("density_exponent", min_value=0.0, max_value=2.0),
                       speed_exponent=(ctxu + 2.0 * cond.CTx1) / cond.CTx1,
                       tau_s=t.number("tau_s", positive=True), engines=engines)
    elif kind == "electric":
        kv_rpm = t.number("kv_rpm_per_v", positive=True)
        kv = 60.0 / (2.0 * math.pi * kv_rpm)      # back-emf constant, V s/rad (= KQ, N m/A)
        spec = PropellerSpec(diameter_m=units.get(t, "diameter", LENGTH, positive=True),
                             kv_v_s_rad=kv, kq_nm_a=kv,
                             resistance_ohm=t.number("resistance_ohm", positive=True),
                             no_load_current_a=t.number("no_load_current_a", min_value=0.0),
                             ct=t.vector("ct", 3), cq=t.vector("cq", 3),
                             tau_s=t.number("tau_s", positive=True),
                             spin=t.number("spin", 1.0), engines=engines)
        if spec.cq[0] <= 0.0 or spec.ct[0] <= 0.0:
            raise t.error("cq", f"expected CT0 > 0 and CQ0 > 0 (static thrust and torque), "
                                f"got ct={spec.ct}, cq={spec.cq}")
        if spec.spin not in (1.0, -1.0):
            raise t.error("spin", f"expected 1 or -1, got {spec.spin}")
    else:
        raise t.error("type", f"expected 'jet' or 'electric', got {kind!r}")
    t.check_unknown()
    return spec


def _ground(t: Fields, units: _Units) -> FixedWingGround:
    friction = t.number("rolling_friction", 0.02, min_value=0.0, max_value=1.0)
    brake = t.number("brake_friction", 0.0, min_value=0.0, max_value=1.0)
    steer = units.get(t, "nosewheel_steer", ANGLE, 0.0, min_value=0.0)
    if steer >= math.radians(80.0):
        raise t.error("nosewheel_steer_deg", f"expected less than 80 deg, got {math.degrees(steer):.1f}")
    wheelbase = units.get(t, "wheelbase", LENGTH, 1.0, positive=True)
    main_gear = units.get(t, "main_gear_aft", LENGTH, 0.0, min_value=0.0)
    if main_gear >= wheelbase:
        raise t.error("main_gear_aft_m", f"expected less than the wheelbase ({wheelbase:.3f} m), got {main_gear:.3f} m")
    for key in ("rolling_friction", "brake_friction", "nosewheel_steer_deg", "nosewheel_steer_rad",
                "wheelbase_m", "wheelbase_ft", "main_gear_aft_m", "main_gear_aft_ft"):
        t.used.add(key)
    crash = parse_ground(t)
    return FixedWingGround(crash, friction, brake, steer, wheelbase, main_gear)


def _launch(t: Fields) -> LaunchSpec:
    method = t.string("method")
    if method not in LAUNCH_DEFAULTS:
        raise t.error("method", f"expected one of {sorted(LAUNCH_DEFAULTS)}, got {method!r}")
    accel, duration = LAUNCH_DEFAULTS[method]
    spec = LaunchSpec(method, t.number("accel_m_s2", accel, positive=True, max_value=100.0),
                      t.number("duration_s", duration, positive=True, max_value=30.0))
    t.check_unknown()
    return spec


def _start(t: Fields) -> StartSpec:
    raw = t.raw("airborne", False)
    if not isinstance(raw, bool):
        raise t.error("airborne", f"expected true or false, got {raw!r}")
    spec = StartSpec(raw, t.string("reason", ""))
    t.check_unknown()
    return spec


def parse_fixedwing(root: Fields, stem: str) -> FixedWingSpec:
    """Build a :class:`FixedWingSpec` from a parsed TOML document (see module doc)."""
    units = _Units()
    mass, inertia = _mass_and_inertia(root.table("body"), units)
    geometry = _geometry(root.table("geometry"), units)
    cond = _condition(root.table("condition"), units)
    aero = _aero(root.table("aero"), units)
    surfaces = root.table("surfaces")
    elevator, aileron, rudder = (_surface(surfaces.table(k), units)
                                 for k in ("elevator", "aileron", "rudder"))
    surfaces.check_unknown()
    propulsion = _propulsion(root.table("propulsion"), units, cond)
    battery = parse_battery(root.table("battery")) if root.has("battery") else BatterySpec()
    ground = _ground(root.table("ground", required=False), units)
    launch = _launch(root.table("launch")) if root.has("launch") else None
    start = _start(root.table("start")) if root.has("start") else StartSpec()
    spec = FixedWingSpec(
        name=root.string("name", stem), description=root.string("description", ""),
        source=root.string("source", ""), mass_kg=mass, inertia_kg_m2=inertia,
        geometry=geometry, condition=cond, aero=aero, elevator=elevator, aileron=aileron,
        rudder=rudder, propulsion=propulsion, battery=battery, ground=ground, launch=launch,
        start=start, source_values=tuple(units.source),
        file=root.file)
    root.string("kind")
    root.check_unknown()
    return spec
