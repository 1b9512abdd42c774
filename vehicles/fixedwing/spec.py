"""Fixed-wing parameter sets: frozen dataclasses, SI units in the field names.

A fixed-wing vehicle is a coefficient table (:class:`AeroCoefficients`, the
non-dimensional stability and control derivatives of seed 004), the reference geometry
and mass properties, the flight condition the derivatives were taken at, control
surfaces with limits and servo lag, and a propulsion model (jet or electric propeller).
Imperial data (the Learjet 24) are converted to SI once, by :mod:`vehicles.fixedwing.loader`;
the values as written in the file are kept in :attr:`FixedWingSpec.source_values`.

Sign conventions (seed 004 / Roskam, and Beard & McLain): positive elevator is trailing
edge down (``Cmde < 0``), positive aileron rolls right (``Clda > 0``), positive rudder is
trailing edge left (``Cndr < 0``).  Angles in rad inside.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from skyloop.errors import ParameterError
from vehicles.atmosphere import G0_M_S2, isa
from vehicles.battery import BatterySpec
from vehicles.spec import GroundSpec

#: longitudinal coefficients, names as in the data files (seed 004's notation):
#: ``a`` alpha, ``ad`` alpha-dot, ``q`` pitch rate, ``u`` speed (Mach) derivative
#: ``d(C)/d(u/V1)``, ``de`` elevator, ``T`` thrust-induced ("power") derivatives;
#: ``CDk`` the induced-drag factor of a quadratic polar, ``CD += CDk (CL0 + CLa a)^2``
#: (``1 / (pi e AR)``; ArduPilot SIM_Plane's and last_letter's drag), 0 for a linear polar.
LONGITUDINAL_COEFFICIENTS = ("CL0", "CLa", "CLad", "CLq", "CLu", "CLde",
                             "CD0", "CDa", "CDq", "CDu", "CDde", "CDk",
                             "Cm0", "Cma", "Cmad", "Cmq", "Cmu", "Cmde", "CmTu", "CmTa")
#: lateral-directional coefficients: ``b`` sideslip, ``p``/``r`` roll/yaw rate,
#: ``da`` aileron, ``dr`` rudder.
LATERAL_COEFFICIENTS = ("CYb", "CYp", "CYr", "CYda", "CYdr",
                        "Clb", "Clp", "Clr", "Clda", "Cldr",
                        "Cnb", "Cnp", "Cnr", "Cnda", "Cndr", "CnTb")
COEFFICIENT_NAMES = LONGITUDINAL_COEFFICIENTS + LATERAL_COEFFICIENTS
AXES = ("stability", "body")


@dataclass(frozen=True)
class AeroCoefficients:
    """Non-dimensional stability and control derivatives (per rad where angular).

    Rate derivatives are per non-dimensional rate: ``q c/(2V)``, ``alpha_dot c/(2V)``,
    ``p b/(2V)``, ``r b/(2V)``.  ``axes`` says in which axes the rolling/yawing moment
    derivatives and the roll/yaw rates are taken: ``"stability"`` (seed 004, Roskam) or
    ``"body"`` (Beard & McLain).  Beyond the linear range the lift and drag blend into a
    flat plate (Beard & McLain eq. 4.9): blend ``sigma(alpha)`` with transition rate
    ``stall_blend_per_rad`` (their M) around ``+-alpha_stall_rad`` (their alpha0).
    """

    CL0: float = 0.0
    CLa: float = 0.0
    CLad: float = 0.0
    CLq: float = 0.0
    CLu: float = 0.0
    CLde: float = 0.0
    CD0: float = 0.0
    CDa: float = 0.0
    CDq: float = 0.0
    CDu: float = 0.0
    CDde: float = 0.0
    CDk: float = 0.0
    Cm0: float = 0.0
    Cma: float = 0.0
    Cmad: float = 0.0
    Cmq: float = 0.0
    Cmu: float = 0.0
    Cmde: float = 0.0
    CmTu: float = 0.0
    CmTa: float = 0.0
    CYb: float = 0.0
    CYp: float = 0.0
    CYr: float = 0.0
    CYda: float = 0.0
    CYdr: float = 0.0
    Clb: float = 0.0
    Clp: float = 0.0
    Clr: float = 0.0
    Clda: float = 0.0
    Cldr: float = 0.0
    Cnb: float = 0.0
    Cnp: float = 0.0
    Cnr: float = 0.0
    Cnda: float = 0.0
    Cndr: float = 0.0
    CnTb: float = 0.0
    axes: str = "stability"
    alpha_stall_rad: float = math.radians(15.0)
    stall_blend_per_rad: float = 50.0

    def value(self, name: str) -> float:
        """One coefficient by its data-file name; :class:`ParameterError` if unknown."""
        check_coefficient_name(name)
        return float(getattr(self, name))

    def with_value(self, name: str, value: float) -> "AeroCoefficients":
        check_coefficient_name(name)
        return dataclasses.replace(self, **{name: float(value)})

    def as_dict(self) -> dict[str, float]:
        return {n: float(getattr(self, n)) for n in COEFFICIENT_NAMES}


def check_coefficient_name(name: str) -> None:
    """Raise :class:`ParameterError` naming the valid coefficients if ``name`` is not one."""
    if name in COEFFICIENT_NAMES:
        return
    close = [n for n in COEFFICIENT_NAMES if n.lower() == name.lower()]
    hint = f" (did you mean {close[0]!r}? names are case-sensitive: Cl is roll, CL lift)" if close else ""
    raise ParameterError(f"unknown aerodynamic derivative {name!r}{hint}; expected one of "
                         f"{', '.join(COEFFICIENT_NAMES)}")


@dataclass(frozen=True)
class Geometry:
    """Reference geometry: wing area, mean aerodynamic chord, span."""

    wing_area_m2: float
    mean_chord_m: float
    span_m: float

    @property
    def aspect_ratio(self) -> float:
        return self.span_m ** 2 / self.wing_area_m2


@dataclass(frozen=True)
class FlightCondition:
    """The flight condition the derivatives were taken at (seed 004's "steady state").

    ``speed_m_s`` is also the reference of the speed derivatives (``u/V1``).  The air
    density is ``2 q / V^2``; :attr:`altitude_m` is the ISA altitude with that density.
    Steady coefficients ``CL1, CD1, CTx1, Cm1, CmT1`` are the data set's own (used by
    the seed-004 analytic model; the nonlinear model computes its own at trim).
    """

    speed_m_s: float
    dynamic_pressure_pa: float
    alpha_rad: float = 0.0
    mach: float = 0.0
    CL1: float = 0.0
    CD1: float = 0.0
    CTx1: float = 0.0
    Cm1: float = 0.0
    CmT1: float = 0.0

    @property
    def density_kg_m3(self) -> float:
        return 2.0 * self.dynamic_pressure_pa / self.speed_m_s ** 2

    @property
    def altitude_m(self) -> float:
        """ISA altitude (m AMSL) at which the density is :attr:`density_kg_m3`."""
        return density_altitude_m(self.density_kg_m3)


def density_altitude_m(rho_kg_m3: float) -> float:
    """ISA altitude in m (-1 km .. 20 km) with air density ``rho_kg_m3``."""
    lo, hi = -1000.0, 20000.0
    f = lambda h: isa(h).density_kg_m3 - rho_kg_m3  # noqa: E731
    if not f(lo) >= 0.0 >= f(hi):
        raise ParameterError(f"air density {rho_kg_m3:.4g} kg/m^3 is outside the ISA range "
                             f"-1 km .. 20 km")
    return float(brentq(f, lo, hi, xtol=1e-6))


@dataclass(frozen=True)
class SurfaceSpec:
    """A control surface actuator: deflection limit (+-), rate limit, first-order lag."""

    limit_rad: float
    rate_rad_s: float
    tau_s: float


@dataclass(frozen=True)
class EngineSpec:
    """Where one engine's thrust acts (body FRD, m from the CG); thrust along body x."""

    position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class JetSpec:
    """Turbojet/turbofan thrust vs throttle, density and speed.

    Total thrust ``T = e * n * static_thrust_n * (rho/rho0)^density_exponent *
    (V/V1)^speed_exponent`` for engine level ``e`` in [0, 1] (a first-order lag of the
    throttle with ``tau_s``, the spool-up) and ``n`` engines.  ``speed_exponent``
    reproduces the data set's thrust derivative: ``(V/T) dT/dV = (CTxu + 2 CTx1) / CTx1``.
    """

    static_thrust_n: float
    density_exponent: float
    speed_exponent: float
    tau_s: float
    engines: tuple[EngineSpec, ...] = (EngineSpec(),)
    kind: str = "jet"


