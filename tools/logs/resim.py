"""``skyloop replay --resim``: run the simulator again from what the recording says
(vehicle, configuration, parameters, seed, mission, and for ``skyloop run`` recordings
the inbound MAVLink) and compare the new ground truth with the recorded one.

Lockstep flights are deterministic, so a recording made by this version of skyloop must
match bit for bit.  ``fly`` recordings are re-flown with :func:`sitl.fly.fly`;
``run`` recordings go through ``sitl.server.resimulate(recording_config,
inbound_packets)`` (the MAVLink server's), which returns the new truth.
"""
from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from sitl.recording.channels import TRUTH
from sitl.recording.config import config_from_dict, items_from_list
from sitl.recording.sinks import TruthSink
from skyloop.errors import LogError
from tools.logs.reader import FlightLog

COMPARED = ("position_ned_m", "velocity_ned_m_s", "quaternion", "rates_frd_rad_s")


@dataclass
class ResimResult:
    match: bool
    compared: int                    # truth samples compared
    recorded: int
    produced: int
    first_mismatch_s: float | None
    max_position_error_m: float
    note: str = ""

    def to_dict(self) -> dict:
        return {"match": self.match, "compared": self.compared, "recorded": self.recorded,
                "produced": self.produced, "first_mismatch_s": self.first_mismatch_s,
                "max_position_error_m": self.max_position_error_m, "note": self.note}

    def describe(self) -> str:
        if self.match:
            return (f"re-simulation matches the recording exactly: {self.compared} truth samples "
                    f"({self.compared / 100:.1f} s at 100 Hz){'; ' + self.note if self.note else ''}")
        where = "" if self.first_mismatch_s is None else f" first difference at {self.first_mismatch_s:.2f} s;"
        return (f"re-simulation does NOT match the recording:{where} largest position difference "
                f"{self.max_position_error_m:.6g} m over {self.compared} compared samples "
                f"(recorded {self.recorded}, re-simulated {self.produced}){'; ' + self.note if self.note else ''}")


def compare_truth(recorded: np.ndarray, produced: Iterable, truncated: bool = False) -> ResimResult:
    """Compare recorded /truth rows with re-simulated ones (an iterable of structured
    arrays or rows with the skyloop/Truth fields) at equal sample times, exactly."""
    parts = [np.atleast_1d(np.asarray(p)) for p in produced]
    new = np.concatenate(parts) if parts else TRUTH.empty(0)
    common, ri, ni = np.intersect1d(recorded["t_us"], new["t_us"], return_indices=True)
    rec, res = recorded[ri], new[ni]
    exact = np.ones(len(common), dtype=bool)
    for name in COMPARED:
        a, b = rec[name].reshape(len(common), -1), res[name].reshape(len(common), -1)
        exact &= np.all(a == b, axis=1)
    err = np.linalg.norm(rec["position_ned_m"] - res["position_ned_m"], axis=1) if len(common) else np.zeros(0)
    missing = len(recorded) - len(common)
    note = []
    if truncated:
        note.append("the recording was cut short: compared up to its end")
    elif missing:
        note.append(f"{missing} recorded samples have no re-simulated counterpart")
    ok = bool(len(common)) and bool(exact.all()) and (truncated or missing == 0)
    bad = np.flatnonzero(~exact)
    return ResimResult(ok, len(common), len(recorded), len(new),
                       float(common[bad[0]] * 1e-6) if len(bad) else None,
                       float(err.max()) if len(err) else 0.0, "; ".join(note))


def recording_config(flight: FlightLog) -> dict:
    """What re-simulation needs, from the recording's metadata."""
    try:
        sim_config = json.loads(flight.meta("config", "sim_config"))
    except ValueError:
        raise LogError(f"{flight.path}: no simulation config recorded, cannot re-simulate") from None
    return {"kind": flight.meta("skyloop", "kind"), "sim_config": sim_config,
            "parameters": {k: float(v) for k, v in flight.metadata.get("parameters", {}).items()},
            "fly": flight.metadata.get("fly", {}), "metadata": flight.metadata}


def resimulate_fly(cfg: dict) -> list[np.ndarray]:
    """Fly the recorded mission again (same config, seed, options) and return its truth."""
    from sitl.fly import fly
    from sitl.recording import Recorder
    fly_meta = cfg["fly"]
    try:
        items = items_from_list(json.loads(fly_meta["mission"]))
        timeout_s = float(fly_meta["timeout_s"])
        fail = json.loads(fly_meta.get("fail_motor", "null"))
        fence = items_from_list(json.loads(fly_meta.get("fence", "[]")))
    except (KeyError, ValueError) as exc:
        raise LogError(f"recording lacks the fly options needed to re-simulate: {exc}") from None
    config = config_from_dict(cfg["sim_config"])
    sink = TruthSink()
    with Recorder([sink], kind="fly") as rec:
        fly(items, config, timeout_s, tuple(fail) if fail else None, recorder=rec, fence=fence)
    return sink.parts


def resimulate_run(cfg: dict, flight: FlightLog) -> Iterable:
    """``skyloop run`` recordings: the MAVLink server re-runs them,
    ``sitl.server.resimulate(recording_config, inbound_packets)``, feeding the recorded
    inbound packets ``(t_us, peer, bytes)`` at their sim times; it returns the truth
    (structured arrays of skyloop/Truth, e.g. from a :class:`TruthSink`)."""
    try:
        from sitl.server import resimulate
    except ImportError:
        raise LogError("re-simulating a `skyloop run` recording needs sitl.server.resimulate, "
                       "which this version of the MAVLink server does not provide") from None
    inbound = [(p.t_us, p.peer, p.data) for p in flight.packets("in")]
    return resimulate(cfg, inbound)


def resimulate(flight: FlightLog, allow_partial: bool = False) -> ResimResult:
    """Re-run ``flight`` and compare; a damaged recording (``allow_partial``) is compared
    on the samples read around the damage."""
    flight.require_skyloop(allow_partial=allow_partial)
    cfg = recording_config(flight)
    if cfg["kind"] == "fly":
        produced = resimulate_fly(cfg)
    elif cfg["kind"] == "run":
        produced = resimulate_run(cfg, flight)
    else:
        raise LogError(f"{flight.path}: recording kind {cfg['kind']!r}: cannot re-simulate")
    result = compare_truth(flight.table("/truth"), produced, flight.truncated)
    if flight.damaged:
        result.note = "; ".join(filter(None, [result.note, "the recording is damaged: compared the "
                                              "samples read around the damage"]))
    return result
