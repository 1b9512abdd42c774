"""The local scheduler: flights in worker processes of the standard library's
:mod:`multiprocessing`, nothing to install.

A pool of its own rather than :class:`concurrent.futures.ProcessPoolExecutor`, because a
campaign must survive its flights: the executor breaks as a whole when one worker dies
and cannot stop a flight that hangs, whereas here each worker reports the flight it
starts, so a worker that dies (a segfault, an OOM kill) or a flight past its wall-clock
limit costs exactly that flight -- an error row -- and a fresh worker takes the rest of
the batch.  Workers are forked after the driver has loaded the kernels (Linux), so they
start with them loaded; they ignore SIGINT, so Ctrl-C reaches the driver alone, which
stops them and keeps every finished flight.
"""
from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import sys
import time
from collections import deque
from dataclasses import dataclass, field
from multiprocessing.connection import wait

from sitl.campaign.flights import FlightOptions, error_row, run_flight
from sitl.campaign.tasks import Task

log = logging.getLogger(__name__)
POLL_S = 0.5
PR_SET_PDEATHSIG = 1                 # linux/prctl.h
HARD_TIMEOUT_FACTOR, HARD_TIMEOUT_GRACE_S = 1.5, 10.0   # beyond the in-flight limit: kill


def _context():
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("fork" if sys.platform == "linux" and "fork" in methods else "spawn")


def _die_with_parent(parent_pid: int) -> None:
    """Linux: the kernel kills this worker when the driver dies (even by SIGKILL), so no
    orphan flies on holding the driver's pipes (forked workers share the pipe ends)."""
    if sys.platform != "linux":
        return
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError) as exc:
        log.debug("no parent-death signal: %s", exc)
    if os.getppid() != parent_pid:              # the driver died before prctl
        os._exit(0)


def _worker_main(conn, options: FlightOptions, parent_pid: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)       # not the driver's clean-stop handler
    _die_with_parent(parent_pid)
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        task_id, flights = msg
        for flight in flights:
            conn.send(("start", flight.flight_id))
            conn.send(("row", run_flight(flight, options)))
        conn.send(("done", task_id))


@dataclass
class _Worker:
    proc: object
    conn: object
    task: Task | None = None
    rows: list = field(default_factory=list)
    current: str | None = None
    started: float = 0.0


class LocalScheduler:
    """``workers`` processes on this machine."""

    name = "local"

    def __init__(self, workers: int) -> None:
        self.workers = max(1, int(workers))
        self.ctx = _context()

    def _start(self, options: FlightOptions) -> _Worker:
        parent, child = self.ctx.Pipe()
        proc = self.ctx.Process(target=_worker_main, args=(child, options, os.getpid()), name="skyloop-campaign")
        proc.start()
        child.close()
        return _Worker(proc, parent)

    def run(self, tasks: list[Task], options: FlightOptions, sink) -> None:
        """Fly every task; ``sink.row(row)`` per flight, ``sink.task_done(task, rows)`` per
        task (also for the finished part of a task cut short)."""
        pending = deque(tasks)
        pool = [self._start(options) for _ in range(min(self.workers, len(tasks)))]
        hard_limit = options.wall_timeout_s * HARD_TIMEOUT_FACTOR + HARD_TIMEOUT_GRACE_S
        try:
            while pending or any(w.task for w in pool):
                for w in pool:
                    if w.task is None and pending:
                        w.task, w.rows = pending.popleft(), []
                        w.conn.send((w.task.task_id, w.task.flights))
                busy = [w for w in pool if w.task is not None]
                ready = wait([w.conn for w in busy] + [w.proc.sentinel for w in busy], timeout=POLL_S)
                for i, w in enumerate(pool):
                    if w.task is None:
                        continue
                    if w.conn in ready or w.proc.sentinel in ready:
                        if not self._drain(w, sink):
                            pool[i] = self._replace(w, options, sink, pending, "crash",
                                                    f"worker process died (exit code {w.proc.exitcode})")
                    elif w.current is not None and time.monotonic() - w.started > hard_limit:
                        pool[i] = self._replace(w, options, sink, pending, "timeout",
                                                f"no answer {hard_limit:g} s into the flight: worker killed")
        except KeyboardInterrupt:
            for w in pool:
                if w.task is not None:
                    self._drain(w, sink)
                if w.task is not None and w.rows:
                    sink.task_done(w.task, w.rows)
            raise
        finally:
            for w in pool:            # one still flying (a stop) is killed: its flight is not kept anyway
                self._stop(w, kill=w.current is not None)

    def _drain(self, w: _Worker, sink) -> bool:
        """Read what ``w`` sent; False if it died."""
        try:
            while w.conn.poll():
                kind, value = w.conn.recv()
                if kind == "start":
                    w.current, w.started = value, time.monotonic()
                elif kind == "row":
                    w.rows.append(value)
                    w.current = None
                    sink.row(value)
                elif kind == "done":
                    sink.task_done(w.task, w.rows)
                    w.task, w.rows = None, []
                    return True
        except (EOFError, OSError):
            return False
        return w.proc.is_alive()

    def _replace(self, w: _Worker, options, sink, pending: deque, status: str, reason: str) -> _Worker:
        """``w`` died or hangs: its flight becomes an error row, the rest of its batch goes
        back to the queue, a new worker takes its place."""
        self._stop(w, kill=True)
        task = w.task
        done = {r["flight_id"] for r in w.rows}
        current = next((f for f in task.flights if f.flight_id == w.current), None)
        if current is None:          # died between flights: the next one was never started
            current = next((f for f in task.flights if f.flight_id not in done), None)
        rows = list(w.rows)
        if current is not None:
            log.warning("flight %s: %s", current.flight_id, reason)
            row = error_row(current, options, status, reason, time.monotonic() - w.started if w.current else 0.0)
            rows.append(row)
            sink.row(row)
            done.add(current.flight_id)
        sink.task_done(task, rows)
        rest = [f for f in task.flights if f.flight_id not in done]
        if rest:
            pending.appendleft(Task(f"{task.task_id}r", rest))
        return self._start(options)

    @staticmethod
    def _stop(w: _Worker, kill: bool = False) -> None:
        if w.proc.is_alive() and not kill:
            try:
                w.conn.send(None)
            except (BrokenPipeError, OSError):
                pass
            w.proc.join(1.0)
        if w.proc.is_alive():
            w.proc.kill()
        w.proc.join(1.0)
        w.conn.close()
