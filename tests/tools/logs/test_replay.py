"""`skyloop replay` to a real UDP listener (bytes, order, timing at --speed 1 and 10),
answers to a ground station's commands, `--resim`, and the .tlog export."""
from __future__ import annotations

import json
import signal
import socket
import struct
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from tests.paths import ROOT, SQUARE
from tests.recordings import run_cli
from tools.logs.reader import FlightLog
from tools.logs.replay import ReplayWindow, select_packets
from tools.logs.resim import compare_truth, recording_config, resimulate_fly

SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)      # Linux value
TIMING_TOLERANCE_S = 0.010
OUTLIERS = 0.02


def _listener() -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)    # kernel receive time stamps
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 21)
    sock.settimeout(0.2)
    return sock


def _receive(sock: socket.socket, proc: subprocess.Popen) -> list[tuple[float, bytes]]:
    got = []
    while True:
        try:
            data, anc, _, _ = sock.recvmsg(65535, 64)
        except socket.timeout:
            if proc.poll() is not None:
                return got
            continue
        stamp = time.time()
        for level, kind, raw in anc:
            if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS:
                sec, nsec = struct.unpack("qq", raw[:16])
                stamp = sec + nsec * 1e-9
        got.append((stamp, data))


@pytest.mark.parametrize("speed,start,end", [(1.0, 30.0, 33.0), (10.0, 10.0, 40.0)])
def test_replay_sends_the_same_packets_with_the_recorded_timing(square_log, speed, start, end):
    expected = select_packets(FlightLog(square_log), ReplayWindow(start, end))
    sock = _listener()
    port = sock.getsockname()[1]
    proc = subprocess.Popen([sys.executable, "-m", "skyloop", "replay", str(square_log), "--out",
                             f"udp:127.0.0.1:{port}", "--speed", str(speed), "--start", str(start),
                             "--end", str(end)], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    got = _receive(sock, proc)
    _, err = proc.communicate(timeout=30)
    sock.close()
    assert proc.returncode == 0, err
    assert [d for _, d in got] == [p.data for p in expected]              # same bytes, same order
    arrival = np.array([t for t, _ in got]) - got[0][0]
    recorded = np.array([p.t_us for p in expected], dtype=float) * 1e-6
    wanted = (recorded - recorded[0]) / speed
    for miss in (np.abs(np.diff(arrival) - np.diff(wanted)), np.abs(arrival - wanted)):
        assert np.median(miss) < 0.1 * TIMING_TOLERANCE_S
        # within 10 ms; on a loaded machine the scheduler may wake the sender late once in a
        # while (measured: up to ~50 ms at load 3.6 on 2 CPUs): allowed for 2 % of packets
        assert np.mean(miss > TIMING_TOLERANCE_S) <= OUTLIERS and miss.max() < 5 * TIMING_TOLERANCE_S
    assert abs(arrival[-1] - (end - start) / speed) < 0.6 / speed + TIMING_TOLERANCE_S
    assert f"replayed {len(expected)} packets" in err
    assert "\r" not in err and "%" not in err           # stderr is a pipe here: no progress bar drawn
    msgs = [m.get_type() for m in mavlink.MAVLink(None).parse_buffer(b"".join(d for _, d in got))]
    assert "HEARTBEAT" in msgs and "ATTITUDE" in msgs


def test_replay_answers_ground_station_commands_with_a_statustext(square_log):
    gcs_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs_sock.bind(("127.0.0.1", 0))
    port = gcs_sock.getsockname()[1]
    gcs_sock.close()
    gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255, source_component=190)
    proc = subprocess.Popen([sys.executable, "-m", "skyloop", "replay", str(square_log), "--out",
                             f"udp:127.0.0.1:{port}", "--speed", "4"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert gcs.wait_heartbeat(timeout=30) is not None
        gcs.mav.command_long_send(1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        ack = text = None
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and (ack is None or text is None):
            m = gcs.recv_match(type=["COMMAND_ACK", "STATUSTEXT"], blocking=True, timeout=1)
            if m is not None and m.get_type() == "COMMAND_ACK":
                ack = m
            elif m is not None and "replay" in m.text:
                text = m
        assert ack is not None and ack.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM
        assert ack.result == mavlink.MAV_RESULT_DENIED
        assert text is not None and "recorded flight" in text.text
    finally:
        proc.kill()
        proc.communicate(timeout=10)
        gcs.close()


def test_replay_loop_repeats_until_interrupted(square_log):
    expected = [p.data for p in select_packets(FlightLog(square_log), ReplayWindow(20.0, 21.0))]
    sock = _listener()
    proc = subprocess.Popen([sys.executable, "-m", "skyloop", "replay", str(square_log), "--out",
                             f"udp:127.0.0.1:{sock.getsockname()[1]}", "--start", "20", "--end", "21",
                             "--speed", "10", "--loop"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    # drain the progress bar as it comes: a child writing into a full pipe nobody reads
    # blocks (on a loaded machine the loop can repeat long enough to fill it)
    err_parts: list[str] = []
    drain = threading.Thread(target=lambda: err_parts.append(proc.stderr.read()), daemon=True)
    drain.start()
    got = []
    deadline = time.monotonic() + 30
    while len(got) < 3 * len(expected) and time.monotonic() < deadline:
        try:
            got.append(sock.recv(65535))
        except socket.timeout:
            pass
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=30)
    drain.join(timeout=10)
    err = "".join(err_parts)
    sock.close()
    assert got[:3 * len(expected)] == expected * 3
    assert proc.returncode == 130 and "Traceback" not in err


def test_resim_of_a_recorded_fly_matches_exactly(tmp_path):
    path = tmp_path / "fly.mcap"
    fly = run_cli("fly", "--mission", str(SQUARE), "--seed", "7", "--log", str(path), "--json")
    assert fly.returncode == 0, fly.stderr
    proc = run_cli("replay", str(path), "--resim", "--json")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert result["match"] and result["compared"] == result["recorded"] == result["produced"]
    assert result["compared"] > 5000 and result["max_position_error_m"] == 0.0


def test_resim_comparison_finds_a_different_flight(square_log):
    log = FlightLog(square_log)
    cfg = recording_config(log)
    cfg["sim_config"]["seed"] += 1                       # another noise realisation
    truth = log.table("/truth")
    result = compare_truth(truth, resimulate_fly(cfg))
    assert not result.match
    # both wait on the ground for the filter to align (the same truth); the flights part
    # within seconds of the motors starting
    moved = np.abs(truth["position_ned_m"] - truth["position_ned_m"][0]).max(axis=1) > 0.01
    t_takeoff_s = truth["t_us"][np.argmax(moved)] * 1e-6
    assert result.first_mismatch_s is not None and result.first_mismatch_s < t_takeoff_s + 5.0
    assert result.max_position_error_m > 0.01
    assert "does NOT match" in result.describe()
    same = compare_truth(log.table("/truth"), [log.table("/truth")[:100], log.table("/truth")[100:]])
    assert same.match


def test_tlog_export_reads_back_with_mavutil(square_log, tmp_path):
    out = tmp_path / "flight.tlog"
    proc = run_cli("export", str(square_log), "--tlog", str(out), "--csv", str(tmp_path / "csv"))
    assert proc.returncode == 0, proc.stderr
    log = FlightLog(square_log)
    recorded = mavlink.MAVLink(None).parse_buffer(b"".join(p.data for p in log.packets("out")))
    conn = mavutil.mavlink_connection(str(out))
    back = []
    while (m := conn.recv_match()) is not None:
        back.append(m)
    assert [m.get_type() for m in back] == [m.get_type() for m in recorded]
    assert [m.get_msgbuf() for m in back] == [m.get_msgbuf() for m in recorded]
    stamps = np.array([m._timestamp for m in back])
    sim = np.array([p.t_us for p in log.packets("out")]) * 1e-6
    assert np.allclose(stamps - stamps[0], sim - sim[0], atol=1e-6)
    truth_csv = (tmp_path / "csv" / "truth.csv").read_text().splitlines()
    assert truth_csv[0].startswith("t_us,position_ned_m[0],position_ned_m[1],position_ned_m[2]")
    assert len(truth_csv) == 1 + len(log.table("/truth"))
    assert (tmp_path / "csv" / "events.csv").exists() and (tmp_path / "csv" / "mavlink_out.csv").exists()
