"""What the navigation filter costs: ``python -m tools.bench.ekf [--vehicle NAME]``.

A vehicle is flown to a hover on its own filter (aligned, using GPS), then each of the
filter's pieces runs ``--calls`` times in one compiled loop on a copy of that filter
(so no Python dispatch is in the figure), and the whole 400 Hz tick is timed with the
filter (AHRS_EKF_TYPE 3) and without it (10, the simulator's truth) in the same hover.  Per call, in microseconds: the covariance prediction (one 12.5 ms filter step:
the 23-state F P F^T + Q), the GPS fusion (velocity NED + position NE, sequential scalar
updates with their gates), the baro height fusion, the 3-axis magnetometer fusion.
Figures are printed beside the plain-Python physics baseline measured in the same run
(machines and loads differ several-fold; ratios travel)."""
from __future__ import annotations

import argparse
import json
import time

import numpy as np
from numba import njit

from autopilot import Mode
from autopilot.ekf.filter import ekf_update_nb
from autopilot.ekf.fusion import fuse_gps_nb, fuse_height_nb
from autopilot.ekf.mag import fuse_mag3_nb
from autopilot.ekf.quat import dcm
from autopilot.ekf.predict import delayed_index_nb, predict_covariance_nb, predict_states_nb
from sitl.simulation import SimConfig, Simulation
from tools.bench.loop import physics_baseline


@njit(cache=True)
def _predict_loop(w, g, n: int) -> float:
    e = w[0]
    k = delayed_index_nb(e)
    dt, da, dv, r = predict_states_nb(e, k)
    acc = 0.0
    for _ in range(n):
        predict_covariance_nb(e, g, dt, da, dv, r, e.q_var)
        acc += e.P[0, 0]
    return acc


@njit(cache=True)
def _gps_loop(w, n: int) -> float:
    e = w[0]
    k = delayed_index_nb(e)
    acc = 0.0
    for _ in range(n):
        a, b = fuse_gps_nb(e, k, 0.09, 0.16, 0.25, 500.0, 500.0, True, True)
        acc += e.P[3, 3] + a + b
    return acc


@njit(cache=True)
def _height_loop(w, n: int) -> float:
    e = w[0]
    acc = 0.0
    for _ in range(n):
        acc += fuse_height_nb(e, e.pos[2] + 0.01, 0.25, 500.0, 1.0) + e.P[8, 8]
    return acc


@njit(cache=True)
def _mag_loop(w, n: int) -> float:
    """Fusions of a field sample the filter predicts to within 1 mGauss per axis."""
    e = w[0]
    acc = 0.0
    for _ in range(n):
        r = dcm(e.q[0], e.q[1], e.q[2], e.q[3])
        me = e.mag_e
        mx = r[0] * me[0] + r[3] * me[1] + r[6] * me[2] + e.mag_b[0] + 0.001
        my = r[1] * me[0] + r[4] * me[1] + r[7] * me[2] + e.mag_b[1]
        mz = r[2] * me[0] + r[5] * me[1] + r[8] * me[2] + e.mag_b[2]
        acc += fuse_mag3_nb(e, mx, my, mz, 0.0025, 300.0) + e.P[0, 0]
    return acc


def _timed_us(fn, *args, calls: int) -> float:
    fn(*args, 10)                                          # compile or load, warm the caches
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        fn(*args, calls)
        best = min(best, time.perf_counter() - t0)
    return best / calls * 1e6


def hover_inputs(vehicle: str, seconds: float = 5.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A vehicle hovering at 5 m on its filter: the filter's workspace and gains at the
    start of ``seconds`` more of the hover, and every tick's sensor row (the IMU sample,
    and the baro, compass and GPS samples on the ticks they arrive) over them."""
    sim = Simulation(SimConfig(vehicle=vehicle, seed=1))
    assert sim.wait_ready(60.0)
    ap = sim.autopilot
    assert ap.set_mode(Mode.GUIDED).ok and ap.arm().ok and ap.takeoff(5.0).ok
    sim.run_for(10.0)
    w0, rows, tick = ap.ekf.copy(), [], ap.tick

    def recording_tick():
        rows.append(ap.ms.copy())
        return tick()

    ap.tick, sim._fused = recording_tick, False           # the step-by-step path: same ticks
    sim.run_for(seconds)
    return w0, ap.g.copy(), np.array(rows)


@njit(cache=True)
def _replay(w, g, rows, n: int) -> float:
    acc = 0.0
    for i in range(min(n, rows.shape[0])):
        ekf_update_nb(w, g, rows[i])
        acc += w[0].P[0, 0]
    return acc


def run(vehicle: str = "quad-x", calls: int = 20000) -> dict:
    base = physics_baseline(vehicle)
    w0, g, rows = hover_inputs(vehicle)
    w = w0.copy()
    _replay(w, g, rows[:1], 1)                            # compile or load
    best = float("inf")
    for _ in range(3):
        w = w0.copy()
        t0 = time.perf_counter()
        _replay(w, g, rows, len(rows))
        best = min(best, time.perf_counter() - t0)
    return {"vehicle": vehicle, "baseline_step_us": base["step_us"],
            "filter_per_tick_us": best / len(rows) * 1e6,
            "predict_us": _timed_us(_predict_loop, w0.copy(), g, calls=calls),
            "gps_fusion_us": _timed_us(_gps_loop, w0.copy(), calls=calls),
            "height_fusion_us": _timed_us(_height_loop, w0.copy(), calls=calls),
            "mag_fusion_us": _timed_us(_mag_loop, w0.copy(), calls=calls)}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tools.bench.ekf", description=__doc__.split("\n\n")[0])
    p.add_argument("--vehicle", default="quad-x")
    p.add_argument("--calls", type=int, default=20000, help="calls per piece (default 20000)")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    r = run(args.vehicle, args.calls)
    if args.json:
        print(json.dumps(r, indent=2))
        return 0
    b = r["baseline_step_us"]
    print(f"navigation filter on {r['vehicle']} (baseline: plain-Python physics step {b:.2f} us)")
    for key, name in (("predict_us", "covariance prediction (per 12.5 ms step)"),
                      ("gps_fusion_us", "GPS fusion (vel NED + pos NE)"),
                      ("height_fusion_us", "baro height fusion"), ("mag_fusion_us", "3-axis compass fusion")):
        print(f"  {name:<42} {r[key]:7.2f} us  = {r[key] / b:5.2f} x baseline")
    print(f"  {'the filter per 400 Hz tick, all included':<42} {r['filter_per_tick_us']:7.2f} us  = "
          f"{r['filter_per_tick_us'] / b:5.2f} x baseline")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
