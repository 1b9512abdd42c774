"""Flights grouped into tasks, the unit a scheduler hands to a worker: a worker pays its
start-up and kernel loading once, then flies a batch.

Batches are small enough that every worker gets several (the last ones even out the
load, and an interrupted task loses little) and large enough that dispatch costs nothing
beside the flights: :data:`TASKS_PER_WORKER` tasks per worker, at most
:data:`MAX_BATCH` flights each.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from sitl.campaign.flights import Flight, FlightOptions, run_flight

TASKS_PER_WORKER = 4
MAX_BATCH = 16


@dataclass
class Task:
    """``flights`` for one worker; ``task_id`` names its Parquet part."""

    task_id: str
    flights: list[Flight]


def batches(flights: list[Flight], workers: int, prefix: str) -> list[Task]:
    """Consecutive flights in tasks of about equal size."""
    if not flights:
        return []
    size = max(1, min(MAX_BATCH, math.ceil(len(flights) / (max(1, workers) * TASKS_PER_WORKER))))
    return [Task(f"{prefix}-{i // size:05d}", flights[i:i + size]) for i in range(0, len(flights), size)]


def run_batch(flights: list[Flight], options: FlightOptions) -> list[dict]:
    """Fly ``flights`` one after the other in this process (a Dask task; the local
    workers run the same loop with a report per flight)."""
    return [run_flight(f, options) for f in flights]


def warm_kernels(flight: Flight) -> None:
    """Load (or compile, on a fresh install) every kernel a flight uses, in this process,
    before workers start: they then load a complete cache instead of many processes
    compiling and writing it at once (numba issues 4807, 10128)."""
    from sitl.fly import fly
    from sitl.missionfile import load_plan
    from sitl.simulation import SimConfig
    plan = load_plan(flight.mission_path)
    fly(plan.mission, SimConfig(vehicle=flight.vehicle), timeout_s=5.0)
