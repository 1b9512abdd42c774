"""`skyloop run` records the flight (MCAP) with the MAVLink a client exchanged with it,
and `skyloop replay --resim` re-runs it exactly from the recorded inbound packets."""
import json
import subprocess
import sys
import threading

from mcap.reader import make_reader
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as v20

from sitl.testing import SitlClient
from tests.sitl.test_run import _heartbeats, _skyloop, _stop

M = mavutil.mavlink


def _packets(path, direction):
    from tools.logs.reader import FlightLog
    return FlightLog(path).packets(direction)


def test_run_records_client_session_and_resimulates_exactly(tmp_path):
    conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=255)
    port = conn.port.getsockname()[1]
    log = tmp_path / "session.mcap"
    proc = _skyloop(["--speedup", "5", "--duration", "40", "--no-default-outs",
                     "--out", f"udp:127.0.0.1:{port}", "--udp-in", "0", "--tcp", "0", "--wipe",
                     "--seed", "3", "--log", str(log)], tmp_path)
    stop = threading.Event()
    try:
        s = SitlClient(conn, server=None)
        s.wait_heartbeat(timeout=60)
        threading.Thread(target=_heartbeats, args=(conn, stop), daemon=True).start()   # as a GCS does
        s.set_mode("GUIDED")
        s.arm()
        s.takeoff(6)
        s.wait_altitude(6, tolerance=0.5, timeout=40)
        assert s.set_param("WPNAV_SPEED", 700) == 700
        s.set_mode("LAND")
        out, _ = proc.communicate(timeout=60)       # the run ends at --duration 40 s
    finally:
        stop.set()
        if proc.poll() is None:
            out = _stop(proc)
        conn.close()
    assert proc.returncode == 0, out
    assert "Traceback" not in out and "flight log" in out

    # read back with the mcap library itself: channels, schemas, raw MAVLink both ways
    with open(log, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = {c.topic: c for c in summary.channels.values()}
        counts = {summary.channels[cid].topic: n for cid, n in summary.statistics.channel_message_counts.items()}
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    for topic in ("/truth", "/estimator", "/control/setpoints", "/actuators", "/sensors/imu", "/battery",
                  "/events", "/mavlink/in", "/mavlink/out"):
        assert topic in topics and counts.get(topic, 0) > 0, topic
        assert summary.schemas[topics[topic].schema_id].data
    assert meta["skyloop"]["kind"] == "run" and meta["run"]["speedup"] == "5.0"
    assert int(meta["result"]["sim_time_us"]) >= 40_000_000

    inbound = _packets(log, "in")
    outbound = _packets(log, "out")
    parser = v20.MAVLink(None)
    parser.robust_parsing = True
    sent_types = {m.get_type() for p in inbound for m in (parser.parse_buffer(p.data) or [])}
    assert {"HEARTBEAT", "COMMAND_LONG", "PARAM_SET"} <= sent_types
    parser = v20.MAVLink(None)
    got_types = {m.get_type() for p in outbound for m in (parser.parse_buffer(p.data) or [])}
    assert {"HEARTBEAT", "COMMAND_ACK", "PARAM_VALUE", "GLOBAL_POSITION_INT"} <= got_types

    res = subprocess.run([sys.executable, "-m", "skyloop", "replay", str(log), "--resim", "--json"],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    result = json.loads(res.stdout)
    assert result["match"] is True, result
    assert result["compared"] >= 4000                 # 40 s of truth at 100 Hz
