"""Modal analysis of a linear model: eigenvalues with natural frequency, damping, time
constant, and a name for each mode.

For an eigenvalue ``lambda = sigma + j omega_d``: ``wn = |lambda|``, ``zeta = -sigma / wn``,
time constant ``tau = -1 / sigma`` (for a stable mode; None for sigma = 0), time to half
(stable) or double (unstable) amplitude ``ln 2 / |sigma|``.  Complex pairs are listed once
(positive imaginary part).

Multirotor modes are named after the state that participates most in them (``surge``,
``heave``, ``roll``, ``motor3``...) with a suffix for their kind (``_integrator`` for a zero
eigenvalue, ``_subsidence`` for a stable real one, ``_divergence`` for an unstable real
one, ``_oscillation`` for a complex pair).  Aircraft naming (short period, phugoid, dutch
roll, roll, spiral) is provided by the fixed-wing analysis and passed in as ``namer``.

States nothing depends on (a zero column of A: position and heading at hover) are pure
integrators, each its own zero mode named after it.  They are split off before the
eigen-decomposition: at hover they end Jordan chains (attitude -> velocity -> position),
which makes the zero eigenvalue defective and its participation factors meaningless (the
attitude zero modes used to come out as ``north_integrator_2``).  A zero column makes A
block-triangular, so the other eigenvalues and their participation factors are those of
the remaining block, where the attitude zero modes are simple: ``pitch_integrator`` and
``roll_integrator`` (nothing restores the attitude of a hovering multirotor).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.linalg

ZERO_TOL = 1e-7
STATE_GROUP = {"pn": "north", "pe": "east", "pd": "down", "u": "surge", "v": "sway",
               "w": "heave", "phi": "roll", "theta": "pitch", "psi": "yaw", "p": "roll",
               "q": "pitch", "r": "yaw"}


@dataclass(frozen=True)
class Mode:
    name: str
    eigenvalue: complex
    wn_rad_s: float
    zeta: float | None
    tau_s: float | None
    time_to_half_s: float | None
    time_to_double_s: float | None
    dominant_states: tuple[str, ...]

    def to_dict(self) -> dict:
        return {"name": self.name, "eigenvalue": [float(self.eigenvalue.real), float(self.eigenvalue.imag)],
                "wn_rad_s": self.wn_rad_s, "zeta": self.zeta, "tau_s": self.tau_s,
                "time_to_half_s": self.time_to_half_s, "time_to_double_s": self.time_to_double_s,
                "dominant_states": list(self.dominant_states)}


def characteristics(lam: complex) -> tuple[float, float | None, float | None, float | None, float | None]:
    """(wn, zeta, tau, time to half, time to double) of one eigenvalue."""
    sigma = lam.real
    wn = abs(lam)
    zeta = (-sigma / wn) if wn > ZERO_TOL else None
    tau = (-1.0 / sigma) if sigma < -ZERO_TOL else None
    half = math.log(2.0) / -sigma if sigma < -ZERO_TOL else None
    double = math.log(2.0) / sigma if sigma > ZERO_TOL else None
    return wn, zeta, tau, half, double


def _clean(lam: complex) -> complex:
    re = 0.0 if abs(lam.real) < ZERO_TOL else lam.real
    im = 0.0 if abs(lam.imag) < ZERO_TOL else lam.imag
    return complex(re, im)


def participation(w: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Participation of each state in a mode, |w_i v_i| / |w . v| (scale independent).

    A defective eigenvalue (a Jordan chain such as position <- velocity <- attitude at
    hover) has w . v = 0; its right eigenvector magnitudes are used instead.
    """
    prod = np.abs(np.conj(w) * v)
    dot = abs(np.vdot(w, v))
    if dot < 1e-8 * np.linalg.norm(w) * np.linalg.norm(v):
        return np.abs(v)
    return prod / dot


def multirotor_mode_name(lam: complex, dominant: tuple[str, ...]) -> str:
    group = STATE_GROUP.get(dominant[0], dominant[0].replace("omega", "motor"))
    if abs(lam) < ZERO_TOL:
        kind = "integrator"
    elif lam.imag != 0.0:
        kind = "oscillation"
    elif lam.real < 0.0:
        kind = "subsidence"
    else:
        kind = "divergence"
    return f"{group}_{kind}"


def pure_integrators(a: np.ndarray) -> list[int]:
    """Indices of the states no state derivative depends on (zero columns of ``A``)."""
    a = np.asarray(a, dtype=float)
    scale = max(1.0, float(np.max(np.abs(a)))) if a.size else 1.0
    return [i for i in range(a.shape[1]) if np.max(np.abs(a[:, i])) <= ZERO_TOL * scale]


def modes(a: np.ndarray, state_names: tuple[str, ...],
          namer: Callable[[complex, tuple[str, ...]], str] = multirotor_mode_name) -> list[Mode]:
    """Modes of ``A`` sorted by natural frequency (slowest first); see the module
    docstring for the pure integrators."""
    a = np.asarray(a, dtype=float)
    free = pure_integrators(a)
    out = []
    for i in free:
        wn, zeta, tau, half, double = characteristics(0j)
        dominant = (state_names[i],)
        out.append(Mode(namer(0j, dominant), 0j, wn, zeta, tau, half, double, dominant))
    keep = [i for i in range(a.shape[0]) if i not in free]
    names = tuple(state_names[i] for i in keep)
    if keep:
        vals, left, right = scipy.linalg.eig(a[np.ix_(keep, keep)], left=True, right=True)
    else:
        vals = left = right = np.zeros((0, 0))
    for k, lam in enumerate(vals):
        lam = _clean(complex(lam))
        if lam.imag < 0.0:
            continue
        mag = participation(left[:, k], right[:, k])
        order = np.argsort(-mag)
        dominant = tuple(names[i] for i in order[:3] if mag[i] > 1e-3 * mag[order[0]])
        wn, zeta, tau, half, double = characteristics(lam)
        out.append(Mode(namer(lam, dominant), lam, wn, zeta, tau, half, double, dominant))
    out.sort(key=lambda m: (m.wn_rad_s, m.name))
    return numbered(out)


def numbered(found: list[Mode]) -> list[Mode]:
    """Repeated names get _1, _2 ... in list order (e.g. four motor lags of one frame
    share a pole)."""
    seen: dict[str, int] = {}
    for m in found:
        seen[m.name] = seen.get(m.name, 0) + 1
    counts: dict[str, int] = {}
    result = []
    for m in found:
        if seen[m.name] > 1:
            counts[m.name] = counts.get(m.name, 0) + 1
            m = Mode(f"{m.name}_{counts[m.name]}", m.eigenvalue, m.wn_rad_s, m.zeta, m.tau_s,
                     m.time_to_half_s, m.time_to_double_s, m.dominant_states)
        result.append(m)
    return result
