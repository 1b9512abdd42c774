"""One campaign flight: its conditions (a :class:`Flight`, plain picklable data), the
``skyloop fly`` command that reproduces it, and :func:`run_flight`, which flies it through
:func:`sitl.fly.fly` -- the code path of ``skyloop fly`` -- and returns its result row.

The row's columns are :data:`COLUMNS` (name -> Arrow type name): the flight's conditions,
every metric of the fly report, the exit, an events summary, the wall time and the rerun
command.  A flight that raises or runs past its wall-clock limit gives a row too, with
``status`` "error" / "timeout" and the reason in ``error``: the campaign goes on.
"""
from __future__ import annotations

import json
import logging
import os
import shlex
import socket
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

log = logging.getLogger(__name__)

CONDITION_COLUMNS = {
    "flight_id": "string", "flight_index": "int64", "cell": "string", "vehicle": "string", "mission": "string",
    "seed_index": "int64", "seed": "int64", "wind_speed_m_s": "float64", "wind_dir_deg": "float64",
    "turbulence": "string", "turbulence_w20_m_s": "float64", "gust_m_s": "float64",
    "gust_dir_deg": "float64", "gust_start_s": "float64", "gust_duration_s": "float64",
    "failure": "string", "params": "string",
}
METRIC_COLUMNS = {
    "status": "string", "error": "string", "exit": "string", "ok": "bool", "passed": "bool",
    "failed_criteria": "string", "landing_error_m": "float64", "landing_n_m": "float64",
    "landing_e_m": "float64", "max_tilt_deg": "float64", "flight_time_s": "float64",
    "sim_time_s": "float64", "disarmed": "bool", "mission_complete": "bool", "items_total": "int64",
    "items_reached": "int64", "energy_wh": "float64", "battery_used_mah": "float64",
    "est_attitude_rms_deg": "float64", "est_attitude_max_deg": "float64",
    "est_horizontal_rms_m": "float64", "est_horizontal_max_m": "float64",
    "est_vertical_max_m": "float64", "est_velocity_max_m_s": "float64",
    "events": "int64", "failsafes": "string", "notes": "string",
}
RUN_COLUMNS = {"wall_s": "float64", "cpu_s": "float64", "worker": "string", "log": "string", "command": "string"}
COLUMNS = {**CONDITION_COLUMNS, **METRIC_COLUMNS, **RUN_COLUMNS}
ESTIMATOR_KEYS = ("attitude_rms_deg", "attitude_max_deg", "horizontal_rms_m", "horizontal_max_m",
                  "vertical_max_m", "velocity_max_m_s")


class FlightTimeout(Exception):
    """A flight ran longer than its wall-clock limit (raised inside the flight loop)."""


