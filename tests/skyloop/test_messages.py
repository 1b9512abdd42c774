"""What a new user reads when something is off: the message first and short, and saying
what is wrong -- a port already taken (and how to start a second vehicle), a file that is
not there or is a directory, an infinite speed-up -- plus the help of the flight tools,
a replay that draws no progress bar into a pipe, and a run that ends with its summary."""
from __future__ import annotations

import io
import socket
import subprocess
import sys
import time

import pytest

from tests.paths import ROOT, SQUARE
from tests.recordings import run_cli
from tools.logs.replay import Progress


def _free_instance() -> int:
    """An instance number whose UDP-in and TCP ports are free here (ports + 10 N)."""
    for n in range(150, 200):
        try:
            with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as t, \
                    socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as u:
                t.bind(("0.0.0.0", 5760 + 10 * n))
                u.bind(("0.0.0.0", 14555 + 10 * n))
            return n
        except OSError:
            continue
    pytest.skip("no free instance ports")


def test_a_second_run_on_the_same_ports_names_the_port_and_suggests_the_next_instance(tmp_path):
    n = _free_instance()
    args = ["run", "-I", str(n), "--no-default-outs", "--no-log", "--duration", "60"]
    first = subprocess.Popen([sys.executable, "-m", "skyloop", *args], cwd=tmp_path,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:            # until the first one has its TCP port
            with socket.socket() as probe:
                if probe.connect_ex(("127.0.0.1", 5760 + 10 * n)) == 0:
                    break
            time.sleep(0.2)
        second = run_cli(*args, cwd=tmp_path)
    finally:
        first.terminate()
        first.communicate(timeout=60)
    assert second.returncode == 2
    err = second.stderr
    assert f"TCP port {5760 + 10 * n} (--tcp) is already in use" in err and f"-I {n + 1}" in err
    assert "Traceback" not in err and "Errno" not in err


@pytest.mark.parametrize("args, first_line", [
    (["run", "--vehicle", "no/such/quad.toml"], "skyloop run: error: vehicle file no/such/quad.toml: no such file"),
    (["fly", "--mission", str(SQUARE), "--vehicle", "nothere.toml"], "vehicle file nothere.toml: no such file"),
    (["trim", "--vehicle", str(ROOT / "vehicles")], "is a directory, not a vehicle .toml file"),
    (["fly", "--mission", str(ROOT / "missions")], "is a directory, not a mission file"),
    (["run", "--speedup", "inf"], "'inf' is not a speed-up: for as fast as possible use 'max'"),
    (["run", "--seed", "x"], "skyloop run: error: argument --seed: expected a whole number >= 0"),
    (["fly"], "skyloop fly: error: the following arguments are required: --mission"),
])
def test_errors_say_what_is_wrong_first_in_a_line_or_two(args, first_line, tmp_path):
    proc = run_cli(*args, cwd=tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert first_line in lines[0] and len(lines) <= 2, proc.stderr
    assert "usage:" not in proc.stderr and "unknown vehicle" not in proc.stderr


def test_hover_hold_options_all_have_help():
    out = subprocess.run([sys.executable, "-m", "tools.flights.hover_hold", "--help"], capture_output=True,
                         text=True, cwd=ROOT, timeout=120).stdout
    lines = out[out.index("options:"):].splitlines()[1:]
    helped = {}
    for i, line in enumerate(lines):
        if line.startswith("  --"):
            flag, _, rest = line.strip().partition("  ")
            follows = i + 1 < len(lines) and lines[i + 1].startswith(" " * 10)
            helped[flag.split()[0]] = bool(rest.strip()) or follows
    assert set(helped) >= {"--vehicle", "--seeds", "--seconds", "--limit", "--param", "--json"}
    assert all(helped.values()), helped


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bar_only_on_a_terminal():
    pipe, tty = io.StringIO(), _Tty()
    for stream in (pipe, tty):
        bar = Progress(stream, 10.0)
        bar.update(5.0, 1.0, force=True)
        bar.done()
    assert pipe.getvalue() == "" and "\r[" in tty.getvalue() and "50.0%" in tty.getvalue()


def test_run_with_a_duration_ends_with_its_summary_line(tmp_path):
    proc = run_cli("run", "--duration", "2", "--speedup", "max", "--no-default-outs", "--udp-in", "0",
                   "--tcp", "0", "--no-log", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.strip().splitlines()[-1].startswith("skyloop: completed; ran 2.0 s of simulation in")
