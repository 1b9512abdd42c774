"""Numerical linearisation of a vehicle model at a trim point.

The model integrates a quaternion; linear analysis wants minimal coordinates, so the
linear model uses 3-2-1 Euler angles in their place: state
``[pn, pe, pd, u, v, w, phi, theta, psi, p, q, r, <vehicle states>]``.  Its derivative is
taken from the *same* ``derivatives`` function, with the angle rates from seed 000's
``T(phi, theta) [p, q, r]``.  Jacobians are central differences (step 1e-6 relative),
exact for the quadratic thrust law up to rounding.

Inputs are the vehicle's actuator commands, or with ``inputs="wrench"`` the control
force/moment of seed 000's hover model: ``Z_c`` (body z force, N) and ``L_c, M_c, N_c``
(body moments, N m), entered through the environment's disturbance channels.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vehicles.layout import ENV_FDIST_D, ENV_MDIST_X, ENV_MDIST_Y, ENV_MDIST_Z, N_RIGID
from vehicles.rotation import euler_rate_matrix, euler_to_quat, quat_to_euler

EULER_STATE_NAMES = ("pn", "pe", "pd", "u", "v", "w", "phi", "theta", "psi", "p", "q", "r")
WRENCH_INPUTS = (("Zc", ENV_FDIST_D), ("Lc", ENV_MDIST_X), ("Mc", ENV_MDIST_Y), ("Nc", ENV_MDIST_Z))
FD_REL_STEP = 1e-6


@dataclass(frozen=True)
class LinearModel:
    """``dxi/dt = A xi + B v`` about a trim, with names; ``ss`` is the python-control form."""

    vehicle: str
    A: np.ndarray
    B: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    xi0: np.ndarray
    v0: np.ndarray

    @property
    def ss(self):
        """The model as a ``control.StateSpace`` (python-control imported on first use)."""
        import control

        n = self.A.shape[0]
        return control.ss(self.A, self.B, np.eye(n), np.zeros((n, self.B.shape[1])),
                          states=list(self.state_names), inputs=list(self.input_names),
                          outputs=list(self.state_names), name=self.vehicle)

    def index(self, state: str) -> int:
        return self.state_names.index(state)

    def submodel(self, states: list[str], inputs: list[str]) -> "LinearModel":
        si = [self.state_names.index(s) for s in states]
        ii = [self.input_names.index(s) for s in inputs]
        return LinearModel(self.vehicle, self.A[np.ix_(si, si)], self.B[np.ix_(si, ii)],
                           tuple(states), tuple(inputs), self.xi0[si], self.v0[ii])

    def to_dict(self) -> dict:
        return {"vehicle": self.vehicle, "states": list(self.state_names),
                "inputs": list(self.input_names), "A": self.A.tolist(), "B": self.B.tolist(),
                "eigenvalues": [[float(e.real), float(e.imag)] for e in np.linalg.eigvals(self.A)]}


def to_euler_state(x: np.ndarray) -> np.ndarray:
    """Quaternion state -> minimal (Euler) state."""
    return np.concatenate([x[0:6], quat_to_euler(x[6:10]), x[10:]])


def from_euler_state(xi: np.ndarray) -> np.ndarray:
    """Minimal (Euler) state -> quaternion state."""
    return np.concatenate([xi[0:6], euler_to_quat(*xi[6:9]), xi[9:]])


def euler_derivatives(model, xi: np.ndarray, u: np.ndarray, env: np.ndarray) -> np.ndarray:
    """d(xi)/dt of the minimal state from the model's own derivatives."""
    x = from_euler_state(xi)
    xdot = model.derivatives(0.0, x, u, {"env": env})
    angle_rates = euler_rate_matrix(xi[6], xi[7]) @ xi[9:12]
    return np.concatenate([xdot[0:6], angle_rates, xdot[10:]])


def state_names(model) -> tuple[str, ...]:
    return EULER_STATE_NAMES + tuple(model.state_names[N_RIGID:])


def _jacobian(fun, z0: np.ndarray) -> np.ndarray:
    f0 = fun(z0)
    jac = np.empty((f0.size, z0.size))
    for j in range(z0.size):
        h = FD_REL_STEP * max(1.0, abs(z0[j]))
        zp, zm = z0.copy(), z0.copy()
        zp[j] += h
        zm[j] -= h
        jac[:, j] = (fun(zp) - fun(zm)) / (2.0 * h)
    return jac


def linearize(model, x0: np.ndarray, u0: np.ndarray, env: np.ndarray,
              inputs: str = "actuators") -> LinearModel:
    """Linear model about (x0, u0) in environment ``env``.

    ``inputs``: ``"actuators"`` (the model's commands) or ``"wrench"`` (seed 000's
    Z_c, L_c, M_c, N_c, with the actuators held at ``u0``).
    """
    xi0 = to_euler_state(np.asarray(x0, dtype=float))
    u0 = np.asarray(u0, dtype=float)
    a = _jacobian(lambda xi: euler_derivatives(model, xi, u0, env), xi0)
    if inputs == "actuators":
        b = _jacobian(lambda u: euler_derivatives(model, xi0, u, env), u0)
        names, v0 = tuple(model.input_names), u0
    elif inputs == "wrench":
        slots = [slot for _, slot in WRENCH_INPUTS]

        def with_wrench(v):
            e = env.copy()
            e[slots] = env[slots] + v
            return euler_derivatives(model, xi0, u0, e)

        v0 = np.zeros(len(slots))
        b = _jacobian(with_wrench, v0)
        names = tuple(n for n, _ in WRENCH_INPUTS)
    else:
        raise ValueError(f"inputs: expected 'actuators' or 'wrench', got {inputs!r}")
    return LinearModel(model.name, a, b, state_names(model), names, xi0, v0)


def iosystem(model, env: np.ndarray):
    """The model as a python-control ``NonlinearIOSystem`` in the minimal (Euler) state."""
    import control

    names = state_names(model)
    return control.nlsys(lambda t, xi, u, params: euler_derivatives(model, xi, u, env), None,
                         states=list(names), inputs=list(model.input_names),
                         outputs=list(names), name=model.name)
