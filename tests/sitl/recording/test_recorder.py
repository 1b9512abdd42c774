"""The recording read back with the `mcap` library: channels, schemas, counts, values,
MAVLink parsed with pymavlink, chunk layout and indexes, determinism."""
from __future__ import annotations

import io
import struct

import lz4.frame
import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.records import Chunk, MessageIndex
from mcap.stream_reader import StreamReader
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.fly import fly
from sitl.missionfile import load_mission
from sitl.recording import Recorder
from sitl.recording.foxglove_json import ned_to_geodetic_nb
from sitl.recording.mcapwriter import Batch, McapWriter
from sitl.recording.structs import Struct, dtype_from_msgdef, f64, i64
from sitl.simulation import SimConfig
from tests.paths import SQUARE
from tools.logs.reader import FlightLog
from vehicles.geodesy import DEFAULT_HOME, ned_to_geodetic

STATE_TOPICS = ("/truth", "/estimator", "/control/setpoints", "/actuators", "/sensors/imu")
ALL_TOPICS = STATE_TOPICS + (
    "/sensors/baro", "/sensors/mag", "/sensors/gps", "/battery", "/wind", "/autopilot/status",
    "/map/location", "/tf", "/estimator/pose", "/log", "/events", "/params", "/mission",
    "/autopilot/origin", "/mavlink/out", "/mavlink/in")
FOXGLOVE = {"/map/location": "foxglove.LocationFix", "/tf": "foxglove.FrameTransforms",
            "/estimator/pose": "foxglove.PoseInFrame", "/log": "foxglove.Log"}


def read_all(path):
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        msgs = [(ch.topic, sch, m) for sch, ch, m in reader.iter_messages(log_time_order=True)]
    return summary, msgs


def test_every_channel_with_schema_and_counts_of_the_loop(scripted):
    summary, msgs = read_all(scripted.path)
    topics = {c.topic: c for c in summary.channels.values()}
    assert set(ALL_TOPICS) <= set(topics)
    for topic, ch in topics.items():
        schema = summary.schemas[ch.schema_id]
        assert schema.name and schema.data, topic
        assert (schema.encoding, ch.message_encoding) in (("ros1msg", "ros1"), ("jsonschema", "json")), topic
    for topic, name in FOXGLOVE.items():
        assert summary.schemas[topics[topic].schema_id].name == name
        assert topics[topic].message_encoding == "json"
    counts = {}
    for topic, _, _ in msgs:
        counts[topic] = counts.get(topic, 0) + 1
    stats = summary.statistics.channel_message_counts
    assert {t: stats[c.id] for t, c in topics.items() if stats.get(c.id)} == counts
    n = len(scripted.t_us)                      # the test's own 100 Hz observer
    for topic in STATE_TOPICS:
        assert counts[topic] == n, topic
    assert counts["/events"] == counts["/log"] == scripted.events
    params = len(FlightLog(scripted.path).metadata["parameters"])
    assert counts["/params"] == params + scripted.param_changes
    assert scripted.param_changes >= 1
    assert counts["/mavlink/in"] == len(scripted.inbound) == 1
    assert counts == {k: v for k, v in scripted.produced.items() if v}
    duration = (scripted.t_us[-1] - scripted.t_us[0]) * 1e-6
    assert abs(counts["/battery"] - duration * 10) <= 2
    assert abs(counts["/sensors/baro"] - duration * 50) <= 2


