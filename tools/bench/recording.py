"""What recording costs the lockstep loop: ``python -m tools.bench.recording [--runs N]``.

Flies the square mission with :func:`sitl.fly.fly` without a recorder, with the default
recorder (writer process) and with everything in the loop's process, interleaved, and
prints the best wall time of each and the speed ratios.  Best-of-N because the figure
wanted is the loop's own cost, not the machine's other load.
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from sitl.fly import fly
from sitl.missionfile import load_mission
from sitl.recording import Recorder
from sitl.simulation import SimConfig

MISSION = Path(__file__).resolve().parents[2] / "missions" / "square.waypoints"


def measure(runs: int = 5, seed: int = 1) -> dict:
    items = load_mission(MISSION)
    walls: dict[str, list[float]] = {"off": [], "writer process": [], "in process": []}
    sim_s = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.mcap"
        for background in (True, False):          # warm the kernels and the page cache
            with Recorder.to_file(path, telemetry=True, background=background) as rec:
                fly(items, SimConfig(seed=seed), timeout_s=5.0, recorder=rec)
        for _ in range(runs):
            t = time.perf_counter()
            sim_s = fly(items, SimConfig(seed=seed)).sim_time_s
            walls["off"].append(time.perf_counter() - t)
            for label, background in (("writer process", True), ("in process", False)):
                with Recorder.to_file(path, telemetry=True, background=background) as rec:
                    t = time.perf_counter()
                    fly(items, SimConfig(seed=seed), recorder=rec)
                    walls[label].append(time.perf_counter() - t)
        size = path.stat().st_size
    best = {k: min(v) for k, v in walls.items()}
    return {"sim_s": sim_s, "best_wall_s": best, "rtf": {k: sim_s / v for k, v in best.items()},
            "speed_ratio": {k: best["off"] / best[k] for k in ("writer process", "in process")},
            "bytes_per_sim_s": size / sim_s}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=5)
    r = measure(p.parse_args(argv).runs)
    for k, v in r["best_wall_s"].items():
        print(f"{k:15s} best {v:.3f} s wall for {r['sim_s']:.1f} s simulated: {r['rtf'][k]:6.1f}x real time")
    for k, v in r["speed_ratio"].items():
        print(f"lockstep speed with recording ({k}) / without: {v:.3f}")
    print(f"recording size: {r['bytes_per_sim_s'] / 1000:.0f} kB per simulated second")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
