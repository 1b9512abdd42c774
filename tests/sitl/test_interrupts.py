"""Ctrl-C from the first instruction to the last: `skyloop run` and `skyloop fly` end with
exit status 130 and no traceback whenever SIGINT arrives -- during the imports, the
argument parsing, the kernel loading, the flight -- and leave no unfinished flight log
(finalised, or none when nothing was flown yet).  The same when a script started them as
background jobs (the shell starts those with SIGINT and SIGQUIT ignored)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from tools.logs.reader import FlightLog

RUN = ["run", "--no-default-outs", "--udp-in", "0", "--tcp", "0", "--seed", "2"]
HOVER = """QGC WPL 110
0\t1\t0\t16\t0\t0\t0\t0\t-35.363261\t149.165230\t584.000000\t1
1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t10.000000\t1
2\t0\t3\t19\t3000\t0\t0\t0\t-35.363261\t149.165230\t10.000000\t1
3\t0\t3\t21\t0\t0\t0\t0\t0\t0\t0\t1
"""                                       # a 50-minute hover: minutes of lockstep flying
SIGINT_BIT, SIGQUIT_BIT = 1 << (signal.SIGINT - 1), 1 << (signal.SIGQUIT - 1)
BACKGROUND = 'set +m; "$@" & pid=$!; echo "$pid"; wait "$pid"'    # a script's `cmd &`


def _ignored_mask(pid: int) -> int:
    with open(f"/proc/{pid}/status") as fh:
        return next(int(line.split()[1], 16) for line in fh if line.startswith("SigIgn:"))


def _start(args: list[str], cwd: Path, background: bool = False) -> tuple[subprocess.Popen, int]:
    cmd = [sys.executable, "-m", "skyloop", *args]
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    if not background:
        proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        return proc, proc.pid
    proc = subprocess.Popen(["bash", "-c", BACKGROUND, "job", *cmd], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return proc, int(proc.stdout.readline())


def _interrupt(args: list[str], cwd: Path, at_s: float, sig=signal.SIGINT, background: bool = False,
               after: str | None = None):
    """Start, wait ``at_s`` (or, with ``after``, until stderr has shown that text), send
    ``sig``: (exit status, SigIgn mask just before, stdout, stderr)."""
    proc, pid = _start(args, cwd, background)
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(iter(proc.stderr.readline, "")), daemon=True)
    reader.start()
    deadline = time.monotonic() + (at_s if after is None else 120.0)
    while time.monotonic() < deadline and (after is None or not any(after in ln for ln in lines)):
        time.sleep(0.02)
    assert proc.poll() is None, f"ended before the signal: {proc.communicate()}"
    mask = _ignored_mask(pid)
    os.kill(pid, sig)
    out = proc.stdout.read()
    proc.wait(timeout=90)
    reader.join(timeout=30)
    return proc.returncode, mask, out, "".join(lines)


def _check_logs(cwd: Path, err: str, ended: str) -> list[Path]:
    """No unfinished log: each one is complete and says how the flight ended."""
    logs = sorted((cwd / "flights").glob("*.mcap")) if (cwd / "flights").is_dir() else []
    for path in logs:
        log = FlightLog(path)
        assert not log.truncated and not log.warnings, (path, log.warnings)
        assert log.metadata["result"]["ended"] == ended
    if not logs and "flight log" in err:
        assert "no flight log" in err, err
    return logs


@pytest.mark.parametrize("command", ["run", "fly"])
@pytest.mark.parametrize("at_s", [0.5, 1.0, 2.0, 3.0, 5.0])
def test_sigint_at_any_moment_exits_130_without_traceback(command, at_s, tmp_path):
    (tmp_path / "hover.waypoints").write_text(HOVER)
    args = RUN if command == "run" else ["fly", "--mission", "hover.waypoints", "--timeout", "4000"]
    status, mask, _, err = _interrupt(args, tmp_path, at_s)
    assert status == 130, err
    assert "Traceback" not in err and "Exception ignored" not in err, err
    assert mask & (SIGINT_BIT | SIGQUIT_BIT) == 0
    logs = _check_logs(tmp_path, err, "interrupted: SIGINT")
    if "ready after" in err or "written" in err:            # it was flying: there is a log
        assert len(logs) == 1, err


def test_a_background_job_of_a_script_still_stops_on_sigint(tmp_path):
    """`skyloop run &` in a script starts with SIGINT and SIGQUIT ignored (SigIgn); the
    command takes them back, so `kill -INT` ends it like Ctrl-C."""
    status, mask, _, err = _interrupt(RUN, tmp_path, 0.0, background=True, after="ready after")
    assert mask & (SIGINT_BIT | SIGQUIT_BIT) == 0
    assert status == 130, err
    assert len(_check_logs(tmp_path, err, "interrupted: SIGINT")) == 1


@pytest.mark.parametrize("sig", [signal.SIGQUIT, signal.SIGTERM])
def test_sigquit_and_sigterm_finalise_the_log_too(sig, tmp_path):
    status, _, _, err = _interrupt(RUN, tmp_path, 0.0, sig=sig, after="ready after")
    assert status == 128 + sig, err
    assert "Traceback" not in err
    assert len(_check_logs(tmp_path, err, f"interrupted: {signal.Signals(sig).name}")) == 1


def test_sigint_while_the_kernels_compile_ends_quietly_and_leaves_no_worker(tmp_path):
    """A first run (empty numba cache): Ctrl-C while the kernels compile in the worker
    processes ends everything at once."""
    cache = tmp_path / "numba-cache"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "skyloop", *RUN], cwd=tmp_path, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(6.0)
    proc.send_signal(signal.SIGINT)
    t0 = time.monotonic()
    _, err = proc.communicate(timeout=90)
    assert proc.returncode == 130, err
    assert time.monotonic() - t0 < 10.0
    assert "compiling the numba kernels (first run" in err
    assert "Traceback" not in err and "Exception ignored" not in err, err
    _check_logs(tmp_path, err, "interrupted: SIGINT")
    time.sleep(0.5)
    stray = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            if str(cache).encode() in Path(f"/proc/{pid}/environ").read_bytes():
                stray.append(pid)
        except OSError:
            pass
    assert stray == []
