"""The navigation filter over many flights: ``python -m tools.flights.estimator_sweep``.

Flies missions headless (:func:`sitl.fly.fly`, the code path of ``skyloop fly``) for every
vehicle x mission x steady wind speed x turbulence level, ``--seeds`` seeds per cell, the
wind direction drawn per seed from the cell's seed sequence (so "several directions" are
covered without multiplying the grid), and reports per cell and overall the distribution
(median, p95, max) of the landing error (truth), the attitude error of the estimate
(rotation angle between estimated and true attitude: rms and max over the flight) and
the horizontal position error of the estimate, with the failures against the criteria:

    completed, landing error < 1.5 m, attitude rms < 1.5 deg, attitude max < 5 deg,
    horizontal position error max < 2.5 m

Flights run in ``--workers`` processes (default: all cores).  Each flight is reproducible
with the ``skyloop fly`` command printed for it (``--json`` lists every flight).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

MISSIONS_DIR = Path(__file__).resolve().parents[2] / "missions"
DEFAULT_MISSIONS = ("square.waypoints", "tour.waypoints", "fast_legs.waypoints")
DEFAULT_VEHICLES = ("quad-x", "hexa-x", "y6")
DEFAULT_WINDS = (0.0, 5.0, 10.0, 12.0)
DEFAULT_TURBULENCE = ("none", "light", "moderate")
CRITERIA = {"landing_error_m": 1.5, "attitude_rms_deg": 1.5, "attitude_max_deg": 5.0,
            "horizontal_max_m": 2.5}


@dataclass(frozen=True)
class Case:
    vehicle: str
    mission: str
    wind_m_s: float
    wind_dir_deg: float
    turbulence: str
    seed: int
    params: tuple[tuple[str, float], ...] = ()

    @property
    def cell(self) -> tuple:
        return (self.vehicle, Path(self.mission).name, self.wind_m_s, self.turbulence)

    def command(self) -> str:
        wind = f" --wind {self.wind_m_s:g},{self.wind_dir_deg:g}" if self.wind_m_s else ""
        turb = f" --turbulence {self.turbulence}" if self.turbulence != "none" else ""
        par = "".join(f" --param {k}={v:g}" for k, v in self.params)
        return (f"skyloop fly --vehicle {self.vehicle} --mission {self.mission}{wind}{turb} "
                f"--seed {self.seed}{par}")


def cases(vehicles, missions, winds, turbulence, seeds: int, first_seed: int = 0,
          params: dict[str, float] | None = None) -> list[Case]:
    """The grid, with one wind direction per seed (deterministic in the seed)."""
    out = []
    for v in vehicles:
        for m in missions:
            for w in winds:
                for turb in turbulence:
                    for s in range(first_seed, first_seed + seeds):
                        direction = float(np.random.default_rng([s, 7]).uniform(0.0, 360.0)) if w else 0.0
                        out.append(Case(v, str(m), float(w), round(direction, 1), turb, s,
                                        tuple(sorted((params or {}).items()))))
    return out


def fly_case(case: Case) -> dict:
    """One flight; the fly report's figures that the sweep judges."""
    from sitl.fly import fly
    from sitl.missionfile import load_mission
    from sitl.simulation import SimConfig
    from vehicles import WindSpec
    from vehicles.wind import turbulence_level

    wind = WindSpec(case.wind_m_s, case.wind_dir_deg,
                    turbulence_w20_m_s=turbulence_level(case.turbulence))
    report = fly(load_mission(case.mission), SimConfig(vehicle=case.vehicle, seed=case.seed,
                                                       wind=wind, params=dict(case.params)))
    est = report.estimator
    row = {"vehicle": case.vehicle, "mission": Path(case.mission).name, "wind_m_s": case.wind_m_s,
           "wind_dir_deg": case.wind_dir_deg, "turbulence": case.turbulence, "seed": case.seed,
           "exit": report.exit.value,
           "landing_error_m": report.landing_error_m if report.landing_error_m is not None else math.inf,
           "max_tilt_deg": report.max_tilt_deg,
           "attitude_rms_deg": est.get("attitude_rms_deg", math.inf),
           "attitude_max_deg": est.get("attitude_max_deg", math.inf),
           "horizontal_max_m": est.get("horizontal_max_m", math.inf),
           "vertical_max_m": est.get("vertical_max_m", math.inf),
           "command": case.command()}
    row["failed"] = failures(row)
    return row


