"""``skyloop campaign SPEC.toml [...]`` and ``skyloop campaign report DIR``."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from sitl.campaign.results import read_flights, read_manifest
from sitl.campaign.runner import KEEP_LOGS, SCHEDULERS, execute
from sitl.campaign.summary import render, summarise, write_summary
from skyloop import signals
from skyloop.errors import CampaignError, SkyloopError

EXIT_FAILED = 1


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", metavar="SPEC.toml", help="the campaign spec; or 'report' to rebuild a report")
    p.add_argument("dir", nargs="?", metavar="DIR", help="with 'report': the campaign's output directory")
    p.add_argument("--workers", type=int, default=None, metavar="N", help="worker processes (default: all cores)")
    p.add_argument("--out", default=None, metavar="DIR", help="output directory (default campaign-<name>)")
    p.add_argument("--resume", action="store_true", help="finish the campaign in --out: skip the flights done")
    p.add_argument("--scheduler", choices=SCHEDULERS, default="local",
                   help="local: processes on this machine (default); dask: a Dask cluster")
    p.add_argument("--address", default=None, metavar="tcp://HOST:PORT",
                   help="an existing Dask scheduler (implies --scheduler dask); default: a LocalCluster")
    p.add_argument("--keep-logs", choices=KEEP_LOGS, default="failed", help="MCAP logs to keep (default failed)")
    p.add_argument("--no-report", action="store_true", help="skip the HTML report")
    p.add_argument("--json", action="store_true", help="print summary.json instead of the text summary")


def _finish(out: Path, rows: list[dict], manifest: dict, args, run_line: str = "") -> dict:
    """summary.json, the summary on the terminal, then report.html."""
    summary = summarise(rows, manifest)
    write_summary(out, summary)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(render(summary, run_line))
        print(f"results: {out}/flights (Parquet), {out}/summary.json"
              + ("" if args.no_report else f", {out}/report.html (being written)"), flush=True)
    if not args.no_report:
        from sitl.campaign.report import write_report
        try:
            write_report(out, rows, summary, manifest.get("cwd"))
        except SkyloopError as exc:              # matplotlib missing: the summary stands
            print(f"skyloop campaign: warning: no HTML report: {exc}", file=sys.stderr)
    return summary


def cmd_report(args: argparse.Namespace) -> int:
    if not args.dir:
        raise CampaignError("campaign report: which directory? `skyloop campaign report DIR`")
    out = Path(args.dir)
    manifest = read_manifest(out)
    rows = read_flights(out).to_pylist()
    summary = _finish(out, rows, manifest, args)
    return 0 if summary["ok"] else EXIT_FAILED


def cmd_campaign(args: argparse.Namespace) -> int:
    if args.spec == "report":
        return cmd_report(args)
    if args.dir:
        raise CampaignError(f"unexpected argument {args.dir!r} (one spec per campaign)")
    outcome = execute(args.spec, args.out, workers=args.workers, scheduler=args.scheduler,
                      address=args.address, resume=args.resume, keep_logs=args.keep_logs,
                      progress=not args.json)
    rows = outcome.table.to_pylist()
    rate = outcome.flown / outcome.wall_s * 60.0 if outcome.wall_s > 0 and outcome.flown else 0.0
    over, share = outcome.overhead, outcome.core_share
    run_line = (f"{outcome.flown} flown now in {outcome.wall_s:.1f} s on {outcome.workers} "
                f"worker{'s' if outcome.workers != 1 else ''} "
                f"({rate:.1f} flights/min" + ("" if over is None else f", {100 * over:.1f} % beyond the "
                                              f"flights' own time, flights on {100 * share:.0f} % of a core")
                + ")")
    if outcome.interrupted:
        print(f"skyloop campaign: interrupted: {len(rows)} flights kept in {outcome.out}; "
              f"finish with --resume --out {outcome.out}", file=sys.stderr)
    summary = _finish(outcome.out, rows, read_manifest(outcome.out), args, run_line)
    if outcome.interrupted:
        return signals.exit_status(outcome.stop_signal)   # 130 for Ctrl-C, 143 for SIGTERM
    return 0 if summary["ok"] else EXIT_FAILED
