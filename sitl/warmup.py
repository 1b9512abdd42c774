"""Compiling the loop's kernels on a first run two at a time, on two cores.

On a fresh install the first ticks compile the numba kernels: the autopilot's fast loop
(estimator, controllers, mixer: ~14 s on the 2-core development machine), the physics
step (~7 s) and the fused tick over both (~1.5 s), one after the other in one process.
:func:`compile_kernels` forks a worker for each of the first two, which compile them
into numba's on-disk cache side by side, then the ticks of this process load them from
there (and compile only the fused tick).  With the kernels already on disk, or in this
process, it does nothing.  The workers compile on scratch copies of the simulation (a
fork): nothing they run reaches this process but the cache files, which numba writes
atomically.  Two workers only help with a core to spare: on a machine already busy
(less than ~a core idle over a short sample) the same compiling in parallel costs
~20 % more CPU time and ends later (measured at load 5 on 2 cores: 23 s against 20 s
serially), so then the ticks compile as before; with a free core the wait is that of the
longest worker (the fast loop, ~13 s of compiling measured alone) instead of the sum
(~21 s).
"""
from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import time

from autopilot.copter.fastloop import fast_loop_nb
from sitl.fastpath import tick_nb
from skyloop import signals
from skyloop.kernel_cache import on_disk
from vehicles.multirotor import multirotor_step_nb

log = logging.getLogger(__name__)
FIRST_RUN_S = 60              # a cold start's compiling on the 2-core development machine (README)
SAMPLE_S = 0.2                # how long the machine's idle time is sampled before deciding
SPARE_CORES = 0.9             # free cores (idle + niced time) needed to compile in parallel
KERNELS = (fast_loop_nb, multirotor_step_nb, tick_nb)


def kernels_cold() -> bool:
    """Whether the loop's kernels still have to be compiled (not in numba's disk cache)."""
    return not all(on_disk(k) for k in KERNELS)


def _autopilot(sim) -> None:
    sim.autopilot.tick()


def _physics(sim) -> None:
    """A tick's physics, IMU and slower sensors -- with the autopilot's tick left out
    (the other worker compiles that)."""
    held = sim.aircraft.u.copy()
    sim.autopilot.tick = lambda: held
    sim._observers = []                      # a recorder's sampler must not run in the copy
    sim.tick()


def _worker(job, sim) -> None:
    for sig in signals.ENDING:               # Ctrl-C ends a worker quietly, as it ends the parent
        signal.signal(sig, signal.SIG_DFL)
    try:
        job(sim)
    except Exception:                        # noqa: BLE001 -- only the compiling matters here
        log.debug("kernel warm-up %s: the scratch run failed after compiling", job.__name__, exc_info=True)


def compile_kernels(sim, parallel: bool | None = None) -> list[int]:
    """Before the first tick of ``sim`` (a :class:`sitl.simulation.Simulation`): on a
    first run, compile the autopilot's and the physics' kernels in two forked workers at
    once and wait for them (see the module docstring); otherwise return at once.
    ``parallel``: None decides by the load average, True/False forces it.  Returns the
    workers' exit codes (empty if none ran)."""
    jobs = [job for job, kernel in ((_autopilot, fast_loop_nb), (_physics, multirotor_step_nb))
            if not kernel.signatures and not on_disk(kernel)]
    if len(jobs) < 2 or not _fork_available():
        return []
    if not (_core_to_spare() if parallel is None else parallel):       # (samples the CPU: cold runs only)
        return []
    ctx = multiprocessing.get_context("fork")
    with signals.deferred():                 # no worker left half-started by a Ctrl-C
        procs = [ctx.Process(target=_worker, args=(job, sim), name=f"skyloop-compile{job.__name__}",
                             daemon=True) for job in jobs]
        for p in procs:
            p.start()
    try:
        for p in procs:
            p.join()
    finally:
        for p in procs:
            if p.is_alive():
                p.kill()
                p.join()
    log.debug("kernel workers done: exit codes %s", [p.exitcode for p in procs])
    return [p.exitcode for p in procs]


def _core_to_spare() -> bool:
    """Whether about a core is free: measured over SAMPLE_S from /proc/stat (idle and
    niced time both count -- a niced batch job yields to us), else from the load average."""
    try:
        first = _cpu_times()
        time.sleep(SAMPLE_S)
        second = _cpu_times()
        total = sum(second) - sum(first)
        free = (second[3] + second[4] + second[1]) - (first[3] + first[4] + first[1])   # idle, iowait, nice
        return total > 0 and free / total * (os.cpu_count() or 1) >= SPARE_CORES
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.getloadavg()[0] <= (os.cpu_count() or 1) - SPARE_CORES
    except (AttributeError, OSError):
        return True


def _cpu_times() -> list[int]:
    """The machine's CPU time counters (user, nice, system, idle, iowait, ...)."""
    with open("/proc/stat") as fh:
        return [int(v) for v in fh.readline().split()[1:]]


def _fork_available() -> bool:
    return hasattr(os, "fork") and "fork" in multiprocessing.get_all_start_methods()