def failures(row: dict) -> list[str]:
    out = [] if row["exit"] == "completed" else [f"exit {row['exit']}"]
    for key, limit in CRITERIA.items():
        if not row[key] < limit:
            out.append(f"{key} {row[key]:.3g} >= {limit:g}")
    return out


def distribution(values) -> dict:
    a = np.asarray([v for v in values], dtype=float)
    if a.size == 0:
        return {"median": math.nan, "p95": math.nan, "max": math.nan}
    return {"median": float(np.median(a)), "p95": float(np.percentile(a, 95)), "max": float(a.max())}


def summarise(rows: list[dict]) -> dict:
    keys = list(CRITERIA) + ["vertical_max_m", "max_tilt_deg"]
    return {"flights": len(rows), "failed": sum(1 for r in rows if r["failed"]),
            **{k: distribution(r[k] for r in rows) for k in keys}}


def run(all_cases: list[Case], workers: int) -> list[dict]:
    if workers <= 1:
        return [fly_case(c) for c in all_cases]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(fly_case, all_cases, chunksize=4))


def _table(rows: list[dict]) -> list[str]:
    cells: dict[tuple, list[dict]] = {}
    for r in rows:
        cells.setdefault((r["vehicle"], r["mission"], r["wind_m_s"], r["turbulence"]), []).append(r)
    lines = [f"{'vehicle':<8} {'mission':<20} {'wind':>5} {'turb':<9} {'n':>3} {'fail':>4}  "
             f"{'landing m med/p95/max':>22}  {'att rms deg med/p95/max':>24}  "
             f"{'att max deg med/p95/max':>24}  {'pos max m med/p95/max':>22}"]
    def f(d):
        return f"{d['median']:6.2f}/{d['p95']:6.2f}/{d['max']:6.2f}"
    for key, group in cells.items():
        s = summarise(group)
        lines.append(f"{key[0]:<8} {key[1]:<20} {key[2]:5.1f} {key[3]:<9} {s['flights']:3d} {s['failed']:4d}  "
                     f"{f(s['landing_error_m']):>22}  {f(s['attitude_rms_deg']):>24}  "
                     f"{f(s['attitude_max_deg']):>24}  {f(s['horizontal_max_m']):>22}")
    return lines


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tools.flights.estimator_sweep", description=__doc__.split("\n\n")[0])
    p.add_argument("--vehicles", default=",".join(DEFAULT_VEHICLES), help="comma-separated vehicle names")
    p.add_argument("--missions", default=",".join(DEFAULT_MISSIONS),
                   help="comma-separated mission files (names are looked up in missions/)")
    p.add_argument("--winds", default=",".join(f"{w:g}" for w in DEFAULT_WINDS), help="steady wind speeds, m/s")
    p.add_argument("--turbulence", default=",".join(DEFAULT_TURBULENCE), help="turbulence levels")
    p.add_argument("--seeds", type=int, default=30, help="seeds per cell (default 30)")
    p.add_argument("--first-seed", type=int, default=0, help="first seed (default 0)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE", help="autopilot parameter for every flight")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes (default: all cores)")
    p.add_argument("--json", action="store_true", help="every flight and the summary as JSON")
    args = p.parse_args(argv)
    missions = [m if Path(m).exists() else os.path.relpath(MISSIONS_DIR / m) for m in args.missions.split(",") if m]
    params = {k: float(v) for k, v in (item.split("=", 1) for item in args.param)}
    todo = cases(args.vehicles.split(","), missions, _floats(args.winds), args.turbulence.split(","),
                 args.seeds, args.first_seed, params)
    rows = run(todo, args.workers)
    summary = summarise(rows)
    if args.json:
        print(json.dumps({"summary": summary, "flights": rows}, indent=1, default=float))
        return 0 if not summary["failed"] else 1
    print("\n".join(_table(rows)))
    print(f"overall: {summary['flights']} flights, {summary['failed']} failed the criteria "
          f"({', '.join(f'{k} < {v:g}' for k, v in CRITERIA.items())})")
    for r in rows:
        if r["failed"]:
            print(f"  FAIL {'; '.join(r['failed'])}: {r['command']}")
    return 0 if not summary["failed"] else 1


if __name__ == "__main__":
    sys.exit(main())