@dataclass(frozen=True)
class PropellerSpec:
    """Electric motor + fixed-pitch propeller (Beard & McLain, McLain's propeller addendum).

    Motor: ``i = (V_in - KV Omega)/R``, shaft torque ``KQ (i - i0)``; propeller
    ``C_T(J) = CT0 + CT1 J + CT2 J^2``, ``C_Q(J)`` likewise, ``J = 2 pi Va / (Omega D)``,
    ``T = rho (Omega/2pi)^2 D^4 C_T``.  The speed is the root of the torque balance (a
    quadratic in Omega), so no propeller-speed state is needed.  ``V_in = e * V_supply``
    with ``e`` the ESC level (first-order lag of the throttle, ``tau_s``).
    ``spin`` +1: the propeller turns clockwise seen from behind (about +x); the airframe
    feels the reaction torque ``-spin Q`` about x.
    """

    diameter_m: float
    kv_v_s_rad: float
    kq_nm_a: float
    resistance_ohm: float
    no_load_current_a: float
    ct: tuple[float, float, float]
    cq: tuple[float, float, float]
    tau_s: float
    spin: float = 1.0
    engines: tuple[EngineSpec, ...] = (EngineSpec(),)
    kind: str = "electric"


@dataclass(frozen=True)
class FixedWingGround:
    """Ground contact (wheels, or a skid for a belly-lander): crash limits, rolling
    friction, wheel brakes and nose-wheel steering.

    Rolling friction decelerates the along-track speed by ``mu g``, with ``mu`` =
    ``rolling_friction`` + brake command (0..1) x ``brake_friction``.  A steered wheel
    ``wheelbase_m`` from the main gear turns ``steer_max_rad`` at full rudder (linked to
    the rudder as on most small aircraft); rolling at ``u`` it yaws the airframe at
    ``u tan(delta) / wheelbase`` (no skidding: the wheels hold the track).  0 = no steering.
    The main gear ``main_gear_aft_m`` behind the CG is the pivot of a tricycle: on the
    wheels, the load it carries (weight less lift) pitches the nose down by load x arm, so
    the nose rises only when the elevator's moment beats it (0: no pivot moment, as a skid).
    """

    crash: GroundSpec = field(default_factory=GroundSpec)
    rolling_friction: float = 0.02
    brake_friction: float = 0.0
    steer_max_rad: float = 0.0
    wheelbase_m: float = 1.0
    main_gear_aft_m: float = 0.0


