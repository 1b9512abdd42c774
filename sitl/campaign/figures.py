"""The campaign report's figures (matplotlib, Agg, no pyplot state), each returned as PNG
bytes: landing scatter per cell, error histograms, pass rate against wind speed and
direction, and the worst flight's time series."""
from __future__ import annotations

import io
import math
from collections import defaultdict

import numpy as np

from sitl.campaign.summary import wilson
from skyloop.errors import SkyloopError

MAX_SCATTER_CELLS = 48
PASS, FAIL = "#2b8a3e", "#c92a2a"
SECTORS = 8
DODGE = 0.06          # sideways offset between series, a fraction of the axis step


def _figure(w: float, h: float):
    try:
        from matplotlib.figure import Figure
    except ImportError:
        raise SkyloopError("the campaign report's figures need matplotlib (pip install matplotlib)") from None
    return Figure(figsize=(w, h), dpi=90, layout="constrained")


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def _circle(ax, r: float | None, style: str, label: str) -> None:
    if r is None or not math.isfinite(r):
        return
    a = np.linspace(0.0, 2 * math.pi, 90)
    ax.plot(r * np.sin(a), r * np.cos(a), style, lw=0.8, label=label)


def landing_scatter(rows: list[dict], cells: dict) -> bytes:
    """Where each flight landed relative to its target (east right, north up), a panel per
    cell (the first MAX_SCATTER_CELLS), with its CEP and R95 circles."""
    by_cell = defaultdict(list)
    for r in rows:
        if r["landing_n_m"] is not None:
            by_cell[r["cell"]].append(r)
    names = [c for c in cells if c in by_cell][:MAX_SCATTER_CELLS]
    n = max(1, len(names))
    cols = min(6, n)
    nrows = math.ceil(n / cols)
    fig = _figure(2.6 * cols, 2.6 * nrows + 0.4)
    lim = max([abs(v) for r in rows for v in (r["landing_n_m"], r["landing_e_m"]) if v is not None] + [0.5]) * 1.1
    for i, cell in enumerate(names):
        ax = fig.add_subplot(nrows, cols, i + 1)
        pts = by_cell[cell]
        for ok, colour in ((True, PASS), (False, FAIL)):
            sel = [p for p in pts if p["passed"] is ok]
            ax.scatter([p["landing_e_m"] for p in sel], [p["landing_n_m"] for p in sel], s=9, c=colour)
        _circle(ax, cells[cell]["cep_m"], "k-", "CEP")
        _circle(ax, cells[cell]["r95_m"], "k--", "R95")
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.axhline(0, c="0.8", lw=0.5)
        ax.axvline(0, c="0.8", lw=0.5)
        ax.set_title(_short(cell), fontsize=6.5)
        ax.tick_params(labelsize=6)
    fig.suptitle("landing point - target (m; east right, north up; green passed, red failed; "
                 "CEP solid, R95 dashed)", fontsize=8)
    return _png(fig)


def _short(cell: str) -> str:
    parts = cell.split(" | ")
    return "\n".join([" | ".join(parts[:2]), " | ".join(parts[2:])])


def histograms(rows: list[dict]) -> bytes:
    """Landing error and max tilt, one histogram per vehicle."""
    fig = _figure(10, 3.2)
    by_vehicle = defaultdict(list)
    for r in rows:
        by_vehicle[r["vehicle"]].append(r)
    for k, (key, label) in enumerate((("landing_error_m", "landing error (m)"), ("max_tilt_deg", "max tilt (deg)"),
                                      ("energy_wh", "energy (Wh)"))):
        ax = fig.add_subplot(1, 3, k + 1)
        values = [v for r in rows if (v := r[key]) is not None]
        if not values:
            continue
        bins = np.linspace(0.0, max(values) * 1.05 + 1e-9, 30)
        for vehicle, rs in by_vehicle.items():
            ax.hist([r[key] for r in rs if r[key] is not None], bins=bins, histtype="step", label=vehicle)
        ax.set_xlabel(label)
        ax.set_ylabel("flights")
        ax.legend(fontsize=7)
    return _png(fig)


def _rates(groups: dict) -> tuple:
    xs = sorted(groups)
    k = np.array([sum(r["passed"] for r in groups[x]) for x in xs])
    n = np.array([len(groups[x]) for x in xs])
    p = k / n
    ci = np.array([wilson(int(a), int(b)) for a, b in zip(k, n)])
    return np.array(xs, dtype=float), p, np.clip(np.vstack([p - ci[:, 0], ci[:, 1] - p]), 0.0, None)


def pass_rates(rows: list[dict]) -> bytes:
    """Pass rate (with Wilson 95 % bars) against wind speed, a line per vehicle x mission
    (x failure scenario), and against the direction the wind blows from, in sectors."""
    fig = _figure(10, 3.4)
    ax1, ax2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    series = defaultdict(lambda: defaultdict(list))
    sectors = defaultdict(lambda: defaultdict(list))
    width = 360.0 / SECTORS
    several = len({r["failure"] for r in rows}) > 1
    for r in rows:
        key = f"{r['vehicle']} {r['mission'].rsplit('/', 1)[-1]}" + (f" {r['failure']}" if several else "")
        series[key][r["wind_speed_m_s"]].append(r)
        if r["wind_speed_m_s"]:
            sectors[key][(math.floor((r["wind_dir_deg"] % 360.0 + width / 2) / width) % SECTORS) * width].append(r)
    speeds = sorted({r["wind_speed_m_s"] for r in rows})
    step = min(np.diff(speeds)) if len(speeds) > 1 else 1.0
    for i, (key, groups) in enumerate(series.items()):       # dodged sideways so the bars show
        x, p, err = _rates(groups)
        dodge = (i - (len(series) - 1) / 2) * DODGE
        ax1.errorbar(x + dodge * step, 100 * p, yerr=100 * err, marker="o", ms=3, capsize=2, label=key)
    for i, (key, groups) in enumerate(sectors.items()):
        x, p, err = _rates(groups)
        dodge = (i - (len(sectors) - 1) / 2) * DODGE
        ax2.errorbar(x + dodge * width, 100 * p, yerr=100 * err, fmt="o", ms=3, capsize=2, label=key)
    ax1.set_xlabel("wind speed (m/s)")
    ax2.set_xlabel(f"wind from (deg, {SECTORS} sectors; windy flights)")
    for ax in (ax1, ax2):
        ax.set_ylabel("passed (%)")
        ax.set_ylim(-5, 105)
        ax.grid(alpha=0.3)
    ax1.legend(fontsize=7)
    return _png(fig)


def time_series(track: dict, title: str) -> bytes:
    """Track (north vs east), altitude, tilt and ground speed of one flight."""
    fig = _figure(10, 3.4)
    ax = fig.add_subplot(1, 3, 1)
    ax.plot(track["east_m"], track["north_m"], lw=1)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax2 = fig.add_subplot(1, 3, 2)
    ax2.plot(track["t_s"], track["alt_m"], lw=1)
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("altitude above home (m)")
    ax3 = fig.add_subplot(1, 3, 3)
    ax3.plot(track["t_s"], track["tilt_deg"], lw=1, label="tilt (deg)")
    ax3.plot(track["t_s"], track["speed_m_s"], lw=1, label="ground speed (m/s)")
    ax3.set_xlabel("time (s)")
    ax3.legend(fontsize=7)
    fig.suptitle(title, fontsize=8)
    return _png(fig)
