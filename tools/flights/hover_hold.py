"""How well a multirotor holds a hover with the estimator in the loop, over many seeds.

``python -m tools.flights.hover_hold [--vehicle quad-x] [--seeds 60] [--seconds 20]
[--param NAME=VALUE ...] [--json]``: for each seed, take off to 10 m in GUIDED, settle
8 s, then record the true position for ``--seconds``; report per seed the largest
distance from where the hold started (3-D, horizontal, vertical) and the statistics
over seeds.  Without wind, what moves the vehicle is the estimate's slow error (GPS
position wander, Doppler-velocity noise, barometer drift), so this is the figure to
watch when changing the sensor models or the estimator's EK3_* noise parameters (the
closed-loop test ``tests/autopilot/test_flight.py::test_hover_holds_position`` checks
0.2 m on a dozen seeds).
"""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from autopilot import Mode
from sitl import argtypes
from sitl.simulation import Simulation

ALT_M = 10.0
SETTLE_S = 8.0


def hold_once(vehicle: str, seed: int, seconds: float, params: dict[str, float]) -> dict:
    """Largest true excursion (m) from the start of a ``seconds`` hover for one seed."""
    sim = Simulation(vehicle=vehicle, seed=seed, params=dict(params))
    ap = sim.autopilot
    if not sim.wait_ready(60.0):
        raise RuntimeError(f"seed {seed}: no position estimate within 30 s")
    ap.set_mode(Mode.GUIDED)
    result = ap.arm()
    if not result.ok:
        raise RuntimeError(f"seed {seed}: arming refused: {result.reason}")
    ap.takeoff(ALT_M)
    if not sim.run_until(lambda s: s.autopilot.mode_obj.takeoff_complete, 30.0):
        raise RuntimeError(f"seed {seed}: takeoff did not complete")
    sim.run_for(SETTLE_S)
    p0 = sim.aircraft.position_ned
    n = int(round(seconds / (sim.ap_period_us * 1e-6)))
    d = np.empty((n // 4 + 1, 3))
    k = 0
    for i in range(n):
        sim.tick()
        if i % 4 == 0:
            d[k] = sim.aircraft.position_ned - p0
            k += 1
    d = d[:k]
    return {"seed": seed, "max_m": float(np.max(np.linalg.norm(d, axis=1))),
            "horizontal_max_m": float(np.max(np.hypot(d[:, 0], d[:, 1]))),
            "vertical_max_m": float(np.max(np.abs(d[:, 2])))}


def summarise(rows: list[dict], limit_m: float) -> dict:
    v = np.array([r["max_m"] for r in rows])
    return {"seeds": len(rows), "mean_m": float(v.mean()), "max_m": float(v.max()),
            "within_limit": int(np.sum(v < limit_m)), "limit_m": limit_m,
            "horizontal_mean_m": float(np.mean([r["horizontal_max_m"] for r in rows])),
            "vertical_mean_m": float(np.mean([r["vertical_max_m"] for r in rows]))}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tools.flights.hover_hold", description=__doc__.split("\n\n")[0])
    p.add_argument("--vehicle", default="quad-x", help="vehicle name or .toml path (default quad-x)")
    p.add_argument("--seeds", type=int, default=60, metavar="N",
                   help="hover-holds to fly, seeds 0..N-1 of every noise source (default 60)")
    p.add_argument("--seconds", type=float, default=20.0, metavar="S",
                   help="simulated seconds of each hold, after the climb to 10 m and 8 s of settling (default 20)")
    p.add_argument("--limit", type=float, default=0.2, metavar="M",
                   help="largest distance from the hold point counted as held, m (default 0.2)")
    p.add_argument("--param", action="append", type=argtypes.name_value, default=[], metavar="NAME=VALUE",
                   help="set an autopilot parameter for every hold (repeatable)")
    p.add_argument("--json", action="store_true", help="print every seed's figures as JSON")
    args = p.parse_args(argv)
    params = dict(args.param)
    if args.seeds < 1 or not args.seconds > 0:
        p.error("--seeds and --seconds must be positive")
    rows = [hold_once(args.vehicle, s, args.seconds, params) for s in range(args.seeds)]
    summary = summarise(rows, args.limit)
    if args.json:
        json.dump({"vehicle": args.vehicle, "params": params, "summary": summary, "seeds": rows},
                  sys.stdout, indent=2)
        print()
        return 0
    for r in rows:
        flag = "" if r["max_m"] < args.limit else "  > limit"
        print(f"  seed {r['seed']:3d}  {r['max_m']:.3f} m  (horizontal {r['horizontal_max_m']:.3f}, "
              f"vertical {r['vertical_max_m']:.3f}){flag}")
    s = summary
    print(f"{args.vehicle}: {args.seconds:g} s hover hold over {s['seeds']} seeds: mean {s['mean_m']:.3f} m, "
          f"max {s['max_m']:.3f} m, {s['within_limit']}/{s['seeds']} within {s['limit_m']:g} m "
          f"(horizontal mean {s['horizontal_mean_m']:.3f} m, vertical mean {s['vertical_mean_m']:.3f} m)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
