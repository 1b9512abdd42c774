"""Vehicle models: a spec packed for the kernels plus the pure dynamics function.

A model knows its state and input names, packs its parameters, and exposes the
python-control style ``derivatives(t, x, u, params)``.  It holds no run state: the
simulator (:class:`vehicles.aircraft.Aircraft`) and the analysis tools (trim,
linearise) both use the same model.
"""
from __future__ import annotations

import numpy as np

from vehicles.layout import N_RIGID
from vehicles.multirotor import (R_FAIL, multirotor_derivatives_nb, multirotor_power_nb,
                                 multirotor_step_nb, pack_multirotor)
from vehicles.spec import MultirotorSpec
from vehicles.spec_model import RIGID_STATE_NAMES, SpecModel, standard_env

__all__ = ["RIGID_STATE_NAMES", "MultirotorModel", "SpecModel", "make_model", "standard_env"]


class MultirotorModel(SpecModel):
    """Generic multirotor model for any :class:`MultirotorSpec`."""

    kind = "multirotor"

    def __init__(self, spec: MultirotorSpec, ground_d_m: float = 0.0) -> None:
        self.spec = spec
        self.params, self.table = pack_multirotor(spec, ground_d_m)
        self.n_rotors = spec.n_rotors
        self.n_states = N_RIGID + self.n_rotors
        self.n_inputs = self.n_rotors
        self.state_names = RIGID_STATE_NAMES + tuple(f"omega{i + 1}" for i in range(self.n_rotors))
        self.input_names = tuple(f"motor{i + 1}" for i in range(self.n_rotors))
        self.step_kernel = multirotor_step_nb
        self.derivatives_kernel = multirotor_derivatives_nb

    def initial_state(self, position_ned_m=(0.0, 0.0, 0.0), euler_rad=(0.0, 0.0, 0.0),
                      velocity_body_m_s=(0.0, 0.0, 0.0), rates_rad_s=(0.0, 0.0, 0.0),
                      rotor_speeds_rad_s=None) -> np.ndarray:
        """A full state vector from readable pieces (rotors stopped unless given)."""
        x = self._rigid_state(position_ned_m, euler_rad, velocity_body_m_s, rates_rad_s)
        if rotor_speeds_rad_s is not None:
            x[N_RIGID:] = rotor_speeds_rad_s
        return x

    def commands_from_pwm(self, pwm_us) -> np.ndarray:
        """ESC pulse widths (us, one per motor) -> normalised commands (pwm_min..max -> 0..1)."""
        prop = self.spec.propulsion
        return np.array([prop.command_from_pwm(float(v)) for v in pwm_us])

    def apply_motor_failure(self, table: np.ndarray, mask: int, multiplier: float) -> None:
        """Scale thrust and torque of the rotors in bit ``mask`` (bit 0 = motor 1) by
        ``multiplier`` in a rotor table; the others are restored to 1."""
        if not 0.0 <= multiplier <= 1.0:
            raise ValueError(f"motor failure multiplier: expected 0..1, got {multiplier}")
        for i in range(table.shape[0]):
            table[i, R_FAIL] = multiplier if (int(mask) >> i) & 1 else 1.0

    def electrical_power_w(self, x: np.ndarray, env: np.ndarray) -> float:
        return float(multirotor_power_nb(np.ascontiguousarray(x, dtype=float), env, self.params,
                                         self.table))

    def wrench_body(self, xdot: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Total body force (N) and moment (N m) implied by a state derivative.

        Inverts the rigid-body equations: ``F = m (v_dot + w x v)``,
        ``M = I w_dot + w x (I w)`` (rotor momentum included in M's sources).
        """
        v, w = x[3:6], x[10:13]
        force = self.mass_kg * (xdot[3:6] + np.cross(w, v))
        inertia = self.inertia
        moment = inertia @ xdot[10:13] + np.cross(w, inertia @ w)
        return force, moment


def make_model(spec) -> MultirotorModel:
    """The model class for a spec's kind."""
    if spec.kind == "multirotor":
        return MultirotorModel(spec)
    if spec.kind == "fixedwing":
        from vehicles.fixedwing.model import FixedWingModel
        return FixedWingModel(spec)
    raise ValueError(f"no model for vehicle kind {spec.kind!r}")
