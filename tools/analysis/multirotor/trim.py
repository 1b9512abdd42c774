"""Hover trim of any multirotor, solved on the model's own dynamics function.

Unknowns: the rotor speeds and the roll/pitch attitude.  Equations: zero linear and
angular acceleration at rest (six equations).  With more unknowns than equations the
minimum-norm steps of ``scipy.optimize.least_squares`` (trust-region reflective, exact
SVD sub-problem, finite-difference Jacobian of ``derivatives``) converge to the
equilibrium nearest the equal-speed start, which on a
symmetric frame is the equal-speed solution and on an asymmetric one (the Y6 with its
coaxial loss) is the smallest departure from it.  Motor commands then follow from the
speeds through the motor model at the battery's loaded terminal voltage, so the trim
is an equilibrium of the whole state (rotor speeds included).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from skyloop.errors import TrimError
from vehicles.atmosphere import RHO0_KG_M3
from vehicles.geodesy import DEFAULT_HOME
from vehicles.layout import ENV_GRAVITY, ENV_RHO, ENV_VOLT, N_RIGID, X_PD
from vehicles.model import MultirotorModel
from vehicles.multirotor import P_VNOM, R_KA, R_KB, R_SCALE, R_WMAX, rotor_thrust_torque_nb
from vehicles.rotation import euler_to_quat

MAX_ITERATIONS = 50
RESIDUAL_TOL = 1e-13          # on accelerations, relative to g
TRIM_DOWN_M = -10.0          # the trimmed state hovers 10 m above the ground (free air)


@dataclass(frozen=True)
class HoverTrim:
    """A hover equilibrium: full state, commands and environment, plus readable figures."""

    vehicle: str
    x: np.ndarray
    u: np.ndarray
    env: np.ndarray
    mass_kg: float
    weight_n: float
    thrusts_n: np.ndarray
    electrical_power_w: float
    current_a: float
    voltage_v: float
    residual_force_n: np.ndarray
    residual_moment_nm: np.ndarray
    altitude_m: float
    iterations: int                 # residual evaluations of the solver
    pwm_us: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def rotor_speeds_rad_s(self) -> np.ndarray:
        return self.x[N_RIGID:]

    @property
    def total_thrust_n(self) -> float:
        return float(np.sum(self.thrusts_n))

    @property
    def hover_throttle(self) -> float:
        """Mean normalised motor command at hover (ArduPilot's MOT_THST_HOVER idea)."""
        return float(np.mean(self.u))

    @property
    def residual_wrench_ratio(self) -> float:
        """max(|F_res|, |M_res| / arm) / weight -- how far from equilibrium, per weight."""
        return float(max(np.linalg.norm(self.residual_force_n),
                         np.linalg.norm(self.residual_moment_nm)) / self.weight_n)

    def to_dict(self) -> dict:
        return {
            "vehicle": self.vehicle,
            "kind": "multirotor",
            "mass_kg": self.mass_kg,
            "weight_n": self.weight_n,
            "total_thrust_n": self.total_thrust_n,
            "hover_throttle": self.hover_throttle,
            "motors": [{"motor": i + 1, "omega_rad_s": float(w), "rpm": float(w * 30.0 / math.pi),
                        "command": float(c), "pwm_us": float(p), "thrust_n": float(t)}
                       for i, (w, c, p, t) in enumerate(zip(self.rotor_speeds_rad_s, self.u,
                                                            self.pwm_us, self.thrusts_n))],
            "electrical_power_w": self.electrical_power_w,
            "current_a": self.current_a,
            "voltage_v": self.voltage_v,
            "altitude_m": self.altitude_m,
            "air_density_kg_m3": float(self.env[ENV_RHO]),
            "residual_force_n": self.residual_force_n.tolist(),
            "residual_moment_nm": self.residual_moment_nm.tolist(),
            "residual_wrench_ratio": self.residual_wrench_ratio,
            "iterations": self.iterations,
        }


def _state(model: MultirotorModel, speeds: np.ndarray, roll: float, pitch: float,
           yaw: float) -> np.ndarray:
    x = np.zeros(model.n_states)
    x[X_PD] = TRIM_DOWN_M                 # in free air, clear of the ground
    x[6:10] = euler_to_quat(roll, pitch, yaw)
    x[N_RIGID:] = speeds
    return x


def _accelerations(model, z, yaw, u, env) -> np.ndarray:
    x = _state(model, z[:-2], z[-2], z[-1], yaw)
    xdot = model.derivatives(0.0, x, u, {"env": env})
    return np.concatenate([xdot[3:6], xdot[10:13]])


def trim_hover(model: MultirotorModel, alt_amsl_m: float = DEFAULT_HOME.alt_m,
               yaw_rad: float = 0.0, soc: float | None = None) -> HoverTrim:
    """Hover trim at ``alt_amsl_m`` (ISA air, no wind), battery at ``soc`` (default: full
    per the spec's initial state of charge).  Raises :class:`TrimError` if the motors
    cannot hold the vehicle."""
    spec = model.spec
    env = model.default_env(alt_amsl_m)
    rho_ratio = env[ENV_RHO] / RHO0_KG_M3
    weight = spec.mass_kg * env[ENV_GRAVITY]
    table = model.table
    ka = float(np.sum(table[:, R_KA] * table[:, R_SCALE])) * rho_ratio
    kb = float(np.sum(table[:, R_KB] * table[:, R_SCALE])) * rho_ratio
    w0 = (-kb + math.sqrt(kb * kb + 4.0 * ka * weight)) / (2.0 * ka)
    z = np.concatenate([np.full(model.n_rotors, w0), [0.0, 0.0]])
    u_dummy = np.zeros(model.n_inputs)   # commands do not enter the rigid-body accelerations
    scale = np.concatenate([np.full(model.n_rotors, max(w0, 1.0)), [1.0, 1.0]])
    g = env[ENV_GRAVITY]

    def residual(zz: np.ndarray) -> np.ndarray:
        return _accelerations(model, zz, yaw_rad, u_dummy, env) / g

    # trust-region reflective with the exact (SVD) sub-problem solver: for this
    # under-determined system each step is the minimum-norm step in scaled unknowns
    sol = least_squares(residual, z, jac="3-point", method="trf", tr_solver="exact",
                        x_scale=scale, xtol=1e-15, ftol=1e-15, gtol=None,
                        max_nfev=MAX_ITERATIONS * (z.size + 1))
    z, it = sol.x, int(sol.nfev)
    worst = float(np.max(np.abs(sol.fun))) if np.all(np.isfinite(sol.fun)) else math.inf
    if not np.all(np.isfinite(z)) or worst >= RESIDUAL_TOL:
        raise TrimError(f"{spec.name}: hover trim did not converge ({sol.message}; residual "
                        f"{worst * g:.3g} m/s^2)")
    speeds = z[:-2]
    if np.any(speeds <= 0.0):
        raise TrimError(f"{spec.name}: hover needs negative rotor speed {speeds.tolist()}")
    x = _state(model, speeds, z[-2], z[-1], yaw_rad)
    batt = spec.battery
    soc = batt.initial_soc if soc is None else soc
    power = model.electrical_power_w(x, env)
    voltage, current = batt.terminal_voltage(soc, power)
    env[ENV_VOLT] = voltage
    u = speeds / (table[:, R_WMAX] * voltage / model.params[P_VNOM])
    if np.any(u > 1.0):
        raise TrimError(f"{spec.name}: hover needs motor commands {np.round(u, 3).tolist()} "
                        f"above 1 at {voltage:.2f} V")
    xdot = model.derivatives(0.0, x, u, {"env": env})
    force, moment = model.wrench_body(xdot, x)
    thrusts = np.array([rotor_thrust_torque_nb(table, i, w, rho_ratio)[0]
                        for i, w in enumerate(speeds)])
    pwm = np.array([spec.propulsion.pwm_from_command(c) for c in u])
    return HoverTrim(spec.name, x, u, env, spec.mass_kg, weight, thrusts, power, current,
                     voltage, force, moment, alt_amsl_m, it, pwm)
