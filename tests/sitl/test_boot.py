"""The booting vehicle (sitl.mavlink.boot): from its first HEARTBEAT it answers every
command with TEMPORARILY_REJECTED and a STATUSTEXT, and serves its parameters; and a
first run of `skyloop run` (empty numba cache) says what it is doing, answers from the
first heartbeat, and gets ready."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from pymavlink import mavutil

from autopilot.params import ParameterTable
from sitl.mavlink.boot import BootBeacon
from sitl.mavlink.links import LinkSet, UdpOutLink
from sitl.mavlink.params import ParamStore
from sitl.sim_params import LINK_PARAMS, SIM_PARAMS
from tools.logs.reader import FlightLog

M = mavutil.mavlink
TEMP = M.MAV_RESULT_TEMPORARILY_REJECTED


@pytest.fixture
def booting():
    conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=255, dialect="ardupilotmega")
    port = conn.port.getsockname()[1]
    table = ParameterTable.for_vehicle("quad-x", extra=LINK_PARAMS + SIM_PARAMS)
    table.set("WPNAV_SPEED", 750.0)
    store = ParamStore(table, None, "quad-x")
    links = LinkSet([UdpOutLink("127.0.0.1", port)])
    beacon = BootBeacon(links, 1, M.MAV_TYPE_QUADROTOR, store).start()
    hb = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=5)
    assert hb is not None and hb.system_status == M.MAV_STATE_BOOT
    assert (hb.type, hb.autopilot) == (M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_ARDUPILOTMEGA)
    yield conn, beacon, store
    beacon.stop()
    links.close()
    conn.close()


def _recv(conn, kind, timeout=3.0, condition=lambda m: True):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        msg = conn.recv_match(type=kind, blocking=True, timeout=0.2)
        if msg is not None and condition(msg):
            return msg
    return None


def _answer(conn, command, timeout=3.0):
    """The COMMAND_ACK for ``command`` and the STATUSTEXTs that came with it."""
    ack, texts, end = None, [], time.monotonic() + timeout
    while ack is None and time.monotonic() < end:
        msg = conn.recv_match(type=["COMMAND_ACK", "STATUSTEXT"], blocking=True, timeout=0.2)
        if msg is not None and msg.get_type() == "STATUSTEXT":
            texts.append(msg.text)
        elif msg is not None and msg.command == command:
            ack = msg
    return ack, texts


@pytest.mark.parametrize("command, params, text", [
    (M.MAV_CMD_COMPONENT_ARM_DISARM, (1,), "PreArm: System not initialised"),
    (M.MAV_CMD_DO_SET_MODE, (M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4), "System not initialised"),
    (M.MAV_CMD_REQUEST_MESSAGE, (M.MAVLINK_MSG_ID_AUTOPILOT_VERSION,), "System not initialised"),
    (M.MAV_CMD_NAV_TAKEOFF, (0, 0, 0, 0, 0, 0, 10), "System not initialised"),
])
def test_commands_while_booting_are_temporarily_rejected_with_a_reason(booting, command, params, text):
    conn, beacon, _ = booting
    p = list(params) + [0.0] * (7 - len(params))
    conn.mav.command_long_send(1, 1, command, 0, *p)
    ack, texts = _answer(conn, command)
    assert ack is not None and ack.result == TEMP
    assert (ack.target_system, ack.target_component) == (255, 0)
    assert texts == [text]
    conn.mav.command_int_send(1, 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, command, 0, 0, *p[:4],
                              0, 0, p[6])
    ack, texts = _answer(conn, command)
    assert ack is not None and ack.result == TEMP and texts == [text]
    assert beacon.answered == 2


def test_set_mode_message_is_acked_with_its_message_id_and_other_vehicles_are_left_alone(booting):
    conn, beacon, _ = booting
    conn.mav.command_long_send(7, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)  # not us
    conn.mav.set_mode_send(1, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4)
    ack = _recv(conn, "COMMAND_ACK")
    assert ack is not None and (ack.command, ack.result) == (M.MAVLINK_MSG_ID_SET_MODE, TEMP)
    assert _recv(conn, "COMMAND_ACK", timeout=0.5) is None
    assert beacon.answered == 1


def test_parameters_are_served_while_booting_and_not_changed(booting):
    conn, _, store = booting
    conn.mav.param_request_read_send(1, 1, b"WPNAV_SPEED", -1)
    value = _recv(conn, "PARAM_VALUE", condition=lambda m: m.param_id == "WPNAV_SPEED")
    assert value is not None and value.param_value == 750.0
    assert value.param_count == len(store.names)
    conn.mav.param_request_list_send(1, 1)
    seen, end = set(), time.monotonic() + 10
    while len(seen) < len(store.names) and time.monotonic() < end:
        msg = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.2)
        if msg is not None:
            seen.add(msg.param_index)
    assert seen == set(range(len(store.names)))
    conn.mav.param_set_send(1, 1, b"WPNAV_SPEED", 300.0, M.MAV_PARAM_TYPE_REAL32)
    echo = _recv(conn, "PARAM_VALUE", condition=lambda m: m.param_id == "WPNAV_SPEED")
    assert echo is not None and echo.param_value == 750.0          # refused: the value stays
    assert store.table["WPNAV_SPEED"] == 750.0


def test_a_first_run_says_what_it_does_answers_from_its_first_heartbeat_and_gets_ready(tmp_path):
    """`skyloop run` with an empty numba cache, as on a fresh install: every command sent
    from the first HEARTBEAT on is answered (TEMPORARILY_REJECTED while booting), the
    parameter list arrives whole across the hand-over from the boot beacon to the loop,
    GUIDED is accepted in the end; Ctrl-C then leaves a finished log."""
    conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=255, dialect="ardupilotmega")
    port = conn.port.getsockname()[1]
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"), PYTHONUNBUFFERED="1")
    t0 = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-m", "skyloop", "run", "--no-default-outs", "--out",
                             f"udp:127.0.0.1:{port}", "--udp-in", "0", "--tcp", "0", "--seed", "1"],
                            cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        hb = _recv(conn, "HEARTBEAT", timeout=30)
        assert hb is not None and hb.system_status == M.MAV_STATE_BOOT
        first_hb_s = time.monotonic() - t0
        conn.mav.param_request_list_send(1, 1)
        params, results, unanswered, accepted, count = set(), [], 0, None, -1
        end = time.monotonic() + 400
        while accepted is None and time.monotonic() < end:
            sent = time.monotonic()
            conn.mav.command_long_send(1, 1, M.MAV_CMD_DO_SET_MODE, 0, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                                       4, 0, 0, 0, 0, 0)
            ack = None
            while ack is None and time.monotonic() - sent < 1.0:
                msg = conn.recv_match(type=["COMMAND_ACK", "PARAM_VALUE"], blocking=True, timeout=0.1)
                if msg is not None and msg.get_type() == "PARAM_VALUE":
                    params.add(msg.param_index)
                    count = msg.param_count
                elif msg is not None:
                    ack = msg
            if ack is None:
                unanswered += 1
                continue
            results.append(ack.result)
            if ack.result == M.MAV_RESULT_ACCEPTED:
                accepted = time.monotonic() - t0
        assert accepted is not None, f"GUIDED never accepted: {results}"
        assert results[0] == TEMP and set(results[:-1]) <= {TEMP, M.MAV_RESULT_FAILED}
        assert unanswered <= 1                  # the one in flight while the loop took over
        assert params == set(range(count))
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
        conn.close()
    assert proc.returncode == 130, err
    assert "compiling the numba kernels (first run" in err and "ready after" in err, err
    assert "Traceback" not in err
    log = FlightLog(next((tmp_path / "flights").glob("*.mcap")))
    assert not log.truncated and log.metadata["result"]["ended"] == "interrupted: SIGINT"
    print(f"first heartbeat {first_hb_s:.2f} s, GUIDED accepted {accepted:.1f} s")


PARALLEL = """
import numpy as np
from sitl.simulation import SimConfig, Simulation
from sitl.warmup import KERNELS, compile_kernels, kernels_cold
from skyloop.kernel_cache import on_disk
assert kernels_cold()
sim = Simulation(SimConfig(seed=6))
codes = compile_kernels(sim, parallel=True)
assert codes == [0, 0], codes
assert sim.time_us == 0 and all(on_disk(k) for k in KERNELS[:2])
twin = Simulation(SimConfig(seed=6))
for s in (sim, twin):
    s.run_for(2.0)
assert np.array_equal(sim.aircraft.x, twin.aircraft.x) and np.array_equal(sim.autopilot.st, twin.autopilot.st)
print("PARALLEL OK")
"""


def test_kernels_compiled_by_the_parallel_workers_leave_the_flight_unchanged(tmp_path):
    """A first run's two compile workers (forced on, whatever the load): both finish, the
    kernels are in the cache, and the simulation they were forked from flies exactly as a
    twin that never saw them."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"))
    proc = subprocess.run([sys.executable, "-c", PARALLEL], cwd=tmp_path, env=env, capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0 and "PARALLEL OK" in proc.stdout, proc.stderr[-2000:]
