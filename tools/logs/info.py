"""``skyloop info``: what a recording holds -- duration, vehicle, channels with message
counts and rates, the flight's events, and whether the file is complete, cut short, or
damaged (each damaged record with its offset, and what was read around it)."""
from __future__ import annotations

import json

from tools.logs.reader import FlightLog

TIMELINE_KINDS = ("armed", "disarmed", "mode", "takeoff", "landed", "item_reached", "mission_done",
                  "failsafe", "home", "text")


def summary(flight: FlightLog) -> dict:
    """Plain data for ``info --json`` and the text report."""
    events = [e for e in flight.json("/events") if e.get("kind") in TIMELINE_KINDS]
    result = flight.metadata.get("result", {})
    return {
        "file": str(flight.path),
        "truncated": flight.truncated,
        "damaged": flight.damaged,
        "damage": [{"start": d.start, "end": d.end, "what": d.what, "why": d.why} for d in flight.damage],
        "recovered": flight.recovered() if flight.damaged else "",
        "warnings": list(flight.warnings),
        "duration_s": round(flight.duration_s, 3),
        "start_s": round(flight.start_ns * 1e-9, 3),
        "vehicle": flight.vehicle,
        "kind": flight.meta("skyloop", "kind", "?"),
        "seed": flight.meta("skyloop", "seed", "?"),
        "skyloop_version": flight.meta("skyloop", "version", "?"),
        "started_utc": flight.meta("skyloop", "started_utc", "?"),
        "channels": [{"topic": c.topic, "schema": c.schema_name, "encoding": c.message_encoding,
                      "messages": c.count, "rate_hz": round(c.rate_hz, 2)}
                     for c in sorted(flight.channels.values(), key=lambda c: c.topic)],
        "undecoded_channels": flight.undecodable(),
        "events": [{"t_s": round(e.get("t_us", 0) * 1e-6, 3), "kind": e.get("kind"), "text": e.get("text", "")}
                   for e in events],
        "result": _result(result),
        "attachments": sorted(flight.attachments),
    }


def _result(result: dict) -> dict:
    out = {}
    for k, v in result.items():
        try:
            out[k] = json.loads(v)
        except ValueError:
            out[k] = v
    return out


def _state(s: dict) -> str:
    states = []
    if s["damaged"]:
        states.append(f"DAMAGED ({len(s['damage'])} damaged record{'s' * (len(s['damage']) > 1)})")
    if s["truncated"]:
        states.append("TRUNCATED")
    return ", ".join(states) or "complete"


def format_summary(s: dict) -> str:
    lines = [f"{s['file']}: {_state(s)} recording"]
    for d in s["damage"]:
        lines.append(f"  damaged: {d['what']} at bytes {d['start']:,}-{d['end']:,}: {d['why']}")
    if s["damaged"]:
        lines.append(f"  {s['recovered']}")
    lines += [f"  vehicle {s['vehicle']} ({s['kind']}, seed {s['seed']}), skyloop {s['skyloop_version']}, "
              f"recorded {s['started_utc']}",
              f"  duration {s['duration_s']:.2f} s of sim time"]
    for w in s["warnings"]:
        lines.append(f"  warning: {w}")
    lines.append(f"  {'channel':<22} {'schema':<26} {'messages':>9} {'rate Hz':>8}")
    for c in s["channels"]:
        lines.append(f"  {c['topic']:<22} {c['schema']:<26} {c['messages']:>9} {c['rate_hz']:>8.1f}")
    for c in s["undecoded_channels"]:
        lines.append(f"  note: channel {c} is not decoded by skyloop")
    if s["events"]:
        lines.append("  events:")
        for e in s["events"]:
            lines.append(f"    {e['t_s']:9.2f}  {e['kind']:<13} {e['text']}")
    report = s["result"].get("report")
    if isinstance(report, dict):
        lines.append(f"  result: {report.get('exit')} (flight time {report.get('flight_time_s')} s)")
    return "\n".join(lines)
