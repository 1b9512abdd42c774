"""Aircraft mode identification: short period, phugoid, dutch roll, roll, spiral.

Each decoupled model's eigenvalues go through :func:`tools.analysis.modes.modes` (frequency,
damping, time constant, time to half/double amplitude, dominant states) and are then
named by their place in the spectrum, the classical way:

* longitudinal: of the oscillatory pairs the fastest is the ``short_period`` and the
  slowest the ``phugoid``; real roots (a phugoid split into two, an altitude state) get
  ``phugoid_real``/``short_period_real`` by whether they are slower or faster than the
  geometric mean of the other roots, and ``altitude`` for the zero root of ``h``;
* lateral: the (fastest) oscillatory pair is the ``dutch_roll``, a slower one the
  ``roll_spiral_oscillation``; of the real roots the fastest is ``roll`` (subsidence),
  the slowest ``spiral``; a zero root of ``psi`` is ``heading``.

Any other root keeps the generic name :mod:`tools.analysis.modes` gives it.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import scipy.linalg
from scipy.optimize import linear_sum_assignment

from tools.analysis.modes import ZERO_TOL, Mode, modes, numbered, participation

LONGITUDINAL = "longitudinal"
LATERAL = "lateral"


def _rename(m: Mode, name: str) -> Mode:
    return dataclasses.replace(m, name=name)


def _split(found: list[Mode]) -> tuple[list[Mode], list[Mode], list[Mode]]:
    zero = [m for m in found if m.wn_rad_s < ZERO_TOL]
    osc = sorted((m for m in found if m.eigenvalue.imag != 0.0 and m not in zero),
                 key=lambda m: m.wn_rad_s)
    real = sorted((m for m in found if m.eigenvalue.imag == 0.0 and m not in zero),
                  key=lambda m: abs(m.eigenvalue.real))
    return zero, osc, real


def longitudinal_modes(a: np.ndarray, state_names) -> list[Mode]:
    """Named modes of a longitudinal A (states u, alpha, q, theta [, h])."""
    zero, osc, real = _split(modes(a, tuple(state_names)))
    out = [_rename(m, "altitude") for m in zero]
    if len(osc) >= 2:
        out += [_rename(osc[0], "phugoid"), _rename(osc[-1], "short_period")]
        out += [_rename(m, f"longitudinal_oscillation_{i + 1}") for i, m in enumerate(osc[1:-1])]
        out += [_rename(m, f"longitudinal_real_{i + 1}") for i, m in enumerate(real)]
    elif len(osc) == 1:
        fast = all(osc[0].wn_rad_s > abs(r.eigenvalue.real) for r in real)
        out.append(_rename(osc[0], "short_period" if fast else "phugoid"))
        other = "phugoid_real" if fast else "short_period_real"
        out += [_rename(m, f"{other}_{i + 1}") for i, m in enumerate(real)]
    else:
        half = len(real) // 2
        out += [_rename(m, f"phugoid_real_{i + 1}") for i, m in enumerate(real[:half])]
        out += [_rename(m, f"short_period_real_{i + 1}") for i, m in enumerate(real[half:])]
    return sorted(out, key=lambda m: m.wn_rad_s)


def lateral_modes(a: np.ndarray, state_names) -> list[Mode]:
    """Named modes of a lateral A (states beta, p, r, phi [, psi])."""
    zero, osc, real = _split(modes(a, tuple(state_names)))
    out = [_rename(m, "heading") for m in zero]
    if osc:
        out.append(_rename(osc[-1], "dutch_roll"))
        # a second, slower pair is roll and spiral coupled into an oscillation (e.g. under
        # bank-angle feedback: the "lateral phugoid")
        out += [_rename(m, "roll_spiral_oscillation" if len(osc) == 2 else f"lateral_oscillation_{i + 1}")
                for i, m in enumerate(osc[:-1])]
    if len(real) >= 2:
        out += [_rename(real[0], "spiral"), _rename(real[-1], "roll")]
        out += [_rename(m, f"lateral_real_{i + 1}") for i, m in enumerate(real[1:-1])]
    elif real:
        out.append(_rename(real[0], "roll" if osc else "lateral_real_1"))
    return sorted(out, key=lambda m: m.wn_rad_s)


def named_after(a_open: np.ndarray, a_closed: np.ndarray, state_names, namer) -> list[Mode]:
    """Modes of a closed loop ``a_closed`` named after the open-loop mode (of ``a_open``,
    named by ``namer``: :func:`longitudinal_modes` / :func:`lateral_modes`) each one grew
    out of -- matched one to one by mode shape (eigenvector magnitudes), not by place in
    the spectrum: feedback moves poles past one another (a yaw damper's 0.05 s real pole
    is the dutch roll split in two, not the spiral).  A closed-loop pair made of two
    open-loop modes is ``<a>_<b>_oscillation`` (roll and spiral coupled by bank feedback:
    ``roll_spiral_oscillation``); a real pole from an open-loop pair ``<pair>_real``."""
    open_named = namer(a_open, state_names)
    vo, so = _shapes(a_open)
    vc, sc = _shapes(a_closed)
    name_of = [min(open_named, key=lambda m: _gap(m.eigenvalue, lam)).name for lam in vo]
    rows, cols = linear_sum_assignment(-np.abs(sc.T @ so))
    origin = dict(zip(rows.tolist(), cols.tolist()))
    osc_open = {m.name for m in open_named if m.eigenvalue.imag != 0.0}
    out = []
    for m in modes(a_closed, tuple(state_names)):
        tol = 1e-9 * max(1.0, abs(m.eigenvalue))
        idx = [i for i, lam in enumerate(vc) if _gap(m.eigenvalue, lam) <= tol]
        names = sorted({name_of[origin[i]] for i in idx}) or [m.name]
        if len(names) > 1:
            name = "_".join(n.removesuffix("_oscillation") for n in names) + "_oscillation"
        elif m.eigenvalue.imag == 0.0 and names[0] in osc_open:
            name = f"{names[0]}_real"
        else:
            name = names[0]
        out.append(_rename(m, name))
    return numbered(sorted(out, key=lambda m: m.wn_rad_s))


def _gap(listed: complex, lam: complex) -> float:
    """How far ``lam`` is from a mode listed by ``listed`` (a pair is listed once)."""
    return min(abs(lam - listed), abs(lam - listed.conjugate()))


def _shapes(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and each one's participation factors (columns, unit norm: how much
    each state takes part in the mode; independent of the states' units)."""
    vals, left, right = scipy.linalg.eig(np.asarray(a, dtype=float), left=True, right=True)
    parts = np.stack([participation(left[:, k], right[:, k]) for k in range(len(vals))], axis=1)
    return vals, parts / np.maximum(np.linalg.norm(parts, axis=0), 1e-300)


