"""MAVProxy (the real ``mavproxy.py`` from PyPI) flies a QGC WPL mission against the SITL.

MAVProxy runs as a subprocess listening with ``--master=udpin:127.0.0.1:PORT``; the SITL's
UDP-out link sends to that port (as ArduPilot SITL's ``--out``), and the commands a user
would type are piped to its stdin, which stays open until the end (EOF makes MAVProxy
exit).  Its stdout is read in a thread; every wait has a wall-clock timeout.
"""
from __future__ import annotations

import os
import queue
import re
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from sitl.testing import free_udp_port, sitl_server
from tests.paths import SQUARE

SPEEDUP = 10.0                  # MAVProxy (pure Python) keeps up with the telemetry at 10x


def mavproxy_command() -> list[str]:
    """The ``mavproxy.py`` script installed beside this interpreter (the same venv)."""
    script = Path(sys.executable).with_name("mavproxy.py")
    if script.is_file():
        return [sys.executable, str(script)]
    found = shutil.which("mavproxy.py")
    if found is None:
        pytest.fail("mavproxy.py not found: install the test extra (pip install -e '.[test]')")
    return [found]


class MavProxy:
    """A running MAVProxy with its stdout collected line by line."""

    def __init__(self, port: int, cwd: Path) -> None:
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self.proc = subprocess.Popen(
            [*mavproxy_command(), f"--master=udpin:127.0.0.1:{port}", "--no-state"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            env=env, cwd=cwd, bufsize=1)
        self.lines: list[str] = []
        self._new: queue.Queue[str] = queue.Queue()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            line = line.rstrip("\n")
            self.lines.append(line)
            self._new.put(line)

    def send(self, command: str) -> None:
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def expect(self, text: str, timeout: float) -> str:
        """Wait for an output line containing ``text`` (lines already seen count)."""
        end = time.monotonic() + timeout
        seen = 0
        while True:
            for line in self.lines[seen:]:
                if text in line:
                    return line
            seen = len(self.lines)
            left = end - time.monotonic()
            if left <= 0 or self.proc.poll() is not None and self._new.empty():
                raise AssertionError(f"MAVProxy did not print {text!r} within {timeout} s; output:\n"
                                     + "\n".join(self.lines[-60:]))
            try:
                self._new.get(timeout=min(left, 0.2))
            except queue.Empty:
                pass

    def since(self, mark: int, text: str, timeout: float) -> str:
        """Like expect, but only lines printed after line number ``mark``."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for line in self.lines[mark:]:
                if text in line:
                    return line
            time.sleep(0.05)
        raise AssertionError(f"MAVProxy did not print {text!r} within {timeout} s; output:\n"
                             + "\n".join(self.lines[mark:][-60:]))

    def close(self) -> int:
        if self.proc.poll() is None:
            try:
                self.proc.stdin.close()         # EOF: MAVProxy unloads its modules and exits
            except OSError:
                pass
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5)
        self._reader.join(timeout=5)
        return self.proc.returncode


def test_mavproxy_guided_takeoff_then_auto_mission(tmp_path):
    port = free_udp_port()
    mp = MavProxy(port, tmp_path)
    try:
        with sitl_server(port, speedup=SPEEDUP) as sitl:
            ap = sitl.server.sim.autopilot
            mp.send("set param_ftp False")      # as the issue scripts it; without it the FTP NAK makes MAVProxy fall back (below)
            mp.expect("online system 1", 30)
            line = mp.expect(" parameters", 60)  # "Received N parameters": the whole list came
            assert re.search(r"Received (\d+) parameters", line), line
            assert int(re.search(r"Received (\d+)", line).group(1)) == len(sitl.server.store.names)

            # GUIDED needs a position estimate: refused (as ArduCopter refuses it) until the
            # EKF has aligned and uses the GPS, ~30 s of vehicle time after boot
            deadline = time.monotonic() + 60
            while True:
                mark = len(mp.lines)
                mp.send("mode GUIDED")
                try:
                    mp.since(mark, "DO_SET_MODE: ACCEPTED", 3)
                    break
                except AssertionError:
                    if time.monotonic() > deadline:
                        raise
            mp.since(mark, "AP: Mode GUIDED", 10)

            # pre-arm checks need the EKF aligned with GPS; MAVProxy prints the refusals
            deadline = time.monotonic() + 60
            while not ap.armed:
                mark = len(mp.lines)
                mp.send("arm throttle")
                try:
                    mp.since(mark, "COMPONENT_ARM_DISARM: ACCEPTED", 3)
                except AssertionError:
                    if time.monotonic() > deadline:
                        raise
            mp.send("takeoff 10")               # at once: auto-disarm follows DISARM_DELAY on the ground
            mp.since(mark, "NAV_TAKEOFF: ACCEPTED", 15)
            mp.since(mark, "AP: Takeoff complete", 60)
            assert abs(ap.altitude_above_home_m - 10.0) < 1.0

            mark = len(mp.lines)
            mp.send(f"wp load {SQUARE}")
            mp.since(mark, "Sent all 7 waypoints", 30)
            mp.since(mark, "MISSION_ACK: TYPE_MISSION: ACCEPTED", 10)
            assert ap.mission.count == 7

            mark = len(mp.lines)
            mp.send("mode AUTO")
            mp.since(mark, "AP: Mode AUTO", 30)
            for seq in range(1, 6):
                mp.since(mark, f"AP: Reached command #{seq}", 90)
            mp.since(mark, "DISARMED", 120)     # item 6 is RTL: land at home and disarm
            assert not ap.armed
            north, east, _ = sitl.server.sim.aircraft.position_ned
            assert (north ** 2 + east ** 2) ** 0.5 < 2.0
            assert sitl.server.stats["handler_errors"] == 0
            # the disabled fence reads healthy in SYS_STATUS (MAVProxy says "fence breach" otherwise)
            assert not [line for line in mp.lines if "fence breach" in line]
    finally:
        mp.close()


def test_mavproxy_default_param_ftp_falls_back_at_once(tmp_path):
    """With MAVProxy's default ``param_ftp`` on it asks for @PARAM/param.pck over MAVLink
    FTP first; the vehicle NAKs (FileNotFound), so MAVProxy falls back to PARAM_REQUEST_LIST
    straight away instead of retrying for seconds."""
    port = free_udp_port()
    mp = MavProxy(port, tmp_path)
    try:
        with sitl_server(port, speedup=1.0) as sitl:
            mp.expect("online system 1", 30)
            t0 = time.monotonic()
            line = mp.expect(" parameters", 30)
            took = time.monotonic() - t0
            assert int(re.search(r"Received (\d+) parameters", line).group(1)) == \
                len(sitl.server.store.names)
            # measured: 2.0 s with the NAK, 12.1 s ("FTP: request timed out") when ignored
            assert took < 6.0, f"parameters took {took:.1f} s"
            assert not [ln for ln in mp.lines if "FTP: request timed out" in ln]
            assert sitl.server.stats["handler_errors"] == 0
    finally:
        mp.close()
