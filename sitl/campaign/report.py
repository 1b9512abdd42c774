"""``report.html``: one self-contained page (figures inline as PNG) that shows where the
mission breaks -- the verdict, pass rate per cell with its interval (worst cells first,
coloured), the figures of :mod:`sitl.campaign.figures`, the worst flights with their rerun
commands and logs, and the worst flown flight's time series (flown again)."""
from __future__ import annotations

import base64
import html
import logging
from pathlib import Path

from sitl.campaign.figures import histograms, landing_scatter, pass_rates, time_series

log = logging.getLogger(__name__)


def _img(png: bytes, alt: str) -> str:
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{base64.b64encode(png).decode()}">'


def _pct(v) -> str:
    return "-" if v is None else f"{100 * v:.1f} %"


def _m(v) -> str:
    return "-" if v is None else f"{v:.2f}"


def _colour(rate) -> str:
    if rate is None:
        return "#eee"
    return "#d3f9d8" if rate >= 0.999 else "#fff3bf" if rate >= 0.9 else "#ffc9c9"


def _cell_table(summary: dict) -> str:
    head = ("<tr><th>cell</th><th>passed</th><th>rate</th><th>95 % CI (Wilson)</th><th>errors</th>"
            "<th>landing median / p95 / max (m)</th><th>CEP / R95 (m)</th><th>max tilt (deg)</th></tr>")
    body = []
    cells = sorted(summary["cells"].items(), key=lambda kv: (kv[1]["pass_rate"] or 0.0, kv[0]))
    for cell, s in cells:
        le, lo_hi = s["landing_error_m"], s["wilson_95"]
        body.append(f'<tr style="background:{_colour(s["pass_rate"])}"><td>{html.escape(cell)}</td>'
                    f'<td>{s["passed"]}/{s["flights"]}</td><td>{_pct(s["pass_rate"])}</td>'
                    f'<td>{_pct(lo_hi[0])} - {_pct(lo_hi[1])}</td><td>{s["errors"]}</td>'
                    f'<td>{_m(le["median"])} / {_m(le["p95"])} / {_m(le["max"])}</td>'
                    f'<td>{_m(s["cep_m"])} / {_m(s["r95_m"])}</td><td>{_m(s["max_tilt_deg"]["max"])}</td></tr>')
    return f"<table>{head}{''.join(body)}</table>"


def _worst_table(summary: dict) -> str:
    rows = []
    for w in summary["worst"]:
        why = w["error"] or w["failed_criteria"] or "passed"
        logs = f'<a href="{html.escape(w["log"])}">log</a>' if w.get("log") else ""
        rows.append(f"<tr><td>{w['flight_id']}</td><td>{html.escape(w['cell'])}</td>"
                    f"<td>{html.escape(str(w['exit'] or w['status']))}</td><td>{html.escape(why)}</td>"
                    f"<td>{_m(w['landing_error_m'])}</td><td>{logs}</td>"
                    f"<td><code>{html.escape(w['command'])}</code></td></tr>")
    return ("<table><tr><th>flight</th><th>cell</th><th>exit</th><th>why</th><th>landing (m)</th><th></th>"
            f"<th>rerun</th></tr>{''.join(rows)}</table>")


def _worst_series(rows: list[dict], summary: dict, cwd: str | None) -> str:
    flown = [w for w in summary["worst"] if w["status"] == "flown"]
    if not flown or cwd is None:
        return "<p>No flown flight to show.</p>"
    w = flown[0]
    try:
        from sitl.campaign.track import fly_command
        track = fly_command(w["command"], cwd)
    except Exception as exc:                 # the report still says everything else
        log.warning("time series of %s: %s", w["flight_id"], exc)
        return f"<p>The worst flight could not be flown again: {html.escape(str(exc))}</p>"
    again = track["report"]
    same = again["landing_error_m"] == w["landing_error_m"] and again["exit"] == w["exit"]
    note = "" if same else " <b>(flown again, it did not repeat the campaign's result)</b>"
    title = f"worst flown flight {w['flight_id']}: {w['cell']} -- {w['exit']}, landing {_m(w['landing_error_m'])} m"
    return (f"<p><code>{html.escape(w['command'])}</code>{note}</p>"
            + _img(time_series(track, title), "worst flight time series"))


def write_report(out: Path, rows: list[dict], summary: dict, cwd: str | None = None) -> Path:
    """Write ``out/report.html``; ``cwd``: where the rerun commands' paths start."""
    o = summary["overall"]
    verdict = "PASS" if summary["ok"] else "FAIL"
    criteria = "".join(f"<li><code>{html.escape(k)}</code>: <code>{html.escape(v)}</code></li>"
                       for k, v in summary.get("criteria", {}).items())
    parts = [
        f"<h1>Campaign {html.escape(str(summary['name']))}: {verdict}</h1>",
        f"<p>{o['passed']} of {o['flights']} flights passed ({_pct(o['pass_rate'])}, Wilson 95 % "
        f"{_pct(o['wilson_95'][0])} - {_pct(o['wilson_95'][1])}); required {_pct(summary['min_pass_rate'])}"
        f"{'' if summary['complete'] else '; <b>incomplete</b>'}. Errors: {o['errors']}. Landing error "
        f"median {_m(o['landing_error_m']['median'])} m, p95 {_m(o['landing_error_m']['p95'])} m, max "
        f"{_m(o['landing_error_m']['max'])} m; CEP {_m(o['cep_m'])} m, R95 {_m(o['r95_m'])} m.</p>",
        f"<p>Criteria (every one must hold for a flight to pass):</p><ul>{criteria}</ul>",
        "<h2>Cells, worst first</h2>", _cell_table(summary),
    ]
    if rows:
        parts += ["<h2>Pass rate against the wind</h2>", _img(pass_rates(rows), "pass rate vs wind"),
                  "<h2>Where they landed</h2>", _img(landing_scatter(rows, summary["cells"]), "landing scatter"),
                  "<h2>Distributions</h2>", _img(histograms(rows), "histograms")]
    parts += ["<h2>Worst flights</h2>", _worst_table(summary), "<h2>The worst flown flight</h2>",
              _worst_series(rows, summary, cwd)]
    style = ("body{font-family:sans-serif;margin:1.5em;max-width:1200px}table{border-collapse:collapse;"
             "font-size:0.85em}td,th{border:1px solid #ccc;padding:2px 6px;text-align:left}img{max-width:100%}"
             "code{font-size:0.9em}")
    page = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>campaign {html.escape(str(summary['name']))}"
            f"</title><style>{style}</style></head><body>{''.join(parts)}</body></html>")
    path = Path(out) / "report.html"
    path.write_text(page)
    return path
