"""MAVProxy (the real ``mavproxy.py``) flies the aerosonde: typed ``mode FBWA``, ``wp load``,
``mode AUTO``, ``arm throttle``; the plane takes off, flies the circuit, lands, disarms."""
from __future__ import annotations

import re
import time
from pathlib import Path

from sitl.testing import free_udp_port, sitl_server
from tests.sitl.test_mavproxy import SPEEDUP, MavProxy

CIRCUIT = Path(__file__).resolve().parents[2] / "missions" / "plane_circuit.waypoints"


def _until_accepted(mp: MavProxy, command: str, ack: str, timeout: float) -> int:
    """Type ``command`` until MAVProxy prints ``ack`` (refused while the EKF aligns)."""
    deadline = time.monotonic() + timeout
    while True:
        mark = len(mp.lines)
        mp.send(command)
        try:
            mp.since(mark, ack, 3)
            return mark
        except AssertionError:
            if time.monotonic() > deadline:
                raise


def test_mavproxy_plane_modes_and_auto_circuit(tmp_path):
    port = free_udp_port()
    mp = MavProxy(port, tmp_path)
    try:
        with sitl_server(port, vehicle="aerosonde", speedup=SPEEDUP) as sitl:
            ap = sitl.server.sim.autopilot
            mp.send("set param_ftp False")
            mp.expect("online system 1", 60)
            line = mp.expect(" parameters", 60)  # the plane's whole table
            assert int(re.search(r"Received (\d+)", line).group(1)) == len(sitl.server.store.names)
            # MAVProxy takes ArduPlane's mode names only from a FIXED_WING heartbeat
            mark = len(mp.lines)
            mp.send("mode FBWA")
            mp.since(mark, "AP: Mode FBWA", 20)
            assert ap.mode.name == "FBWA"

            mark = len(mp.lines)
            mp.send(f"wp load {CIRCUIT}")
            mp.since(mark, "Sent all 10 waypoints", 30)
            mp.since(mark, "MISSION_ACK: TYPE_MISSION: ACCEPTED", 10)
            assert ap.mission.count == 10

            mark = _until_accepted(mp, "mode AUTO", "DO_SET_MODE: ACCEPTED", 90)
            mp.since(mark, "AP: Mode AUTO", 10)
            mark = _until_accepted(mp, "arm throttle", "COMPONENT_ARM_DISARM: ACCEPTED", 90)
            # MAVProxy's "waypoint N" (MISSION_CURRENT, repeated at 1 Hz, so a packet lost
            # on the loaded machine only delays it) walks the circuit to the land item
            for seq in (2, 3, 4, 5, 6, 8, 9):
                mp.since(mark, f"waypoint {seq}", 240)
            mp.since(mark, "AP: Land complete", 120)
            mp.since(mark, "DISARMED", 120)
            assert not ap.armed and ap.landed
            assert sitl.server.stats["handler_errors"] == 0
    finally:
        mp.close()
