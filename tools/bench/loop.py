"""``skyloop bench``: how fast the simulator runs, measured in one run on this machine.

Figures (all wall-clock, ``time.perf_counter``):

* **baseline**: one physics step of the vehicle (RK4 + motors + battery + wind +
  ground), called from Python one step at a time -- the unit every other figure is a
  ratio against -- and the same kernel stepping a batch inside one call.
* **simulation**: the vehicle with its autopilot and sensors in lockstep (no MAVLink),
  flying a mission.
* **loop**: the whole ``skyloop run`` loop in lockstep (``--speedup max``): 1 kHz
  physics, 400 Hz autopilot, the MAVLink services and default telemetry streams sent
  over a real UDP socket, recording to MCAP, flying the same mission; and the same
  without recording, for the recorder's cost (``--no-log``: only without).
* **real time**: tick lateness p50/p99 of the paced loop at ``--speedup 1``.

The real-time factor (RTF) is simulated seconds per wall second; ``x_baseline`` is how
many bare physics steps the wall time of one simulated physics step buys.  Each lockstep
figure is the best of ``--repeat`` interleaved runs.
"""
from __future__ import annotations

import argparse
import json
import platform
import socket
import sys
import tempfile
import time
from pathlib import Path

from autopilot import Mode
from sitl.missionfile import load_mission
from sitl.server import ServerConfig, SitlServer, lateness_percentiles
from sitl.simulation import SimConfig, Simulation
from sitl.mavlink.links import UdpOutLink
from skyloop.errors import SkyloopError

MISSION = Path(__file__).resolve().parents[2] / "missions" / "square.waypoints"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--vehicle", default="quad-x", help="vehicle to measure (default quad-x)")
    p.add_argument("--sim-seconds", type=float, default=60.0, metavar="S",
                   help="simulated seconds of flight per lockstep measurement (default 60)")
    p.add_argument("--realtime-seconds", type=float, default=3.0, metavar="S",
                   help="wall seconds of the paced (--speedup 1) jitter measurement (default 3; 0 skips)")
    p.add_argument("--no-log", action="store_true", help="measure the loop without recording")
    p.add_argument("--repeat", type=int, default=5, metavar="N",
                   help="best of N interleaved runs for each lockstep figure (default 5; single runs swing by tens of percent under other load)")
    p.add_argument("--json", action="store_true", help="print the figures as one JSON object")