#: launch methods (ArduPilot SIM_Plane frame options -catapult, -bungee, -throw) and their
#: (acceleration m/s^2, duration s) defaults
LAUNCH_DEFAULTS = {"catapult": (15.0, 2.0), "bungee": (7.0, 4.0), "hand": (25.0, 0.4)}


@dataclass(frozen=True)
class LaunchSpec:
    """An assisted launch: once triggered, a force of ``mass * accel_m_s2`` along the body
    x axis for ``duration_s`` (SIM_Plane's launcher model); the aircraft needs no runway."""

    method: str = "hand"
    accel_m_s2: float = 25.0
    duration_s: float = 0.4


@dataclass(frozen=True)
class StartSpec:
    """How a simulation starts the aircraft: on the ground (default), or airborne in
    trimmed level flight at the data set's flight condition (``airborne``; a data set of
    derivatives that holds only near its condition, such as seed 004's Learjet)."""

    airborne: bool = False
    reason: str = ""


@dataclass(frozen=True)
class FixedWingSpec:
    """A fixed-wing aircraft: rigid body + coefficient table + surfaces + propulsion."""

    name: str
    description: str
    source: str
    mass_kg: float
    inertia_kg_m2: tuple[tuple[float, float, float], ...]
    geometry: Geometry
    condition: FlightCondition
    aero: AeroCoefficients
    elevator: SurfaceSpec
    aileron: SurfaceSpec
    rudder: SurfaceSpec
    propulsion: JetSpec | PropellerSpec
    battery: BatterySpec = field(default_factory=BatterySpec)
    ground: FixedWingGround = field(default_factory=FixedWingGround)
    launch: LaunchSpec | None = None
    start: StartSpec = field(default_factory=StartSpec)
    source_values: tuple[tuple[str, float], ...] = ()
    file: str = ""
    kind: str = "fixedwing"

    @property
    def inertia(self) -> np.ndarray:
        return np.array(self.inertia_kg_m2, dtype=float)

    @property
    def surfaces(self) -> tuple[SurfaceSpec, SurfaceSpec, SurfaceSpec]:
        return self.elevator, self.aileron, self.rudder

    @property
    def mav_type(self) -> str:
        return "fixed_wing"

    def with_coefficient(self, name: str, value: float) -> "FixedWingSpec":
        """A copy with one aerodynamic derivative changed (sweeps)."""
        return dataclasses.replace(self, aero=self.aero.with_value(name, value))

    def source_value(self, key: str) -> float:
        """A value as written in the data file (before unit conversion), by dotted field."""
        return dict(self.source_values)[key]

    def derived(self) -> dict[str, float]:
        """Values derived from the parameters (the one place they are computed)."""
        weight = self.mass_kg * G0_M_S2
        q1 = self.condition.dynamic_pressure_pa
        return {
            "weight_n": weight,
            "wing_loading_pa": weight / self.geometry.wing_area_m2,
            "CL_level_at_condition": weight / (q1 * self.geometry.wing_area_m2),
            "aspect_ratio": self.geometry.aspect_ratio,
        }