def aircraft_modes(longitudinal, lateral) -> list[Mode]:
    """All named modes of a pair of decoupled StateSpace models, longitudinal first."""
    return (longitudinal_modes(longitudinal.A, longitudinal.state_labels)
            + lateral_modes(lateral.A, lateral.state_labels))


def by_name(found: list[Mode]) -> dict[str, Mode]:
    """Modes keyed by name."""
    return {m.name: m for m in found}


def mode_figures(found: list[Mode]) -> dict[str, float | None]:
    """The figures seed 004's sensitivity study plots: short-period and phugoid wn and
    zeta, dutch-roll wn and zeta, roll and spiral time constants (``-1/lambda``, s;
    negative when divergent, as seed 004's ``troll``/``tspr``)."""
    m = by_name(found)

    def get(name, attr):
        mode = m.get(name)
        return None if mode is None else getattr(mode, attr)

    def time_constant(name):
        mode = m.get(name)
        return None if mode is None or mode.eigenvalue.real == 0.0 else -1.0 / mode.eigenvalue.real

    return {"short_period_wn": get("short_period", "wn_rad_s"),
            "short_period_zeta": get("short_period", "zeta"),
            "phugoid_wn": get("phugoid", "wn_rad_s"), "phugoid_zeta": get("phugoid", "zeta"),
            "dutch_roll_wn": get("dutch_roll", "wn_rad_s"),
            "dutch_roll_zeta": get("dutch_roll", "zeta"),
            "roll_tau_s": time_constant("roll"), "spiral_tau_s": time_constant("spiral")}