# ---------------------------------------------------------------------------------- baseline
def physics_baseline(vehicle: str, steps: int = 20000, batch: int = 1000) -> dict:
    """Bare physics steps/s: one step per Python call, and ``batch`` steps per call."""
    from vehicles import Aircraft, load_vehicle, make_model
    model = make_model(load_vehicle(vehicle))
    ac = Aircraft(model)
    ac.set_commands([0.6] * ac.u.size)
    ac.step(10)                                 # compiled and warm
    t0 = time.perf_counter()
    for _ in range(steps):
        ac.step(1)
    single = time.perf_counter() - t0
    reps = max(1, steps // batch)
    t0 = time.perf_counter()
    for _ in range(reps):
        ac.step(batch)
    batched = time.perf_counter() - t0
    return {"step_us": single / steps * 1e6, "steps_per_s": steps / single,
            "batched_step_us": batched / (reps * batch) * 1e6,
            "batched_steps_per_s": reps * batch / batched}


def _start_mission(sim: Simulation) -> None:
    """Arm and fly the bench mission in AUTO (the autopilot API, no MAVLink)."""
    ap = sim.autopilot
    ap.mission.replace(load_mission(MISSION))
    if not sim.wait_ready(60.0):
        raise SkyloopError("bench: no position estimate within 60 s")
    ap.set_mode(Mode.GUIDED)
    result = ap.arm()
    if not result.ok:
        raise SkyloopError(f"bench: arming refused: {result.reason}")
    result = ap.set_mode(Mode.AUTO)
    if not result.ok:
        raise SkyloopError(f"bench: AUTO refused: {result.reason}")


def simulation_rtf(vehicle: str, sim_seconds: float) -> dict:
    sim = Simulation(SimConfig(vehicle=vehicle))
    _start_mission(sim)
    ticks = int(sim_seconds * 1e6) // sim.ap_period_us
    t0 = time.perf_counter()
    for _ in range(ticks):
        sim.tick()
    wall = time.perf_counter() - t0
    physics_us = _physics_per_tick_us(sim, ticks)
    tick_us = wall / ticks * 1e6
    ap_us = max(tick_us - physics_us, 1e-3)
    return {"rtf": ticks * sim.ap_period_us * 1e-6 / wall, "tick_us": tick_us,
            # the same ticks' physics stepped alone (Aircraft.step: its call overhead makes
            # this an upper bound of the physics share) and the rest: sensors + autopilot
            "physics_per_tick_us": physics_us, "autopilot_tick_us": ap_us,
            "autopilot_ticks_per_s": 1e6 / ap_us}


def _physics_per_tick_us(sim: Simulation, ticks: int, block: int = 400) -> float:
    """Wall time per autopilot period of stepping the vehicle alone, commands held, from
    the state the run ended in (restored every ``block`` ticks so it stays airborne)."""
    ac = sim.aircraft
    x0, aux0, batt0 = ac.x.copy(), ac.aux.copy(), ac.batt.copy()
    per_tick = [(k + 1) * sim.ap_period_us // ac.dt_us - k * sim.ap_period_us // ac.dt_us
                for k in range(block)]
    wall = 0.0
    for _ in range(max(1, ticks // block)):
        ac.x[:], ac.aux[:], ac.batt[:] = x0, aux0, batt0
        t0 = time.perf_counter()
        for n in per_tick:
            ac.step(n)
        wall += time.perf_counter() - t0
    return wall / (max(1, ticks // block) * block) * 1e6


def loop_rtf(vehicle: str, sim_seconds: float, record: bool) -> dict:
    """The SITL server in lockstep, telemetry to a real UDP socket, optionally recording."""
    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)   # the "GCS": receives, never reads
    sink.bind(("127.0.0.1", 0))
    cfg = ServerConfig(vehicle=vehicle, speedup=0.0, default_outs=False, udp_in_port=-1,
                       tcp_port=-1, persist_params=False)
    server = SitlServer(cfg, links=[UdpOutLink("127.0.0.1", sink.getsockname()[1])])
    recorder = None
    tmp = tempfile.TemporaryDirectory(prefix="skyloop-bench-")
    try:
        if record:
            from sitl.recording import Recorder
            recorder = Recorder.to_file(Path(tmp.name) / "bench.mcap", kind="run")
            recorder.attach(server.sim)
            server.recorder = recorder
        _start_mission(server.sim)
        server.stats["tx"] = 0
        ticks = int(sim_seconds * 1e6) // server.sim.ap_period_us
        t0 = time.perf_counter()
        for _ in range(ticks):
            server.step()
        if recorder is not None:
            recorder.close()
            recorder = None
        wall = time.perf_counter() - t0
        sent = server.stats["tx"]
        size = sum(f.stat().st_size for f in Path(tmp.name).iterdir())
    finally:
        if recorder is not None:
            recorder.close()
        server.close()
        sink.close()
        tmp.cleanup()
    sim_s = ticks * server.sim.ap_period_us * 1e-6
    return {"rtf": sim_s / wall, "tick_us": wall / ticks * 1e6, "messages_per_sim_s": sent / sim_s,
            "recording": record, "recording_bytes_per_sim_s": size / sim_s if record else 0.0}


def realtime_jitter(vehicle: str, seconds: float) -> dict:
    """The paced loop with a real socket to wait on (the pacer sleeps in select())."""
    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sink.bind(("127.0.0.1", 0))
    cfg = ServerConfig(vehicle=vehicle, speedup=1.0, duration_s=seconds, default_outs=False,
                       udp_in_port=-1, tcp_port=-1, persist_params=False)
    server = SitlServer(cfg, links=[UdpOutLink("127.0.0.1", sink.getsockname()[1])])
    try:
        server.run()
    finally:
        sink.close()
    late = lateness_percentiles(list(server.lateness_s))
    late["samples"] = len(server.lateness_s)
    return late


def _best(results: list[dict], key: str) -> dict:
    """The fastest of repeated measurements (what the code can do; slower repeats
    measure whatever else the machine was doing)."""
    return min(results, key=lambda r: r[key])


def run_bench(vehicle: str = "quad-x", sim_seconds: float = 60.0, realtime_seconds: float = 3.0,
              record: bool = True, repeat: int = 5) -> dict:
    """Every lockstep figure is the best of ``repeat`` runs, the variants interleaved so
    a burst of other load hits them alike."""
    bases, simus, loops, bares = [], [], [], []
    for _ in range(max(1, repeat)):
        bases.append(physics_baseline(vehicle))
        simus.append(simulation_rtf(vehicle, sim_seconds))
        loops.append(loop_rtf(vehicle, sim_seconds, record))
        if record:
            bares.append(loop_rtf(vehicle, sim_seconds, False))
    base = _best(bases, "step_us")
    simu, loop = _best(simus, "tick_us"), _best(loops, "tick_us")
    bare = _best(bares, "tick_us") if record else loop
    physics_rtf = base["steps_per_s"] / 1000.0          # 1 kHz physics, nothing else
    out = {
        "vehicle": vehicle, "python": platform.python_version(), "machine": platform.machine(),
        "baseline": base,
        "simulation": simu,
        "loop": loop,
        "loop_without_recording": bare,
        "ratios": {
            # wall time of one simulated physics step, in bare single steps
            "simulation_x_baseline": physics_rtf / simu["rtf"],
            "loop_x_baseline": physics_rtf / loop["rtf"],
            "loop_x_simulation": simu["rtf"] / loop["rtf"],
            # lockstep speed with the recorder over speed without it (1 = free)
            "recording_speed_ratio": loop["rtf"] / bare["rtf"],
        },
        "target_loop_rtf": 100.0,
        "repeats": max(1, repeat),
    }
    if realtime_seconds > 0:
        out["realtime"] = realtime_jitter(vehicle, realtime_seconds)
    return out


def _print(r: dict) -> None:
    b, s, lp, q = r["baseline"], r["simulation"], r["loop"], r["ratios"]
    rec = "recording on" if lp["recording"] else "recording off"
    print(f"skyloop bench: {r['vehicle']} (Python {r['python']}, {r['machine']}; best of {r['repeats']})")
    print(f"  physics step (baseline)  {b['step_us']:8.2f} us   {b['steps_per_s']:10.0f} steps/s"
          f"   (batched {b['batched_step_us']:.2f} us)")
    print(f"  simulation, lockstep     {s['tick_us']:8.2f} us/tick   RTF {s['rtf']:7.1f}x"
          f"   = {q['simulation_x_baseline']:.1f} x baseline")
    print(f"    of which autopilot     {s['autopilot_tick_us']:8.2f} us/tick   "
          f"{s['autopilot_ticks_per_s']:10.0f} ticks/s (400 Hz tick + sensors; physics "
          f"{s['physics_per_tick_us']:.2f} us)")
    print(f"  whole loop, lockstep     {lp['tick_us']:8.2f} us/tick   RTF {lp['rtf']:7.1f}x"
          f"   = {q['loop_x_baseline']:.1f} x baseline  ({rec}, {lp['messages_per_sim_s']:.0f} msg/sim s)")
    if lp["recording"]:
        nb = r["loop_without_recording"]
        print(f"  whole loop, no recording {nb['tick_us']:8.2f} us/tick   RTF {nb['rtf']:7.1f}x"
              f"   (recording keeps {q['recording_speed_ratio']:.0%} of the speed)")
    if "realtime" in r:
        rt = r["realtime"]
        print(f"  real time (--speedup 1)  lateness p50 {rt['p50_ms']:.3f} ms, p99 {rt['p99_ms']:.3f} ms")
    verdict = "meets" if lp["rtf"] >= r["target_loop_rtf"] else "BELOW"
    print(f"  target: whole loop >= {r['target_loop_rtf']:.0f}x real time -- {verdict}")


def cmd_bench(args: argparse.Namespace) -> int:
    if args.sim_seconds <= 0 or args.realtime_seconds < 0 or args.repeat < 1:
        raise SkyloopError("bench: --sim-seconds and --repeat must be positive, --realtime-seconds not negative")
    result = run_bench(args.vehicle, args.sim_seconds, args.realtime_seconds, record=not args.no_log,
                       repeat=args.repeat)
    if args.json:
        json.dump(result, sys.stdout, indent=2)
        print()
    else:
        _print(result)
    return 0
