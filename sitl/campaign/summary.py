"""What a campaign's flights say: per cell and overall, the pass rate with its Wilson 95 %
score interval, the landing error's median / p95 / max with CEP and R95, tilt and energy,
and the worst flights with the command that flies each again.  ``summary.json`` holds it;
:func:`render` prints it.

The Wilson interval (Wilson 1927) is the one to quote for a pass rate: unlike the normal
approximation it stays inside [0, 1] and is honest at 0 or n successes (what
``scipy.stats.binomtest(k, n).proportion_ci(method="wilson")`` gives).  CEP is the radius
around the target holding half the landings (the median radial error), R95 the radius
holding 95 %.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

Z_95 = 1.959963984540054          # two-sided 95 % normal quantile
WORST = 10


def wilson(k: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion ``k``/``n`` (0-1)."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


def distribution(values) -> dict:
    a = np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if a.size == 0:
        return {"n": 0, "median": None, "p95": None, "max": None}
    return {"n": int(a.size), "median": float(np.median(a)), "p95": float(np.percentile(a, 95)),
            "max": float(a.max())}


def group_stats(rows: list[dict]) -> dict:
    n = len(rows)
    k = sum(1 for r in rows if r["passed"])
    landing = distribution(r["landing_error_m"] for r in rows)
    return {"flights": n, "passed": k, "errors": sum(1 for r in rows if r["status"] != "flown"),
            "pass_rate": k / n if n else None, "wilson_95": list(wilson(k, n)),
            "landing_error_m": landing, "cep_m": landing["median"], "r95_m": landing["p95"],
            "max_tilt_deg": distribution(r["max_tilt_deg"] for r in rows),
            "energy_wh": distribution(r["energy_wh"] for r in rows),
            "exits": _counts(r["exit"] or r["status"] for r in rows)}


def _counts(values) -> dict:
    out: dict = {}
    for v in values:
        out[v] = out.get(v, 0) + 1
    return out


def _badness(r: dict) -> tuple:
    landing = r["landing_error_m"]
    return (r["passed"], r["status"] == "flown", -(landing if landing is not None else math.inf),
            -(r["max_tilt_deg"] or 0.0))


def worst(rows: list[dict], n: int = WORST) -> list[dict]:
    """Failed flights first (errors, then the largest landing error), then the worst passing."""
    keep = ("flight_id", "cell", "seed", "status", "exit", "failed_criteria", "landing_error_m",
            "max_tilt_deg", "error", "log", "command")
    return [{k: r[k] for k in keep} for r in sorted(rows, key=_badness)[:n]]


def summarise(rows: list[dict], manifest: dict) -> dict:
    """The summary of a campaign's rows; ``ok`` is what the exit status says."""
    by_cell: dict[str, list[dict]] = {}
    for r in rows:
        by_cell.setdefault(r["cell"], []).append(r)
    overall = group_stats(rows)
    expected = manifest.get("flights", len(rows))
    required = manifest.get("min_pass_rate", 1.0)
    rate = overall["pass_rate"]
    complete = len(rows) >= expected
    return {"name": manifest.get("name"), "flights_expected": expected, "complete": complete,
            "criteria": manifest.get("criteria", {}), "min_pass_rate": required,
            "ok": bool(complete and rate is not None and rate >= required), "overall": overall,
            "cells": {cell: group_stats(rs) for cell, rs in by_cell.items()}, "worst": worst(rows)}


def write_summary(out: Path, summary: dict) -> Path:
    path = Path(out) / "summary.json"
    path.write_text(json.dumps(summary, indent=2))
    return path


def _m(v, unit: str = " m") -> str:
    return "-" if v is None else f"{v:.2f}{unit}"


def _rate(s: dict) -> str:
    lo, hi = s["wilson_95"]
    rate = "-" if s["pass_rate"] is None else f"{100 * s['pass_rate']:.1f} %"
    return f"{rate} (95 % CI {100 * lo:.1f}-{100 * hi:.1f} %)"


def render(summary: dict, run_line: str = "") -> str:
    """The terminal summary."""
    o = summary["overall"]
    lines = [f"campaign {summary['name']}: {o['flights']}/{summary['flights_expected']} flights"
             + (f"; {run_line}" if run_line else "")]
    verdict = "PASS" if summary["ok"] else "FAIL"
    if not summary["complete"]:
        verdict += " (incomplete: --resume to finish)"
    lines.append(f"passed {o['passed']}/{o['flights']} = {_rate(o)}; required "
                 f"{100 * summary['min_pass_rate']:g} %: {verdict}")
    le = o["landing_error_m"]
    lines.append(f"landing error: median {_m(le['median'])}, p95 {_m(le['p95'])}, max {_m(le['max'])} "
                 f"({le['n']} landed); CEP {_m(o['cep_m'])}, R95 {_m(o['r95_m'])}")
    t, e = o["max_tilt_deg"], o["energy_wh"]
    lines.append(f"max tilt: median {_m(t['median'], ' deg')}, max {_m(t['max'], ' deg')}; energy: median "
                 f"{_m(e['median'], ' Wh')}, max {_m(e['max'], ' Wh')}; exits {o['exits']}")
    lines.append("per cell:  passed  rate (95 % CI)                  landing p95  cell")
    for cell, s in summary["cells"].items():
        lines.append(f"  {s['passed']:>4}/{s['flights']:<4} {_rate(s):<33} {_m(s['landing_error_m']['p95']):>9}  {cell}")
    bad = [w for w in summary["worst"] if w["status"] != "flown" or w["failed_criteria"]]
    lines.append(f"worst flights ({len(bad)} failed shown):" if bad else "no flight failed; the worst landings:")
    for w in (bad or summary["worst"][:3]):
        why = w["error"] or (f"failed {w['failed_criteria'].replace(',', ', ')}" if w["failed_criteria"]
                             else "passed")
        lines.append(f"  {w['flight_id']} {w['exit'] or w['status']}, landing {_m(w['landing_error_m'])}: {why}")
        lines.append(f"      {w['command']}")
    return "\n".join(lines)
