"""The ``skyloop`` command line: one entry point, a subcommand per job.

Subcommand handlers live with the code that does the work and are imported only when
their subcommand runs, so ``skyloop --help`` stays fast.
"""
from __future__ import annotations

import argparse
import contextlib
import importlib
import logging
import os
import signal
import sys

from skyloop import signals
from skyloop.errors import SkyloopError

# subcommand -> (handler "module:function", adder "module:function" or None, help)
COMMANDS: dict[str, tuple[str, str, str]] = {
    "run": ("sitl.run:cmd_run", "sitl.run:add_arguments",
            "start the SITL: simulated vehicle + autopilot speaking MAVLink (UDP 14550/14540, TCP 5760)"),
    "fly": ("sitl.fly:cmd_fly", "sitl.fly:add_arguments",
            "fly a mission file headless in lockstep and report (no network)"),
    "bench": ("tools.bench.loop:cmd_bench", "tools.bench.loop:add_arguments",
              "measure physics steps/s and the whole loop's real-time factor"),
    "info": ("tools.logs.commands:cmd_info", "tools.logs.commands:add_info_args",
             "summarise a flight recording (MCAP): duration, channels, events"),
    "replay": ("tools.logs.commands:cmd_replay", "tools.logs.commands:add_replay_args",
               "re-send a recorded flight's MAVLink to ground stations, or re-simulate it"),
    "plot": ("tools.logs.commands:cmd_plot", "tools.logs.commands:add_plot_args",
             "post-flight figures (PNG) and an HTML report"),
    "analyze": ("tools.logs.commands:cmd_analyze", "tools.logs.commands:add_analyze_args",
                "step-response, tracking, estimator and battery metrics from a recording"),
    "export": ("tools.logs.commands:cmd_export", "tools.logs.commands:add_export_args",
               "export a recording to CSV files or a MAVProxy .tlog"),
    "vehicles": ("tools.analysis.commands:cmd_vehicles", "tools.analysis.output:add_json_arg",
                 "list the vehicles that ship with skyloop"),
    "trim": ("tools.analysis.commands:cmd_trim", "tools.analysis.commands:add_trim_args",
             "trim a vehicle (hover for multirotors, level flight for aircraft)"),
    "linearize": ("tools.analysis.commands:cmd_linearize", "tools.analysis.commands:add_linearize_args",
                  "linearise a vehicle at its trim: A, B and names"),
    "modes": ("tools.analysis.commands:cmd_modes", "tools.analysis.commands:add_trim_args",
              "eigenvalues of the linearised vehicle with frequency, damping, time constant"),
    "response": ("tools.analysis.aircraft.commands:cmd_response", "tools.analysis.aircraft.commands:add_response_args",
                 "aircraft: linear (and nonlinear) response to a doublet or step, with a plot"),
    "sweep": ("tools.analysis.aircraft.commands:cmd_sweep", "tools.analysis.aircraft.commands:add_sweep_args",
              "aircraft: mode characteristics vs one stability derivative"),
    "design": ("tools.analysis.aircraft.commands:cmd_design", "tools.analysis.aircraft.commands:add_design_args",
               "aircraft: stability-augmentation / attitude-hold gain design (LQR or pole placement)"),
}


def _load(ref: str):
    module, name = ref.split(":")
    return getattr(importlib.import_module(module), name)


class Parser(argparse.ArgumentParser):
    """argparse with the error first and short: the message, then where the help is
    (not the whole usage block before it); subcommand parsers are of this class too."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n(`{self.prog} --help` lists the options)\n")


class _Version(argparse.Action):
    """--version, with the version read only when asked for (see skyloop.__getattr__)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="show the version and exit") -> None:
        super().__init__(option_strings, dest, nargs=0, default=default, help=help)

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        import skyloop
        print(f"skyloop {skyloop.__version__}")         # on stdout, as argparse's own version action
        parser.exit()


def build_parser(only: str | None = "*") -> argparse.ArgumentParser:
    """The argument parser; ``only``: build the arguments of that command alone ("*" all,
    None none) -- each command's module is imported to add them, and importing all of
    them (python-control, scipy.signal, matplotlib...) would cost `skyloop run` a second."""
    parser = Parser(
        prog="skyloop", description="MAVLink SITL flight simulator and flight-dynamics toolkit")
    parser.add_argument("--version", action=_Version)
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (_, adder, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if adder and only in ("*", name):
            _load(adder)(p)
    return parser


def main(argv: list[str] | None = None) -> int:
    signals.install(redeliver=True)     # first: Ctrl-C during the imports below is an exit 130 too
    try:
        return _main(argv)
    except KeyboardInterrupt:
        signals.acknowledge()
        return signals.exit_status(signal.SIGINT)
    except SystemExit:                  # SIGTERM/SIGQUIT/SIGHUP (and argparse's own exits)
        signals.acknowledge()
        raise


def _main(argv: list[str] | None) -> int:
    words = sys.argv[1:] if argv is None else argv
    parser = build_parser(next((w for w in words if w in COMMANDS), None))
    args = parser.parse_args(argv)
    if not args.command:
        parser.print_help()
        return 2
    logging.basicConfig(level=logging.WARNING - 10 * min(args.verbose, 2),
                        format="%(levelname)s %(name)s: %(message)s")
    handler = _load(COMMANDS[args.command][0])
    try:
        return int(handler(args) or 0)
    except SkyloopError as exc:
        print(f"skyloop {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:                 # `skyloop info x.mcap | head`: the reader left
        with contextlib.suppress(OSError):
            sys.stdout = open(os.devnull, "w")
        return 0

if __name__ == "__main__":
    sys.exit(main())
