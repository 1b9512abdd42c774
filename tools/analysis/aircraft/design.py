"""Stability augmentation and attitude-hold gain design on the decoupled models.

Loops (state feedback ``delta = -K x`` on one surface, python-control ``lqr``/``place``):

* ``yaw-damper``: rudder on the lateral states (beta, p, r, phi); target the dutch roll;
* ``roll-attitude``: aileron on the lateral states; target the roll/bank response;
* ``pitch-attitude``: elevator on the longitudinal states (u, alpha, q, theta); target
  the short period (and, through theta, the phugoid).

LQR weights are given per state name (defaults below, in the states' SI units: rad,
rad/s, m/s) with ``R`` the weight on the surface deflection (rad^2).  Pole placement
puts the loop's target mode at the requested ``zeta``/``omega_n`` (omega_n defaults to
the open-loop one) and keeps the other open-loop poles, a divergent one mirrored into
the left half plane.
"""
from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from skyloop.errors import ParameterError
from tools.analysis.aircraft.linear import DecoupledModels
from tools.analysis.aircraft.modes import by_name, lateral_modes, longitudinal_modes, named_after
from tools.analysis.modes import Mode

#: loop -> (axis, surface, target mode, default LQR state weights)
LOOPS = {
    "yaw-damper": ("lateral", "rudder", "dutch_roll", {"r": 1.0}),
    "roll-attitude": ("lateral", "aileron", "roll", {"phi": 1.0, "p": 0.1}),
    "pitch-attitude": ("longitudinal", "elevator", "short_period", {"theta": 1.0, "q": 0.1}),
}


@dataclass(frozen=True)
class Design:
    """A state-feedback design: gains and the modes before and after."""

    vehicle: str
    loop: str
    method: str
    states: tuple[str, ...]
    surface: str
    gains: np.ndarray                    # delta_surface = -gains @ x, rad per state unit
    open_loop: tuple[Mode, ...]
    closed_loop: tuple[Mode, ...]

    def to_dict(self) -> dict:
        return {"vehicle": self.vehicle, "loop": self.loop, "method": self.method,
                "surface": self.surface, "law": f"{self.surface} = -K x",
                "gains": {s: float(k) for s, k in zip(self.states, self.gains)},
                "open_loop_modes": [m.to_dict() for m in self.open_loop],
                "closed_loop_modes": [m.to_dict() for m in self.closed_loop]}


def parse_weights(text: str | None) -> dict[str, float]:
    """``"beta=1,r=10"`` -> {"beta": 1.0, "r": 10.0}."""
    if not text:
        return {}
    out = {}
    for item in text.split(","):
        name, sep, value = item.partition("=")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise ParameterError(f"weights {text!r}: expected NAME=NUMBER[,NAME=NUMBER...]") from None
        if not sep:
            raise ParameterError(f"weights {text!r}: expected NAME=NUMBER[,NAME=NUMBER...]")
    return out


def _namer(axis: str):
    return longitudinal_modes if axis == "longitudinal" else lateral_modes


def _target_poles(sys, axis: str, target: str, zeta: float, wn: float | None) -> np.ndarray:
    found = _namer(axis)(sys.A, sys.state_labels)
    named = by_name(found)
    if target not in named:
        raise ParameterError(f"{target} mode not found in the open-loop model "
                             f"(modes: {', '.join(m.name for m in found)})")
    goal = named[target]
    w = goal.wn_rad_s if wn is None else wn
    if not (0.0 < zeta and w > 0.0):
        raise ParameterError(f"pole placement: expected zeta > 0 and wn > 0, got {zeta}, {w}")
    if zeta < 1.0:
        wd = w * np.sqrt(1.0 - zeta ** 2)
        new = [complex(-zeta * w, wd), complex(-zeta * w, -wd)]
    else:
        new = [-w * (zeta - np.sqrt(zeta ** 2 - 1.0)), -w * (zeta + np.sqrt(zeta ** 2 - 1.0))]
    keep = []
    for m in found:
        if m.name == target:
            continue
        lam = complex(-abs(m.eigenvalue.real), m.eigenvalue.imag)
        keep += [lam] if lam.imag == 0.0 else [lam, lam.conjugate()]
    poles = np.array(keep + new, dtype=complex)
    if poles.size != sys.nstates:
        # a real target (roll) replaced by a pair: drop the next-slowest kept real pole
        real_idx = [i for i, p in enumerate(poles[:len(keep)]) if p.imag == 0.0]
        poles = np.delete(poles, real_idx[-1]) if poles.size > sys.nstates else poles
    return poles


def design(models: DecoupledModels, loop: str, method: str = "lqr",
           weights: dict[str, float] | None = None, r_weight: float = 1.0,
           zeta: float = 0.5, wn: float | None = None) -> Design:
    """Design the named ``loop`` by ``method`` ``"lqr"`` or ``"place"`` (module docstring)."""
    if loop not in LOOPS:
        raise ParameterError(f"unknown loop {loop!r}; expected one of {', '.join(LOOPS)}")
    axis, surface, target, default_w = LOOPS[loop]
    full = models.longitudinal if axis == "longitudinal" else models.lateral
    states = tuple(full.state_labels)
    b = full.B[:, [list(full.input_labels).index(surface)]]
    a = full.A
    if method == "lqr":
        w = dict(default_w) if weights is None else weights
        unknown = sorted(set(w) - set(states))
        if unknown:
            raise ParameterError(f"LQR weight on unknown state {unknown[0]!r}; states: {', '.join(states)}")
        if not r_weight > 0.0:
            raise ParameterError(f"LQR R weight must be positive, got {r_weight}")
        q = np.diag([w.get(s, 0.0) for s in states])
        k, _, _ = control.lqr(a, b, q, np.array([[r_weight]]))
    elif method == "place":
        sub = control.ss(a, b, np.eye(a.shape[0]), 0, states=list(states))
        k = control.place(a, b, _target_poles(sub, axis, target, zeta, wn))
    else:
        raise ParameterError(f"design method: expected 'lqr' or 'place', got {method!r}")
    k = np.asarray(k).reshape(-1)
    namer = _namer(axis)
    open_loop = namer(a, states)
    closed = named_after(a, a - b @ k.reshape(1, -1), states, namer)
    return Design(models.vehicle, loop, method, states, surface, k, tuple(open_loop), tuple(closed))


__all__ = ["Design", "LOOPS", "design", "parse_weights"]
