"""Plots of responses and sweeps (matplotlib, imported only when a plot is asked for).

Angles and rates are drawn in degrees and deg/s, speeds in m/s, accelerations in g,
like seed 004's Figures 2, 4 and 5 (linear solid, nonlinear dashed).
"""
from __future__ import annotations

import math
from pathlib import Path

from tools.analysis.aircraft.response import ResponseData
from tools.analysis.aircraft.sweep import SweepResult
from vehicles.atmosphere import G0_M_S2

# output -> (label, scale from SI)
SCALES = {"a_z": ("a_z (g)", 1.0 / G0_M_S2), "a_y": ("a_y (g)", 1.0 / G0_M_S2),
          "u": ("u (m/s)", 1.0), "alpha": ("alpha (deg)", 180.0 / math.pi),
          "beta": ("beta (deg)", 180.0 / math.pi), "q": ("q (deg/s)", 180.0 / math.pi),
          "p": ("p (deg/s)", 180.0 / math.pi), "r": ("r (deg/s)", 180.0 / math.pi),
          "theta": ("theta (deg)", 180.0 / math.pi), "phi": ("phi (deg)", 180.0 / math.pi),
          "gamma": ("gamma (deg)", 180.0 / math.pi)}
SWEEP_FIGURES = (("short_period_wn", "short-period wn (rad/s)"),
                 ("short_period_zeta", "short-period zeta"),
                 ("phugoid_wn", "phugoid wn (rad/s)"), ("phugoid_zeta", "phugoid zeta"),
                 ("dutch_roll_wn", "dutch-roll wn (rad/s)"), ("dutch_roll_zeta", "dutch-roll zeta"),
                 ("roll_tau_s", "roll time constant (s)"), ("spiral_tau_s", "spiral time constant (s)"))
MIN_REL_SPAN = 0.01           # a sweep figure varying less than 1 % of its size is drawn flat


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_response(data: ResponseData, path: str | Path) -> Path:
    """Write a grid of the response time histories (and the input) to ``path``."""
    plt = _pyplot()
    names = list(data.linear)
    n = len(names) + 1
    cols = 2
    rows = (n + 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(10, 2.2 * rows), sharex=True)
    axes = axes.ravel()
    for ax, name in zip(axes, names):
        label, k = SCALES.get(name, (name, 1.0))
        ax.plot(data.time_s, data.linear[name] * k, "k-", label="linear")
        if data.nonlinear is not None:
            ax.plot(data.time_s, data.nonlinear[name] * k, "r--", label="nonlinear")
        ax.set_ylabel(label)
        ax.grid(True)
    ax = axes[len(names)]
    ax.plot(data.time_s, data.command_rad * 180.0 / math.pi, "k-", label="command")
    if data.surface_rad is not None:
        ax.plot(data.time_s, data.surface_rad * 180.0 / math.pi, "r--", label="surface")
    ax.set_ylabel(f"{data.signal.surface} (deg)")
    ax.grid(True)
    for extra in axes[len(names) + 1:]:
        extra.set_visible(False)
    for ax in axes[len(names) + 1 - cols:len(names) + 1]:     # the lowest shown plot of each column
        ax.tick_params(labelbottom=True)
        ax.set_xlabel("time (s)")
    axes[0].legend(loc="best", fontsize="small")
    fig.suptitle(f"{data.vehicle}: {data.signal.label}")
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _plain_axis(ax, ys: list[float]) -> None:
    """Tick labels as plain numbers (no '+1.69' offset, no 1e-4 scale), and a figure that
    hardly varies drawn flat -- a y range of at least MIN_REL_SPAN of its size -- with
    how little it varies said on the plot, so a 1e-4 change does not look like a trend."""
    ax.ticklabel_format(axis="y", useOffset=False, style="plain")
    if not ys:
        return
    lo, hi = min(ys), max(ys)
    mid, size = 0.5 * (lo + hi), max(abs(lo), abs(hi))
    if size > 0 and hi - lo < MIN_REL_SPAN * size:
        ax.set_ylim(mid - MIN_REL_SPAN * size, mid + MIN_REL_SPAN * size)
        ax.text(0.02, 0.9, f"varies by {100 * (hi - lo) / size:.2g} %", transform=ax.transAxes,
                fontsize=7, va="top")


def plot_sweep(result: SweepResult, path: str | Path) -> Path:
    """Write the mode figures vs the swept derivative (seed 004 Figures 7-14) to ``path``."""
    plt = _pyplot()
    shown = [(k, lab) for k, lab in SWEEP_FIGURES
             if any(r[k] is not None for r in result.rows)]
    rows = (len(shown) + 1) // 2
    fig, axes = plt.subplots(rows, 2, figsize=(10, 2.4 * rows), sharex=True)
    axes = axes.ravel()
    for ax, (key, label) in zip(axes, shown):
        ys = result.series(key)
        ax.plot(result.values, ys, "ko-")
        ax.axvline(result.base_value, color="0.6", lw=0.8)
        ax.set_ylabel(label)
        ax.grid(True)
        _plain_axis(ax, [y for y in ys if y is not None and math.isfinite(y)])
    for extra in axes[len(shown):]:
        extra.set_visible(False)
    for ax in axes[-2:]:
        ax.set_xlabel(result.param)
    fig.suptitle(f"{result.vehicle}: mode characteristics vs {result.param} ({result.method})")
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
