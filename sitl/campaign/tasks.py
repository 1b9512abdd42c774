"""Flights grouped into tasks, the unit a scheduler hands to a worker: a worker pays its
start-up and kernel loading once, then flies a batch.

Batches are large enough that dispatch and a Parquet part per task cost nothing beside
the flights, and shrink towards the end (guided self-scheduling): each task takes
1 / (:data:`TASKS_PER_WORKER` x workers) of the flights not yet handed out, at most
:data:`MAX_BATCH`, so the last tasks are single flights and no worker idles at the end
while another still flies a long batch (flights differ: a tour takes ~3x a square).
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
    """Consecutive flights in tasks that shrink towards the end (module docstring)."""
    tasks: list[Task] = []
    i, share = 0, max(1, workers) * TASKS_PER_WORKER
    while i < len(flights):
        size = max(1, min(MAX_BATCH, math.ceil((len(flights) - i) / share)))
        tasks.append(Task(f"{prefix}-{len(tasks):05d}", flights[i:i + size]))
        i += size
    return tasks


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
