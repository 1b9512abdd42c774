"""The log subcommands: ``skyloop info | replay | plot | analyze | export``.

Each handler reads the recording with :func:`tools.logs.reader.open_log` (a truncated
file is read with a warning) and raises :class:`skyloop.errors.SkyloopError` for bad
input, which the CLI prints as one line with exit code 2.  A damaged file (a record that
fails its CRC or structure check) is refused by replay, plot, analyze and export unless
``--allow-partial`` asks them to work on what was read around the damage; ``info`` names
the damage and exits with 1.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from skyloop.errors import LogError
from tools.logs.reader import open_log


def _add_file(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", help="flight recording (.mcap)")


def _warn(flight) -> None:
    for w in flight.damage_report() + flight.warnings:
        print(f"warning: {w}", file=sys.stderr)


def _add_partial(p: argparse.ArgumentParser) -> None:
    p.add_argument("--allow-partial", action="store_true",
                   help="work on a damaged recording: what could be read around the damage")


def _open_checked(path: str, args: argparse.Namespace, skyloop: bool = True):
    """The recording, its warnings printed; LogError if it is damaged (without
    --allow-partial) or, with ``skyloop``, not a skyloop recording."""
    flight = open_log(path)
    _warn(flight)
    if skyloop:
        flight.require_skyloop(allow_partial=args.allow_partial)
    elif flight.damaged and not args.allow_partial:
        flight.require_skyloop(allow_partial=False)
    return flight


# --------------------------------------------------------------------------- info
def add_info_args(p: argparse.ArgumentParser) -> None:
    _add_file(p)
    p.add_argument("--json", action="store_true", help="machine-readable summary")


def cmd_info(args: argparse.Namespace) -> int:
    from tools.logs.info import format_summary, summary
    flight = open_log(args.file)
    s = summary(flight)
    if args.json:
        print(json.dumps(s, indent=2))
    else:
        print(format_summary(s))
    return 1 if flight.damaged else 0


# --------------------------------------------------------------------------- replay
def add_replay_args(p: argparse.ArgumentParser) -> None:
    _add_file(p)
    p.add_argument("--out", action="append", default=[], metavar="udp:HOST:PORT",
                   help="where to send (repeatable; default udp:127.0.0.1:14550, QGroundControl's port)")
    p.add_argument("--speed", type=float, default=1.0, metavar="X", help="time scale (2 = twice as fast)")
    p.add_argument("--start", type=float, default=None, metavar="S", help="seconds from the start of the recording")
    p.add_argument("--end", type=float, default=None, metavar="S", help="stop at this many seconds")
    p.add_argument("--loop", action="store_true", help="replay again and again (Ctrl-C stops)")
    p.add_argument("--peer", default=None, help="which recorded link's stream to replay (default: the busiest)")
    p.add_argument("--resim", action="store_true",
                   help="re-run the simulator from the recording and report whether it matches")
    p.add_argument("--json", action="store_true", help="with --resim: machine-readable result")
    _add_partial(p)


def cmd_replay(args: argparse.Namespace) -> int:
    flight = _open_checked(args.file, args, skyloop=args.resim)
    if args.resim:
        from tools.logs.resim import resimulate
        result = resimulate(flight, allow_partial=args.allow_partial)
        print(json.dumps(result.to_dict(), indent=2) if args.json else result.describe())
        return 0 if result.match else 1
    from tools.logs.replay import ReplayWindow, replay
    outs = args.out or ["udp:127.0.0.1:14550"]
    player = replay(flight, outs, args.speed, ReplayWindow(args.start, args.end), args.loop, args.peer)
    print(f"replayed {player.sent} packets to {', '.join(outs)}; answered {player.responder.commands_seen} "
          f"commands from the ground station with {player.replies} replies", file=sys.stderr)
    return 0


# --------------------------------------------------------------------------- plot
def add_plot_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", help="flight recording (.mcap)")
    p.add_argument("file2", nargs="?", default=None, help="a second recording to overlay")
    p.add_argument("--out", default=None, metavar="DIR", help="where the figures go (default <file>-plots/)")
    p.add_argument("--html", action="store_true", help="also write report.html bundling the figures")
    _add_partial(p)


def cmd_plot(args: argparse.Namespace) -> int:
    from tools.logs.plots import plot_all
    flights = [_open_checked(f, args) for f in (args.file, args.file2) if f]
    out = Path(args.out) if args.out else Path(args.file).with_suffix("").parent / (Path(args.file).stem + "-plots")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise LogError(f"--out {out}: cannot create the directory: {exc.strerror or exc}") from None
    figures = plot_all(flights, out)
    for path in figures:
        print(path)
    if args.html:
        from tools.logs.analyze import analyze
        from tools.logs.report import write_report
        report = write_report(flights, figures, [analyze(f) for f in flights], out / "report.html")
        print(report)
    return 0


# --------------------------------------------------------------------------- analyze
def add_analyze_args(p: argparse.ArgumentParser) -> None:
    _add_file(p)
    p.add_argument("--json", action="store_true", help="machine-readable metrics")
    _add_partial(p)


def cmd_analyze(args: argparse.Namespace) -> int:
    from tools.logs.analyze import analyze, format_analysis
    flight = _open_checked(args.file, args)
    result = analyze(flight)
    print(json.dumps(result, indent=2) if args.json else format_analysis(result))
    return 0


# --------------------------------------------------------------------------- export
def add_export_args(p: argparse.ArgumentParser) -> None:
    _add_file(p)
    p.add_argument("--csv", default=None, metavar="DIR", help="one CSV file per channel")
    p.add_argument("--tlog", default=None, metavar="OUT.tlog", help="the MAVLink stream as a MAVProxy tlog")
    p.add_argument("--geotags", default=None, metavar="FILE.csv",
                   help="photo positions: the geotags the autopilot reported, and the truth")
    _add_partial(p)


def cmd_export(args: argparse.Namespace) -> int:
    from tools.logs.export import export_csv, export_tlog
    if not args.csv and not args.tlog and not args.geotags:
        raise LogError("export: give --csv DIR, --tlog OUT.tlog and/or --geotags FILE.csv")
    flight = _open_checked(args.file, args, skyloop=False)
    if args.csv:
        files = export_csv(flight, Path(args.csv))
        print(f"{len(files)} CSV files in {args.csv}")
    if args.tlog:
        n = export_tlog(flight, Path(args.tlog))
        print(f"{n} packets in {args.tlog}")
    if args.geotags:
        from tools.logs.photos import export_geotags
        n = export_geotags(flight, Path(args.geotags))
        print(f"{n} photos in {args.geotags}")
    return 0
