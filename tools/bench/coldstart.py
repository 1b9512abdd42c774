"""How long ``skyloop run`` takes to start, as a ground station sees it.

``python -m tools.bench.coldstart [--cold] [--runs N]`` starts ``skyloop run`` (a new
process, real UDP socket, recording on as by default) with a pymavlink client listening,
and measures from the moment the process is started (wall clock):

* ``first_heartbeat_s``: the first HEARTBEAT (the boot beacon, ``MAV_STATE_BOOT``);
* ``first_ack_s``: the first COMMAND_ACK to a mode change sent from that heartbeat on
  (every 0.25 s), with its result -- TEMPORARILY_REJECTED while booting;
* ``first_param_s``: the first PARAM_VALUE to a PARAM_REQUEST_READ sent likewise;
* ``ready_s``: the first ACCEPTED mode change to GUIDED (a position estimate).

``--cold`` points ``NUMBA_CACHE_DIR`` at an empty directory for each run, so every
kernel compiles as on a fresh install (``skyloop/kernel_cache.py``); without it the
kernels come from the cache as on every later start.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pymavlink import mavutil

M = mavutil.mavlink
ROOT = Path(__file__).resolve().parents[2]
GUIDED = 4
TIMEOUT_S = 240.0
RESEND_S = 0.25


def measure(cold: bool, workdir: Path, vehicle: str = "quad-x", timeout_s: float = TIMEOUT_S) -> dict:
    """One start of ``skyloop run``; the figures of the module docstring (None: not seen)."""
    conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=255, dialect="ardupilotmega")
    port = conn.port.getsockname()[1]
    env = dict(os.environ)
    if cold:
        env["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="numba-cold-", dir=workdir)
    cmd = [sys.executable, "-m", "skyloop", "run", "--vehicle", vehicle, "--no-default-outs",
           "--out", f"udp:127.0.0.1:{port}", "--udp-in", "0", "--tcp", "0", "--wipe"]
    t0 = time.monotonic()
    proc = subprocess.Popen(cmd, cwd=workdir, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    out = {"first_heartbeat_s": None, "first_ack_s": None, "first_ack_result": None,
           "first_param_s": None, "ready_s": None, "boot_heartbeats": 0}
    next_send = 0.0
    try:
        while time.monotonic() - t0 < timeout_s and out["ready_s"] is None:
            msg = conn.recv_match(blocking=True, timeout=0.05)
            now = time.monotonic() - t0
            if msg is not None:
                kind = msg.get_type()
                if kind == "HEARTBEAT" and out["first_heartbeat_s"] is None:
                    out["first_heartbeat_s"] = now
                if kind == "HEARTBEAT" and msg.system_status == M.MAV_STATE_BOOT:
                    out["boot_heartbeats"] += 1
                if kind == "COMMAND_ACK" and msg.command == M.MAV_CMD_DO_SET_MODE:
                    if out["first_ack_s"] is None:
                        out["first_ack_s"], out["first_ack_result"] = now, int(msg.result)
                    if msg.result == M.MAV_RESULT_ACCEPTED:
                        out["ready_s"] = now
                if kind == "PARAM_VALUE" and out["first_param_s"] is None:
                    out["first_param_s"] = now
            if out["first_heartbeat_s"] is not None and now >= next_send:
                conn.mav.command_long_send(1, 1, M.MAV_CMD_DO_SET_MODE, 0,
                                           M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, GUIDED, 0, 0, 0, 0, 0)
                if out["first_param_s"] is None:
                    conn.mav.param_request_read_send(1, 1, b"WPNAV_SPEED", -1)
                next_send = now + RESEND_S
    finally:
        proc.terminate()
        try:
            proc.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
        conn.close()
    return {k: round(v, 2) if isinstance(v, float) else v for k, v in out.items()}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tools.bench.coldstart", description=__doc__.split("\n\n")[0])
    p.add_argument("--cold", action="store_true", help="an empty numba cache per run (a fresh install)")
    p.add_argument("--runs", type=int, default=1, metavar="N", help="starts to measure (default 1)")
    p.add_argument("--vehicle", default="quad-x", help="vehicle (default quad-x)")
    p.add_argument("--json", action="store_true", help="print every run as JSON")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="skyloop-coldstart-") as tmp:
        runs = [measure(args.cold, Path(tmp), args.vehicle) for _ in range(max(1, args.runs))]
    if args.json:
        print(json.dumps(runs, indent=2))
        return 0
    for key in ("first_heartbeat_s", "first_ack_s", "first_param_s", "ready_s"):
        values = [r[key] for r in runs if r[key] is not None]
        missing = len(runs) - len(values)
        text = (f"median {statistics.median(values):6.2f} s, max {max(values):6.2f} s"
                if values else "never")
        print(f"{'cold' if args.cold else 'warm'} {key:<18} {text}" + (f" ({missing} runs never)" if missing else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
