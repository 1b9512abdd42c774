"""The time series of one campaign flight for the report: its rerun command flown again
(the same seed: the same flight) with the truth sampled at 10 Hz."""
from __future__ import annotations

import argparse
import math
import os
import shlex

import numpy as np

SAMPLE_PERIOD_US = 100_000


def fly_command(command: str, cwd: str) -> dict:
    """Fly ``skyloop fly ...`` (``command``, relative paths from ``cwd``) and return arrays
    ``t_s``, ``north_m``, ``east_m``, ``alt_m`` (above home), ``tilt_deg``, ``speed_m_s``
    and the fly report as a dict."""
    from sitl.fly import add_arguments, fly, setup_from_args
    words = shlex.split(command)
    if words[:2] != ["skyloop", "fly"]:
        raise ValueError(f"not a skyloop fly command: {command!r}")
    parser = argparse.ArgumentParser(prog="skyloop fly")
    add_arguments(parser)
    args = parser.parse_args(words[2:])
    args.mission = os.path.join(cwd, args.mission)
    setup = setup_from_args(args)
    samples: list[tuple] = []

    def sample(sim) -> None:
        p = sim.aircraft.position_ned
        v = sim.aircraft.velocity_ned
        samples.append((sim.time_s, p[0], p[1], -p[2], sim.tilt_deg(), math.hypot(v[0], v[1])))

    report = fly(setup.plan.mission, setup.config, setup.timeout_s, setup.fail_motor, fence=setup.plan.fence,
                 inject=setup.inject, sim_hook=lambda sim: sim.observe(sample, SAMPLE_PERIOD_US))
    a = np.array(samples) if samples else np.zeros((0, 6))
    names = ("t_s", "north_m", "east_m", "alt_m", "tilt_deg", "speed_m_s")
    out = {name: a[:, i] for i, name in enumerate(names)}
    out["report"] = report.to_dict()
    return out