def test_recorded_values_are_what_the_loop_had(scripted):
    log = FlightLog(scripted.path)
    truth = log.table("/truth")
    assert np.array_equal(truth["t_us"], scripted.t_us)
    assert np.array_equal(truth["position_ned_m"], scripted.position)
    assert np.allclose(truth["euler_rad"], scripted.euler, atol=1e-12)
    est = log.table("/estimator")
    ok = np.isfinite(est["position_error_ned_m"][:, 0])
    # a position estimate from when the filter starts using the GPS (EKF3: ~30 s after
    # boot, its 10 s of GPS checks and gyro-bias learning) to the end, without a gap
    first = int(np.argmax(ok))
    assert ok[first:].all() and est["t_us"][first] * 1e-6 < 35.0
    assert np.abs(est["position_error_ned_m"][ok]).max() < 3.0     # a GPS-aided estimate
    q = truth["quaternion"]
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-9)
    loc = log.json("/map/location")[10]
    row = truth[truth["t_us"] == loc["timestamp"]["sec"] * 1_000_000 + loc["timestamp"]["nsec"] // 1000][0]
    exact = ned_to_geodetic(DEFAULT_HOME, *row["position_ned_m"])
    assert abs(loc["latitude"] - exact.lat_deg) < 1e-8 and abs(loc["longitude"] - exact.lon_deg) < 1e-8


def test_mavlink_packets_parse_with_pymavlink(scripted):
    log = FlightLog(scripted.path)
    parser = mavlink.MAVLink(None)
    out = log.packets("out")
    kinds = []
    for p in out:
        msgs = parser.parse_buffer(p.data)
        assert msgs and len(msgs) == 1, p
        assert msgs[0].get_msgId() == p.msg_id and p.direction == "out" and p.peer == "telemetry"
        kinds.append(msgs[0].get_type())
    duration = log.duration_s
    assert abs(kinds.count("HEARTBEAT") - duration) <= 1.5
    assert abs(kinds.count("ATTITUDE") - 5 * duration) <= 2
    assert {"SYS_STATUS", "GLOBAL_POSITION_INT", "VFR_HUD", "GPS_RAW_INT", "STATUSTEXT"} <= set(kinds)
    seqs = [p.data[4] for p in out]
    assert all((b - a) % 256 == 1 for a, b in zip(seqs, seqs[1:]))        # one stream, in order
    inbound = log.packets("in")
    assert [p.data for p in inbound] == scripted.inbound
    cmd = mavlink.MAVLink(None).parse_buffer(inbound[0].data)[0]
    assert cmd.get_type() == "COMMAND_LONG" and cmd.command == mavlink.MAV_CMD_DO_SET_MODE


def test_chunks_every_half_second_lz4_with_valid_message_indexes(square_log):
    with open(square_log, "rb") as fh:
        records = list(StreamReader(fh, validate_crcs=True, emit_chunks=True).records)
    chunk = None
    spans, indexed = [], 0
    for r in records:
        if isinstance(r, Chunk):
            assert r.compression == "lz4"
            chunk = lz4.frame.decompress(r.data)
            assert len(chunk) == r.uncompressed_size
            spans.append((r.message_start_time, r.message_end_time))
        elif isinstance(r, MessageIndex):
            times = [t for t, _ in r.records]
            assert times == sorted(times)
            for t, offset in r.records:
                op, _, channel, _, log_time = struct.unpack_from("<BQHIQ", chunk, offset)
                assert (op, channel, log_time) == (0x05, r.channel_id, t)
                indexed += 1
    assert spans and all(b - a <= 500_000_000 for a, b in spans)
    ends = [b for _, b in spans]
    assert ends == sorted(ends)
    assert max(b - a for a, b in zip(ends, ends[1:])) <= 500_000_000       # flushed every 0.5 s
    summary, msgs = read_all(square_log)
    assert indexed == len(msgs) == summary.statistics.message_count


def test_same_seed_same_recording_written_here_or_by_the_writer_process(tmp_path):
    def record(name, background):
        path = tmp_path / name
        with Recorder.to_file(path, telemetry=True, background=background) as rec:
            fly(load_mission(SQUARE), SimConfig(seed=9), timeout_s=25.0, recorder=rec)
        return path

    a, b = FlightLog(record("a.mcap", True)), FlightLog(record("b.mcap", False))
    assert set(a.channels) == set(b.channels)
    for topic, ch in a.channels.items():
        assert ch.data == b.channels[topic].data, topic
        assert np.array_equal(ch.times_ns, b.channels[topic].times_ns), topic
    assert a.metadata["config"] == b.metadata["config"]
    assert a.metadata["parameters"] == b.metadata["parameters"]
    c = FlightLog(tmp_path / "a.mcap")
    assert c.channels["/truth"].data == a.channels["/truth"].data


def test_writer_round_trip_fixed_and_variable_messages():
    s = Struct("test/Row", (i64("t_us"), f64("v", 3)))
    assert dtype_from_msgdef(s.msgdef.decode()) == s.dtype
    buf = io.BytesIO()
    w = McapWriter(buf, compression="lz4")
    a = w.add_channel("/a", "ros1", w.add_schema(s.name, "ros1msg", s.msgdef))
    b = w.add_channel("/b", "json", w.add_schema("b", "jsonschema", b"{}"))
    rows = s.empty(4)
    rows["t_us"] = [0, 10, 20, 30]
    rows["v"] = np.arange(12).reshape(4, 3)
    w.write_chunk([Batch(a, rows["t_us"] * 1000, rows), Batch(b, np.array([15_000, 25_000]), [b'{"k":1}', b'{"k":22}'])])
    w.write_chunk([Batch(b, np.array([40_000]), [b'{"k":3}'])])
    w.finish()
    buf.seek(0)
    reader = make_reader(buf)
    got = [(ch.topic, m.log_time, m.sequence, m.data) for _, ch, m in reader.iter_messages(log_time_order=True)]
    assert [g[1] for g in got] == [0, 10_000, 15_000, 20_000, 25_000, 30_000, 40_000]
    assert [g[2] for g in got if g[0] == "/b"] == [0, 1, 2]
    back = np.frombuffer(b"".join(g[3] for g in got if g[0] == "/a"), s.dtype)
    assert np.array_equal(back["t_us"], rows["t_us"]) and np.array_equal(back["v"], rows["v"])
    assert reader.get_summary().statistics.message_count == 7


@pytest.mark.parametrize("ned", [(0.0, 0.0, 0.0), (250.0, -1300.0, -120.0), (-40000.0, 70000.0, 5.0)])
def test_batch_geodesy_is_the_scalar_geodesy(ned):
    h = DEFAULT_HOME
    got = ned_to_geodetic_nb(h.lat_deg, h.lon_deg, h.alt_m, np.array([ned]))[0]
    exact = ned_to_geodetic(h, *ned)
    assert abs(got[0] - exact.lat_deg) < 1e-11 and abs(got[1] - exact.lon_deg) < 1e-11
    assert abs(got[2] - exact.alt_m) < 1e-6
