"""``skyloop export``: a recording as one CSV per channel (pandas, Excel), or its MAVLink
stream as a MAVProxy telemetry log (``.tlog``: per packet an 8-byte big-endian
microsecond timestamp, then the raw frame) for MAVExplorer, mavgraph and mavlogdump.

Packets are exported as recorded -- signed frames keep their signatures, which do not
reveal the key -- except that a SETUP_SIGNING's secret key is removed again on the way
out (recordings made before the recorder removed it may hold one)."""
from __future__ import annotations

import calendar
import csv
import json
import time
from pathlib import Path

import numpy as np

from sitl.mavlink.signing import redact_secrets
from skyloop.errors import LogError
from tools.logs.reader import FlightLog


def _safe_name(topic: str) -> str:
    return topic.strip("/").replace("/", "_") or "root"


def _flat_columns(arr: np.ndarray) -> tuple[list[str], np.ndarray]:
    names, cols = [], []
    for name in arr.dtype.names:
        col = arr[name]
        if col.ndim == 1:
            names.append(name)
            cols.append(col.astype(float) if col.dtype.kind == "f" else col)
        else:
            for k in range(col.shape[1]):
                names.append(f"{name}[{k}]")
                cols.append(col[:, k])
    return names, cols


def export_csv(flight: FlightLog, out_dir: Path) -> list[Path]:
    """One CSV per channel with messages; returns the files written."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise LogError(f"--csv {out_dir}: cannot create the directory: {exc.strerror or exc}") from None
    written = []
    for topic, ch in sorted(flight.channels.items()):
        if not ch.count:
            continue
        path = out_dir / f"{_safe_name(topic)}.csv"
        if ch.message_encoding == "json":
            _write_json_csv(path, flight.json(topic))
        elif ch.schema_name == "skyloop/MavlinkPacket":
            with open(path, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(["t_us", "direction", "peer", "msg_id", "length", "hex"])
                for p in flight.packets(topic.rsplit("/", 1)[-1]):
                    data = redact_secrets(p.data)
                    w.writerow([p.t_us, p.direction, p.peer, p.msg_id, len(data), data.hex()])
        else:
            try:
                arr = flight.table(topic)
            except LogError as exc:
                flight.warnings.append(f"{topic}: not exported ({exc})")
                continue
            names, cols = _flat_columns(arr)
            with open(path, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(names)
                w.writerows(zip(*[c.tolist() for c in cols]))
        written.append(path)
    return written


def _write_json_csv(path: Path, rows: list[dict]) -> None:
    keys: list[str] = []
    for r in rows:
        for k in r:
            if k not in keys:
                keys.append(k)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(keys)
        for r in rows:
            w.writerow([json.dumps(v) if isinstance(v, (dict, list)) else v for v in (r.get(k, "") for k in keys)])


def epoch_us(flight: FlightLog) -> int:
    """Wall-clock start of the recording (UTC, us since 1970), for tlog timestamps."""
    stamp = flight.meta("skyloop", "started_utc")
    try:
        return calendar.timegm(time.strptime(stamp, "%Y-%m-%dT%H:%M:%SZ")) * 1_000_000
    except ValueError:
        return 0


def export_tlog(flight: FlightLog, out: Path, directions: tuple[str, ...] = ("out", "in")) -> int:
    """Write the recorded packets (both directions, in time order) as a .tlog; returns
    the number of packets written."""
    packets = [p for d in directions for p in flight.packets(d)]
    if not packets:
        raise LogError(f"{flight.path}: no MAVLink packets recorded, nothing to export")
    packets.sort(key=lambda p: p.t_us)
    base = epoch_us(flight)
    try:
        with open(out, "wb") as fh:
            for p in packets:
                fh.write((base + p.t_us).to_bytes(8, "big") + redact_secrets(p.data))
    except OSError as exc:
        raise LogError(f"--tlog {out}: cannot write: {exc.strerror or exc}") from None
    return len(packets)
