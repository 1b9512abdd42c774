"""Flying helpers for closed-loop autopilot tests (simulation time, lockstep)."""
from __future__ import annotations

import math

import numpy as np

from autopilot import Mode
from sitl.simulation import Simulation


def airborne(vehicle: str = "quad-x", alt_m: float = 10.0, settle_s: float = 8.0, **kw) -> Simulation:
    """A simulation hovering at ``alt_m`` in GUIDED after a takeoff."""
    sim = Simulation(vehicle=vehicle, **kw)
    assert sim.wait_ready(60.0), "autopilot never got a position estimate"
    ap = sim.autopilot
    assert ap.set_mode(Mode.GUIDED).ok
    result = ap.arm()
    assert result.ok, result.reason
    assert ap.takeoff(alt_m).ok
    assert sim.run_until(lambda s: s.autopilot.mode_obj.takeoff_complete, 30.0)
    sim.run_for(settle_s)
    return sim


def record(sim: Simulation, seconds: float, every: int = 1):
    """(times, true positions NED, true euler) sampled each autopilot tick."""
    n = int(round(seconds / (sim.ap_period_us * 1e-6)))
    t, pos, eul = [], [], []
    for k in range(n):
        sim.tick()
        if k % every == 0:
            t.append(sim.time_s)
            pos.append(sim.aircraft.position_ned)
            eul.append(sim.aircraft.euler)
    return np.array(t), np.array(pos), np.array(eul)


def step_metrics(t: np.ndarray, y: np.ndarray, t0: float, y0: float, y1: float,
                 band: float = 0.05) -> dict[str, float]:
    """Overshoot (fraction of the step), settling time into +-band of the step, and the
    final error, for a step from y0 to y1 commanded at t0."""
    step = y1 - y0
    after = t >= t0
    tt, yy = t[after] - t0, (y[after] - y0) / step
    overshoot = max(0.0, float(np.max(yy)) - 1.0)
    outside = np.nonzero(np.abs(yy - 1.0) > band)[0]
    settle = float(tt[outside[-1] + 1]) if len(outside) and outside[-1] + 1 < len(tt) else \
        (0.0 if not len(outside) else math.inf)
    return {"overshoot": overshoot, "settling_s": settle, "final_error": float(abs(y[-1] - y1))}
