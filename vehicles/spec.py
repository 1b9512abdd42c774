"""Vehicle parameter sets: frozen dataclasses with units in their field names.

These are what a vehicle TOML file becomes (:mod:`vehicles.loader`).  Derived values
are computed in :func:`MultirotorSpec.derived` only, never stored twice.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vehicles.atmosphere import G0_M_S2, RHO0_KG_M3
from vehicles.battery import BatterySpec
from vehicles.frames import RotorGeometry
from vehicles.payload import PayloadSpec


@dataclass(frozen=True)
class PropulsionSpec:
    """Motor + ESC + propeller, shared by every rotor of a frame.

    Thrust and torque follow seed 002 at sea-level ISA density, scaled by rho/rho0 at
    run time: ``F = (Ka w^2 + Kb w) rho/rho0``, ``Q = Ktau w^2 rho/rho0``.  Seed 003's
    blade-element form ``T = rho CT A R^2 w^2``, ``Q = rho CQ A R^3 w^2`` converts to these
    with :meth:`from_blade_element`.

    Motor speed is seed 002's first-order lag ``dw/dt = (w_cmd - w) / tau_m`` with
    ``w_cmd = c * omega_max_rad_s * V / voltage_nominal_v`` for a normalised ESC command
    c in [0, 1] (PWM 1000-2000 us maps linearly onto it): seed 002's gain
    ``K_u = omega_max_rad_s / (pwm_max_us - pwm_min_us)`` per microsecond above pwm_min.
    The supply voltage V is the battery's terminal voltage, so a sagging pack limits speed.
    """

    ka_n_per_rad2_s2: float
    ktau_nm_per_rad2_s2: float
    omega_max_rad_s: float
    motor_tau_s: float
    voltage_nominal_v: float
    kb_n_per_rad_s: float = 0.0
    rotor_inertia_kg_m2: float = 0.0
    efficiency: float = 0.75           # mechanical shaft power / electrical power
    pwm_min_us: float = 1000.0
    pwm_max_us: float = 2000.0

    @staticmethod
    def from_blade_element(ct: float, cq: float, radius_m: float, **kw) -> "PropulsionSpec":
        """Seed 003's coefficients (A = pi R^2) converted at sea-level density."""
        area = math.pi * radius_m ** 2
        return PropulsionSpec(ka_n_per_rad2_s2=RHO0_KG_M3 * ct * area * radius_m ** 2,
                              ktau_nm_per_rad2_s2=RHO0_KG_M3 * cq * area * radius_m ** 3, **kw)

    def thrust_n(self, omega_rad_s: float, rho_kg_m3: float = RHO0_KG_M3) -> float:
        return (self.ka_n_per_rad2_s2 * omega_rad_s ** 2 + self.kb_n_per_rad_s * omega_rad_s) \
            * rho_kg_m3 / RHO0_KG_M3

    def command_from_pwm(self, pwm_us: float) -> float:
        c = (pwm_us - self.pwm_min_us) / (self.pwm_max_us - self.pwm_min_us)
        return min(1.0, max(0.0, c))

    def pwm_from_command(self, command: float) -> float:
        return self.pwm_min_us + min(1.0, max(0.0, command)) * (self.pwm_max_us - self.pwm_min_us)


@dataclass(frozen=True)
class DragSpec:
    """Body drag vs airspeed (seeds 002/003), per body axis.

    Force ``F_i = -(linear_i v_i + quadratic_i |v_i| v_i rho/rho0)`` with v the air-relative
    velocity in body axes; moment ``M_i = -(rot_linear_i w_i + rot_quadratic_i |w_i| w_i)``.
    """

    linear_n_s_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quadratic_n_s2_m2: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rot_linear_nm_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rot_quadratic_nm_s2: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class GroundSpec:
    """Ground contact: touchdowns faster than ``crash_speed_m_s`` (down) count as crashes.

    The landing gear is ``legs``: foot positions in body axes (m, FRD, from the CG; the
    down component is how far below the CG the foot is).  Empty: four feet at 45 deg
    between the body axes, at ``leg_radius_fraction`` of the rotors' mean distance from
    the CG and ``leg_depth_fraction`` of that radius below it."""

    crash_speed_m_s: float = 3.0
    crash_tilt_deg: float = 60.0
    legs: tuple[tuple[float, float, float], ...] = ()
    leg_radius_fraction: float = 0.8
    leg_depth_fraction: float = 0.35
    friction: float = 1.0                 # Coulomb coefficient: rubber feet on asphalt or grass


@dataclass(frozen=True)
class MultirotorSpec:
    """A multirotor: rigid body + rotor table + propulsion + drag + battery."""

    name: str
    description: str
    source: str
    mass_kg: float
    inertia_kg_m2: tuple[tuple[float, float, float], ...]
    rotors: tuple[RotorGeometry, ...]
    propulsion: PropulsionSpec
    drag: DragSpec = field(default_factory=DragSpec)
    battery: BatterySpec = field(default_factory=BatterySpec)
    ground: GroundSpec = field(default_factory=GroundSpec)
    payload: PayloadSpec | None = None         # a payload it carries and can release
    frame: str = "custom"
    file: str = ""
    kind: str = "multirotor"

    @property
    def n_rotors(self) -> int:
        return len(self.rotors)

    @property
    def inertia(self) -> np.ndarray:
        return np.array(self.inertia_kg_m2, dtype=float)

    @property
    def mav_type(self) -> str:
        """MAVLink vehicle class name of the frame (mapped to MAV_TYPE by sitl)."""
        return {4: "quadrotor", 6: "hexarotor", 8: "octorotor"}.get(self.n_rotors, "generic_multirotor")

    def derived(self) -> dict[str, float]:
        """Values derived from the parameters (the one place they are computed)."""
        p = self.propulsion
        weight = self.mass_kg * G0_M_S2
        thrust_max = sum(r.thrust_scale for r in self.rotors) * p.thrust_n(p.omega_max_rad_s)
        return {
            "weight_n": weight,
            "thrust_max_sea_level_n": thrust_max,
            "thrust_to_weight": thrust_max / weight,
            "torque_to_thrust_m": p.ktau_nm_per_rad2_s2 / p.ka_n_per_rad2_s2,
        }
