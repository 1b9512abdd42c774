"""What every vehicle model shares: the rigid-body state names, the standard environment
input, and :class:`SpecModel`, the base that reads a spec and evaluates the kind's
derivatives kernel.  The kinds' models (:mod:`vehicles.model` for multirotors,
:mod:`vehicles.fixedwing.model`) derive from it."""
from __future__ import annotations

from typing import Any

import numpy as np

from vehicles.atmosphere import G0_M_S2, isa
from vehicles.geodesy import DEFAULT_HOME
from vehicles.layout import ENV_GRAVITY, ENV_RHO, ENV_VOLT, N_ENV, X_QW
from vehicles.rotation import euler_to_quat

RIGID_STATE_NAMES = ("pn", "pe", "pd", "u", "v", "w", "qw", "qx", "qy", "qz", "p", "q", "r")


def standard_env(alt_amsl_m: float = DEFAULT_HOME.alt_m, voltage_v: float = 0.0,
                 wind_ned_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """Environment input vector: ISA air at ``alt_amsl_m``, calm unless told, standard g."""
    env = np.zeros(N_ENV)
    env[0:3] = wind_ned_m_s
    env[ENV_RHO] = isa(alt_amsl_m).density_kg_m3
    env[ENV_VOLT] = voltage_v
    env[ENV_GRAVITY] = G0_M_S2
    return env


class SpecModel:
    """What every vehicle model reads straight off its spec (``self.spec``): name, mass,
    inertia (kg m^2, body FRD), battery, and the default environment at an altitude."""

    spec: Any

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def mass_kg(self) -> float:
        return self.spec.mass_kg

    @property
    def inertia(self) -> np.ndarray:
        return self.spec.inertia

    @property
    def battery(self):
        return self.spec.battery

    def default_env(self, alt_amsl_m: float = DEFAULT_HOME.alt_m) -> np.ndarray:
        """ISA air at ``alt_amsl_m``, calm, the battery's open-circuit voltage."""
        return standard_env(alt_amsl_m, self.spec.battery.ocv_v(self.spec.battery.initial_soc))

    def _rigid_state(self, position_ned_m, euler_rad, velocity_body_m_s, rates_rad_s) -> np.ndarray:
        """A state vector (length ``n_states``) with the 13 rigid-body states filled in."""
        x = np.zeros(self.n_states)
        x[0:3] = position_ned_m
        x[3:6] = velocity_body_m_s
        x[X_QW:X_QW + 4] = euler_to_quat(*euler_rad)
        x[10:13] = rates_rad_s
        return x

    def derivatives(self, t: float, x: np.ndarray, u: np.ndarray,
                    params: dict[str, Any] | None = None) -> np.ndarray:
        """dx/dt (python-control ``updfcn`` signature) from the kind's derivatives kernel;
        ``params['env']`` overrides the environment (default: :meth:`default_env`)."""
        env = (params or {}).get("env")
        if env is None:
            env = self.default_env()
        out = np.empty(self.n_states)
        self.derivatives_kernel(np.ascontiguousarray(x, dtype=float),
                                np.ascontiguousarray(u, dtype=float),
                                np.ascontiguousarray(env, dtype=float), self.params, self.table, out)
        return out