@dataclass(frozen=True)
class Flight:
    """Everything that defines one flight; ``mission`` is the path as the spec wrote it,
    ``mission_path`` the file itself (absolute)."""

    flight_id: str
    flight_index: int                      # position in the campaign's flight list
    cell: str
    vehicle: str
    mission: str
    mission_path: str
    seed_index: int
    seed: int
    wind_speed_m_s: float = 0.0
    wind_dir_deg: float = 0.0
    turbulence: str = "none"
    turbulence_w20_m_s: float = 0.0
    gust: tuple[float, float, float, float] | None = None     # speed, from deg, start s, duration s
    failure: str = "none"
    fail_motor: tuple[int, float] | None = None
    set_at: tuple[tuple[float, str, float], ...] = ()
    gcs_loss_s: float | None = None
    params: tuple[tuple[str, float], ...] = ()
    timeout_s: float = 900.0

    def command(self, cwd: str | None = None) -> str:
        """The ``skyloop fly`` command line that flies this flight again, exactly."""
        path = self.mission_path
        rel = os.path.relpath(path, cwd or os.getcwd())
        words = ["skyloop", "fly", "--vehicle", self.vehicle, "--mission", rel if not rel.startswith("..") else path,
                 "--seed", str(self.seed)]
        if self.wind_speed_m_s:
            words += ["--wind", f"{self.wind_speed_m_s!r},{self.wind_dir_deg!r}"]
        if self.turbulence_w20_m_s:
            words += ["--turbulence", self.turbulence]
        if self.gust is not None:
            words += ["--gust", ",".join(repr(float(v)) for v in self.gust)]
        if self.fail_motor is not None:
            words += ["--fail-motor", f"{self.fail_motor[0]}@{self.fail_motor[1]!r}"]
        for name, value in self.params:
            words += ["--param", f"{name}={value!r}"]
        for t, name, value in self.set_at:
            words += ["--set-at", f"{t!r}:{name}={value!r}"]
        if self.gcs_loss_s is not None:
            words += ["--gcs-loss", repr(self.gcs_loss_s)]
        words += ["--timeout", repr(self.timeout_s)]
        return " ".join(shlex.quote(w) for w in words)

    def condition_row(self) -> dict:
        g = self.gust or (0.0, 0.0, None, None)
        return {"flight_id": self.flight_id, "flight_index": self.flight_index, "cell": self.cell, "vehicle": self.vehicle, "mission": self.mission,
                "seed_index": self.seed_index, "seed": self.seed, "wind_speed_m_s": self.wind_speed_m_s,
                "wind_dir_deg": self.wind_dir_deg, "turbulence": self.turbulence,
                "turbulence_w20_m_s": self.turbulence_w20_m_s, "gust_m_s": g[0], "gust_dir_deg": g[1],
                "gust_start_s": g[2], "gust_duration_s": g[3], "failure": self.failure,
                "params": json.dumps(dict(self.params), sort_keys=True)}


@dataclass
class FlightOptions:
    """How flights run, the same for every flight of a campaign."""

    criteria: tuple = ()                  # compiled Criterion objects
    wall_timeout_s: float = 600.0
    keep_logs: str = "failed"             # failed | all | none
    logs_dir: str | None = None
    cwd: str = field(default_factory=os.getcwd)


def _blank_row(flight: Flight, options: FlightOptions) -> dict:
    row = flight.condition_row()
    row.update({k: None for k in METRIC_COLUMNS})
    row.update(command=flight.command(options.cwd), worker=f"{socket.gethostname()}:{os.getpid()}", log=None)
    return row


def error_row(flight: Flight, options: FlightOptions, status: str, reason: str, wall_s: float = 0.0) -> dict:
    """The row of a flight that gave no report (its worker died, it hung)."""
    row = _blank_row(flight, options)
    row.update(status=status, error=reason, wall_s=wall_s)
    judge(row, options.criteria)
    return row


def run_flight(flight: Flight, options: FlightOptions) -> dict:
    """Fly one flight; its result row (never raises for a flight that fails or breaks)."""
    row = _blank_row(flight, options)
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        report = _fly(flight, options.wall_timeout_s, recorder_path=_log_path(flight, options, "all"))
        row.update(report_columns(report), status="flown")
    except FlightTimeout:
        row.update(status="timeout", error=f"wall-clock limit {options.wall_timeout_s:g} s exceeded")
    except Exception as exc:                  # a broken flight is a result, not the campaign's end
        log.warning("flight %s failed: %s", flight.flight_id, exc)
        row.update(status="error", error="".join(traceback.format_exception_only(type(exc), exc)).strip())
    row["wall_s"], row["cpu_s"] = time.perf_counter() - t0, time.process_time() - c0
    judge(row, options.criteria)
    if options.keep_logs == "all" and row["status"] == "flown":
        row["log"] = _log_path(flight, options, "all")
    elif options.keep_logs == "failed" and not row["passed"] and row["status"] == "flown":
        row["log"] = _record_again(flight, options)
    return row


