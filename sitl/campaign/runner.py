"""The campaign driver: spec -> flights -> tasks on a scheduler -> Parquet parts, with
resume, progress and a clean stop on Ctrl-C.  :func:`run` is the Python API
(``sitl.campaign.run(spec)``), :func:`execute` what the command line uses.
"""
from __future__ import annotations

import contextlib
import datetime
import logging
import os
import signal
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from sitl.campaign.flights import FlightOptions
from sitl.campaign.grid import fingerprint, flights as expand
from sitl.campaign.results import done_ids, prepare, read_flights, write_part
from sitl.campaign.spec import CampaignSpec, load_spec
from sitl.campaign.tasks import batches, warm_kernels
from skyloop.errors import CampaignError

log = logging.getLogger(__name__)
KEEP_LOGS = ("failed", "all", "none")
SCHEDULERS = ("local", "dask")


@dataclass
class Outcome:
    """What a campaign run left: ``table`` every flight row (pyarrow Table) in ``out``."""

    spec: CampaignSpec
    out: Path
    table: object
    flown: int                # flights flown by this run (not the resumed ones)
    wall_s: float
    interrupted: bool
    workers: int
    flight_wall_s: float = 0.0    # the flights' own wall time (sum over this run's flights)
    stop_signal: int | None = None    # the signal that stopped it (SIGINT, SIGTERM), if one did
    flight_cpu_s: float = 0.0     # the flights' own CPU time (sum)

    @property
    def overhead(self) -> float | None:
        """Worker time beyond the flights' own (start-up, dispatch, writing, warm-up, logs
        of failed flights), as a fraction of the flights' own."""
        if not self.flight_wall_s:
            return None
        return (self.workers * self.wall_s - self.flight_wall_s) / self.flight_wall_s

    @property
    def core_share(self) -> float | None:
        """How much of a core a flight had while it flew (its CPU time over its wall
        time, all flights): ~1 on a machine with a core per worker, less where other
        work (or more workers than cores) shares them -- what a flights/min figure
        measured on a busy machine has to be read with."""
        return self.flight_cpu_s / self.flight_wall_s if self.flight_wall_s else None


def default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def default_out(spec: CampaignSpec) -> Path:
    return Path(f"campaign-{spec.name}")


def manifest(spec: CampaignSpec, flight_list) -> dict:
    return {"name": spec.name, "spec": str(spec.path.resolve()), "fingerprint": fingerprint(flight_list),
            "flights": len(flight_list), "seed": spec.seed, "min_pass_rate": spec.min_pass_rate,
            "criteria": {c.name: c.text for c in spec.criteria}, "cwd": os.getcwd()}


class _Sink:
    """Where the scheduler's results go: Parquet parts, counters, the progress bar."""

    def __init__(self, out: Path, bar) -> None:
        self.out, self.bar = out, bar
        self.flown = self.failed = 0
        self.flight_wall_s = self.flight_cpu_s = 0.0

    def row(self, row: dict) -> None:
        self.flown += 1
        self.failed += not row["passed"]
        self.flight_wall_s += row["wall_s"] or 0.0
        self.flight_cpu_s += row.get("cpu_s") or 0.0
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix(failed=self.failed, refresh=False)

    def task_done(self, task, rows: list[dict]) -> None:
        if rows:
            write_part(self.out, task.task_id, rows)

    def rows_arrived(self, rows: list[dict]) -> None:
        """For schedulers that report per task only."""
        for r in rows:
            self.row(r)


def make_scheduler(name: str, workers: int, address: str | None):
    if address and name == "local":
        name = "dask"                            # --address names a Dask scheduler
    if name == "local":
        from sitl.campaign.local import LocalScheduler
        return LocalScheduler(workers)
    if name == "dask":
        from sitl.campaign.dask_scheduler import DaskScheduler
        return DaskScheduler(workers, address)
    raise CampaignError(f"scheduler {name!r}: expected one of {SCHEDULERS}")


def execute(spec: CampaignSpec | str | Path, out: str | Path | None = None, workers: int | None = None,
            scheduler: str = "local", address: str | None = None, resume: bool = False,
            keep_logs: str = "failed", progress: bool = False) -> Outcome:
    """Run (or finish, ``resume``) the campaign; KeyboardInterrupt stops it cleanly
    (``Outcome.interrupted``): every finished flight is on disk."""
    spec = spec if isinstance(spec, CampaignSpec) else load_spec(spec)
    if keep_logs not in KEEP_LOGS:
        raise CampaignError(f"--keep-logs {keep_logs!r}: expected one of {KEEP_LOGS}")
    workers = workers or default_workers()
    if workers < 1:
        raise CampaignError(f"--workers {workers}: expected at least 1")
    out = Path(out) if out is not None else default_out(spec)
    flight_list = expand(spec)
    sched = make_scheduler(scheduler, workers, address)
    prepare(out, manifest(spec, flight_list), spec.text, resume)
    done = done_ids(out)
    todo = [f for f in flight_list if f.flight_id not in done]
    options = FlightOptions(criteria=tuple(spec.criteria), wall_timeout_s=spec.wall_timeout_s,
                            keep_logs=keep_logs, logs_dir=str((out / "logs").resolve()))
    t0 = time.perf_counter()
    interrupted = False
    bar = None
    sink = _Sink(out, None)
    n_tasks = 0
    stop: list[int] = []
    if todo:
        warm_kernels(todo[0])
        stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y%m%dT%H%M%S%f")
        tasks = batches(todo, workers, stamp)
        n_tasks = len(tasks)
        if progress:
            bar = _progress_bar(len(flight_list), len(done))
        sink = _Sink(out, bar)
        try:
            with _signals_as_interrupt(stop):
                sched.run(tasks, options, sink)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            if bar is not None:
                bar.close()
    return Outcome(spec, out, read_flights(out), sink.flown, time.perf_counter() - t0, interrupted,
                   min(getattr(sched, "workers", workers), max(1, n_tasks)), sink.flight_wall_s,
                   stop[0] if stop else (signal.SIGINT if interrupted else None), sink.flight_cpu_s)


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def _signals_as_interrupt(stop: list[int]):
    """Ctrl-C and SIGTERM (kill, a batch system's time limit) stop the campaign the same
    way: one KeyboardInterrupt, the finished flights of the running tasks written, the
    signal appended to ``stop``.  A repeat while it stops is ignored, and the handlers of
    the command line (:mod:`skyloop.signals`, which would deliver an interrupt again until
    the command acknowledges it) see none of these: the summary and report that follow
    are written in full."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):
        if stop:
            return
        stop.append(signum)
        raise KeyboardInterrupt
    previous = {sig: signal.signal(sig, interrupt) for sig in STOP_SIGNALS}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _progress_bar(total: int, initial: int):
    from tqdm import tqdm

    class Bar(tqdm):
        monitor_interval = 0          # no monitor thread: replacement workers fork cleanly
    return Bar(total=total, initial=initial, unit="flight", desc="campaign", dynamic_ncols=True)


def run(spec: CampaignSpec | str | Path, out: str | Path | None = None, **kw):
    """Run a campaign and return its flights as a pyarrow Table (``.to_pandas()`` for a
    DataFrame); keyword arguments as :func:`execute`."""
    outcome = execute(spec, out, **kw)
    if outcome.interrupted:
        raise KeyboardInterrupt
    return outcome.table
