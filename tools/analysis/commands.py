"""``skyloop vehicles | trim | linearize | modes``: the model-analysis commands.

Each ``cmd_*`` takes the parsed arguments, prints a readable table (or JSON with
``--json``) and returns the process exit code.  Multirotors are handled here; fixed-wing
vehicles are delegated to :mod:`tools.analysis.aircraft.commands` when that kind is loaded.
"""
from __future__ import annotations

import argparse

from tools.analysis.linearize import linearize
from tools.analysis.modes import modes
from tools.analysis.multirotor.trim import trim_hover
from tools.analysis.output import add_vehicle_arg, fmt, matrix_lines, print_json
from vehicles import list_vehicles, load_vehicle, make_model


def add_trim_args(p: argparse.ArgumentParser) -> None:
    add_vehicle_arg(p)
    p.add_argument("--altitude", type=float, default=None, metavar="M",
                   help="trim altitude, m AMSL (default: the home altitude, 584 m)")
    p.add_argument("--airspeed", type=float, default=None, metavar="M_S",
                   help="trim airspeed for aircraft, m/s (default: the data set's flight condition)")
    p.add_argument("--gamma", type=float, default=None, metavar="DEG",
                   help="aircraft: flight-path angle of a steady climb (+) or descent, deg")
    p.add_argument("--turn-rate", dest="turn_rate", type=float, default=None, metavar="DEG_S",
                   help="aircraft: rate of a steady coordinated turn, deg/s")


def add_linearize_args(p: argparse.ArgumentParser) -> None:
    add_trim_args(p)
    p.add_argument("--wrench", action="store_true",
                   help="multirotors: inputs are the collective thrust and moments Zc, Lc, Mc, Nc of the "
                        "ASEN 3128 review (README References) instead of motor commands")
    p.add_argument("--decoupled", action="store_true",
                   help="aircraft: print the longitudinal and lateral models separately")


def _fixedwing(spec) -> bool:
    return getattr(spec, "kind", "") == "fixedwing"


def cmd_vehicles(args: argparse.Namespace) -> int:
    vehicles = list_vehicles()
    if args.json:
        print_json([{"name": v.name, "kind": v.kind, "description": v.description} for v in vehicles])
        return 0
    width = max(len(v.name) for v in vehicles)
    for v in vehicles:
        print(f"{v.name:<{width}}  {v.kind:<10}  {v.description}")
    return 0


def _multirotor_trim(args):
    model = make_model(load_vehicle(args.vehicle))
    alt = getattr(args, "altitude", None)
    return model, (trim_hover(model) if alt is None else trim_hover(model, alt_amsl_m=alt))


def cmd_trim(args: argparse.Namespace) -> int:
    spec = load_vehicle(args.vehicle)
    if _fixedwing(spec):
        from tools.analysis.aircraft.commands import cmd_trim_fixedwing
        return cmd_trim_fixedwing(args, spec)
    _, trim = _multirotor_trim(args)
    d = trim.to_dict()
    if args.json:
        print_json(d)
        return 0
    print(f"hover trim of {d['vehicle']} at {d['altitude_m']:.0f} m AMSL "
          f"(rho {d['air_density_kg_m3']:.4f} kg/m^3)")
    print(f"  mass {d['mass_kg']:.3f} kg, weight {d['weight_n']:.4f} N, total thrust "
          f"{d['total_thrust_n']:.4f} N, hover throttle {d['hover_throttle']:.4f}")
    print(f"  battery {d['voltage_v']:.2f} V, {d['current_a']:.2f} A, "
          f"{d['electrical_power_w']:.1f} W electrical")
    print(f"  residual wrench / weight {d['residual_wrench_ratio']:.2e} ({d['iterations']} iterations)")
    print("  motor   omega rad/s      rpm   command   pwm us   thrust N")
    for m in d["motors"]:
        print(f"  {m['motor']:>5}   {m['omega_rad_s']:11.3f} {m['rpm']:8.0f}   {m['command']:7.4f}"
              f"   {m['pwm_us']:6.1f}   {m['thrust_n']:8.4f}")
    return 0


def cmd_linearize(args: argparse.Namespace) -> int:
    spec = load_vehicle(args.vehicle)
    if _fixedwing(spec):
        from tools.analysis.aircraft.commands import cmd_linearize_fixedwing
        return cmd_linearize_fixedwing(args, spec)
    model, trim = _multirotor_trim(args)
    lm = linearize(model, trim.x, trim.u, trim.env, inputs="wrench" if args.wrench else "actuators")
    if args.json:
        print_json(lm.to_dict())
        return 0
    print(f"linear model of {lm.vehicle} at hover trim; d(xi)/dt = A xi + B v")
    print("states:", ", ".join(lm.state_names))
    print("inputs:", ", ".join(lm.input_names))
    print("\n".join(matrix_lines("A", lm.A, lm.state_names, lm.state_names)))
    print("\n".join(matrix_lines("B", lm.B, lm.state_names, lm.input_names)))
    return 0


def cmd_modes(args: argparse.Namespace) -> int:
    spec = load_vehicle(args.vehicle)
    if _fixedwing(spec):
        from tools.analysis.aircraft.commands import cmd_modes_fixedwing
        return cmd_modes_fixedwing(args, spec)
    model, trim = _multirotor_trim(args)
    lm = linearize(model, trim.x, trim.u, trim.env)
    result = modes(lm.A, lm.state_names)
    if args.json:
        print_json({"vehicle": spec.name, "condition": "hover",
                     "modes": [m.to_dict() for m in result]})
        return 0
    print(f"open-loop modes of {spec.name} at hover")
    print(f"{'mode':<24}{'eigenvalue':>24}{'wn rad/s':>11}{'zeta':>9}{'tau s':>10}  states")
    for m in result:
        ev = f"{m.eigenvalue.real:.4g}{m.eigenvalue.imag:+.4g}j"
        print(f"{m.name:<24}{ev:>24}{fmt(m.wn_rad_s):>11}{fmt(m.zeta, '.3f'):>9}"
              f"{fmt(m.tau_s):>10}  {', '.join(m.dominant_states)}")
    return 0
