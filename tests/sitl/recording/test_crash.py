"""Crash safety: SIGKILL (of the loop, and of loop and writer together), SIGTERM,
a disk that fills up mid-flight, unwritable paths at start."""
from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from tests.paths import ROOT
from tests.recordings import run_cli
from tools.logs.reader import FlightLog

KILL_AT_S = 20.23                 # between two batch boundaries
# a flight that records until SIGKILL arrives from inside the loop at a known sim time
KILL_SCRIPT = r"""
import os, signal, sys
from autopilot import Mode
from sitl.recording import Recorder
from sitl.simulation import SimConfig, Simulation
path, kill_us, group = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "group"
sim = Simulation(SimConfig(seed=4))
rec = Recorder.to_file(path, telemetry=True)
rec.attach(sim)
def killer(s):
    if s.time_us >= kill_us:
        if group:
            os.killpg(0, signal.SIGKILL)       # loop and writer process at once
        os.kill(os.getpid(), signal.SIGKILL)
sim.observe(killer, 10_000)
sim.wait_ready(60.0)
sim.autopilot.set_mode(Mode.GUIDED)
sim.autopilot.arm()
sim.autopilot.takeoff(10.0)
sim.run_for(120.0)
print("not killed")
"""
HOVER_MISSION = """QGC WPL 110
0\t1\t0\t16\t0\t0\t0\t0\t-35.363261\t149.165230\t584.000000\t1
1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t10.000000\t1
2\t0\t3\t19\t600\t0\t0\t0\t-35.363261\t149.165230\t10.000000\t1
3\t0\t3\t21\t0\t0\t0\t0\t0\t0\t0\t1
"""


def _killed_recording(tmp_path: Path, mode: str) -> Path:
    path = tmp_path / f"killed-{mode}.mcap"
    proc = subprocess.run([sys.executable, "-c", KILL_SCRIPT, str(path), str(int(KILL_AT_S * 1e6)), mode],
                          cwd=ROOT, capture_output=True, text=True, timeout=120, start_new_session=True)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    assert "not killed" not in proc.stdout
    deadline = time.monotonic() + 20
    while mode == "loop" and FlightLog(path).truncated and time.monotonic() < deadline:
        time.sleep(0.1)                          # the orphaned writer finalises the file
    return path


def test_sigkill_of_loop_and_writer_leaves_a_readable_file_short_of_1s(tmp_path):
    path = _killed_recording(tmp_path, "group")
    log = FlightLog(path)
    assert log.truncated and log.warnings and "cut short" in log.warnings[0]
    t_end = log.table("/truth")["t_us"][-1] * 1e-6
    assert KILL_AT_S - 1.0 <= t_end <= KILL_AT_S
    info = run_cli("info", str(path))
    assert info.returncode == 0, info.stderr
    assert "TRUNCATED" in info.stdout and "Traceback" not in info.stderr + info.stdout
    out = tmp_path / "plots"
    plot = run_cli("plot", str(path), "--out", str(out))
    assert plot.returncode == 0, plot.stderr
    assert "cut short" in plot.stderr and "Traceback" not in plot.stderr
    pngs = sorted(out.glob("*.png"))
    assert len(pngs) == 10 and all(imread(p).std() > 0 for p in pngs)


def test_sigkill_of_the_loop_only_the_writer_finalises_everything_handed_over(tmp_path):
    path = _killed_recording(tmp_path, "loop")
    log = FlightLog(path)
    assert not log.truncated
    assert log.metadata["skyloop"]["kind"] == "fly"
    t_end = log.table("/truth")["t_us"][-1] * 1e-6
    assert KILL_AT_S - 0.5 <= t_end <= KILL_AT_S


def test_sigterm_finalises_the_file(tmp_path):
    mission = tmp_path / "hover.waypoints"
    mission.write_text(HOVER_MISSION)
    path = tmp_path / "term.mcap"
    proc = subprocess.Popen([sys.executable, "-m", "skyloop", "fly", "--mission", str(mission), "--log", str(path)],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and (not path.exists() or path.stat().st_size < 300_000):
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "Traceback" not in err
    log = FlightLog(path)
    assert not log.truncated
    assert log.metadata["result"]["ended"] == "interrupted: SIGTERM"
    assert log.duration_s > 3.0


def test_disk_full_mid_flight_warns_loudly_and_the_flight_goes_on(tmp_path):
    path = tmp_path / "full.mcap"
    limit = 400_000

    def small_disk():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)          # EFBIG instead of a signal
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    proc = run_cli("fly", "--mission", str(ROOT / "missions" / "square.waypoints"), "--log", str(path),
                   "--json", preexec_fn=small_disk)
    assert proc.returncode == 0, proc.stderr
    assert '"ok": true' in proc.stdout                          # the flight completed
    assert "write failed" in proc.stderr and "incomplete" in proc.stderr
    assert "Traceback" not in proc.stderr
    log = FlightLog(path)
    assert log.truncated and 1.0 < log.duration_s < 30.0         # ~90 kB per sim second
    assert path.stat().st_size <= limit


@pytest.mark.parametrize("target", ["/dev/full", "{tmp}/file/inside-a-file.mcap"])
def test_unwritable_log_is_a_clear_error_at_start(tmp_path, target):
    (tmp_path / "file").write_text("not a directory")
    proc = run_cli("fly", "--mission", str(ROOT / "missions" / "square.waypoints"), "--log",
                   target.format(tmp=tmp_path))
    assert proc.returncode == 2
    assert "cannot" in proc.stderr and "flight log" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert proc.stdout == ""


def test_truncated_at_any_byte_reads_what_is_complete(square_log, tmp_path):
    data = square_log.read_bytes()
    full = FlightLog(square_log).table("/truth")
    last = -1
    for frac in np.linspace(0.05, 0.999, 9):
        cut = tmp_path / "cut.mcap"
        cut.write_bytes(data[:int(len(data) * frac)])
        log = FlightLog(cut)
        truth = log.table("/truth")
        assert log.truncated
        assert np.array_equal(truth, full[:len(truth)])          # a prefix, nothing invented
        assert len(truth) >= last
        last = len(truth)
    assert last > 0.9 * len(full)
    os.remove(tmp_path / "cut.mcap")


def test_program_ending_without_close_exits_and_leaves_a_complete_file(tmp_path):
    path = tmp_path / "unclosed.mcap"
    script = ("from sitl.recording import Recorder\nfrom sitl.simulation import SimConfig, Simulation\n"
              f"sim = Simulation(SimConfig(seed=4))\nrec = Recorder.to_file({str(path)!r})\n"
              "rec.attach(sim)\nsim.run_for(3.23)\n")
    proc = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    log = FlightLog(path)
    assert not log.truncated and log.table("/truth")["t_us"][-1] == 3_230_000     # nothing lost
    assert log.metadata["result"]["ended"] == "program exit without close"