def judge(row: dict, criteria) -> None:
    """``passed`` and ``failed_criteria`` of a row (an error row passes nothing)."""
    if row["status"] != "flown":
        row["passed"], row["failed_criteria"] = False, row["status"]
        return
    failed = [c.name for c in criteria if not c.holds(row)]
    row["passed"], row["failed_criteria"] = not failed, ",".join(failed)


def report_columns(report) -> dict:
    """The metric columns of a :class:`sitl.fly.FlightReport`."""
    d = report.to_dict()
    est = d.get("estimator") or {}
    offset = d.get("landing_offset_m") or (None, None)
    failsafes = [e.split(": ", 1)[-1] for e in report.events if " failsafe: " in e]
    out = {"exit": d["exit"], "ok": d["ok"], "landing_error_m": d["landing_error_m"],
           "landing_n_m": offset[0], "landing_e_m": offset[1], "max_tilt_deg": d["max_tilt_deg"],
           "flight_time_s": d["flight_time_s"], "sim_time_s": d["sim_time_s"], "disarmed": d["disarmed"],
           "mission_complete": d["mission_complete"], "items_total": len(report.items),
           "items_reached": sum(1 for i in report.items if i.reached), "energy_wh": d["energy_wh"],
           "battery_used_mah": d["battery_used_mah"], "events": len(report.events),
           "failsafes": "; ".join(failsafes), "notes": "; ".join(report.notes)}
    out.update({f"est_{k}": est.get(k) for k in ESTIMATOR_KEYS})
    return out


def _log_path(flight: Flight, options: FlightOptions, when: str) -> str | None:
    if options.keep_logs != when or options.logs_dir is None:
        return None
    return str(Path(options.logs_dir) / f"{flight.flight_id}.mcap")


def _record_again(flight: Flight, options: FlightOptions) -> str | None:
    """A failed flight flown once more with the recorder on (the same seed: the same
    flight) -- cheaper than recording every flight to keep the few that fail."""
    if options.logs_dir is None:
        return None
    path = str(Path(options.logs_dir) / f"{flight.flight_id}.mcap")
    try:
        _fly(flight, options.wall_timeout_s, recorder_path=path)
    except Exception as exc:
        log.warning("flight %s: no log kept: %s", flight.flight_id, exc)
        return None
    return path


def _fly(flight: Flight, wall_timeout_s: float, recorder_path: str | None = None):
    """The flight through :func:`sitl.fly.fly`, with the wall-clock limit checked every
    simulated second (cooperative: it works in any thread of any worker)."""
    from sitl.fly import fly
    from sitl.injection import GustSpec, Injections
    from sitl.missionfile import load_plan
    from sitl.simulation import SimConfig
    from vehicles import WindSpec

    plan = load_plan(flight.mission_path)
    config = SimConfig(vehicle=flight.vehicle, seed=flight.seed, params=dict(flight.params),
                       wind=WindSpec(flight.wind_speed_m_s, flight.wind_dir_deg,
                                     turbulence_w20_m_s=flight.turbulence_w20_m_s))
    inject = Injections(list(flight.set_at), flight.gcs_loss_s,
                        GustSpec(*flight.gust) if flight.gust is not None else None)
    deadline = time.perf_counter() + wall_timeout_s

    def watch(sim) -> None:
        def check(_sim) -> None:
            if time.perf_counter() > deadline:
                raise FlightTimeout(flight.flight_id)
        sim.observe(check, 1_000_000)

    if recorder_path is None:
        return fly(plan.mission, config, flight.timeout_s, flight.fail_motor, fence=plan.fence,
                   sim_hook=watch, inject=inject)
    from sitl.recording import Recorder
    Path(recorder_path).parent.mkdir(parents=True, exist_ok=True)
    with Recorder.to_file(recorder_path, kind="fly", telemetry=True, background=False) as rec:
        report = fly(plan.mission, config, flight.timeout_s, flight.fail_motor, recorder=rec,
                     command_line=shlex.split(flight.command()), fence=plan.fence, sim_hook=watch, inject=inject)
        rec.close({"report": report.to_dict(), "ended": "completed"})
    return report
