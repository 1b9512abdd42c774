"""The MAVLink protocol services on pymavlink's codec, without sockets.

A :class:`SitlServer` runs lockstep with one in-memory link whose peer collects every
byte the vehicle sends; a test encodes client messages with pymavlink, feeds them through
the server's parser (``server.receive``), steps simulation time and parses the replies
back with a pymavlink parser.  Wall time is a fake clock the test advances, so the
protocol timers (which count simulation *and* wall time) are deterministic.
"""
from __future__ import annotations

import math
import struct
from dataclasses import replace

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot import Mode
from autopilot.mission import MissionItem
from sitl.mavlink.links import Link, Peer
from sitl.mavlink.mission import RETRY_S, TIMEOUT_S
from sitl.server import SERVICE_TICKS, SitlServer
from sitl.testing import config_for_tests

M = mavlink
NAN, INF = float("nan"), float("inf")
HOME_LAT, HOME_LON = -35.363261, 149.165230
GCS_SYS, GCS_COMP = 255, 190
TICK_S = 0.0025                                   # one autopilot period (400 Hz)
ACCEPTED = M.MAV_RESULT_ACCEPTED
STATUSTEXT_LEN = 50


class MemoryLink(Link):
    """A link without a socket: one peer, and every frame sent to it kept."""

    name = "memory"

    def __init__(self) -> None:
        self.sent: list[bytes] = []
        self.peer = Peer("memory", self)

    def sockets(self):
        return []

    def peers(self):
        return [self.peer]

    def send_to(self, peer, data: bytes) -> None:
        self.sent.append(data)


class Harness:
    """A lockstep SITL, a client encoder and a parser for what comes back."""

    def __init__(self, sysid: int = GCS_SYS, compid: int = GCS_COMP, **cfg) -> None:
        self.memory = MemoryLink()
        self.server = SitlServer(config_for_tests(speedup=0, **cfg), links=[self.memory])
        self.now = 1000.0
        self.server.link.wall = lambda: self.now          # the fake wall clock
        self.enc = M.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.parser = M.MAVLink(None)
        self.parser.robust_parsing = True
        self.inbox: list = []

    @property
    def ap(self):
        return self.server.sim.autopilot

    # -- traffic ---------------------------------------------------------------------
    def send(self, name: str, *args, enc=None, **kw) -> None:
        enc = enc or self.enc
        msg = getattr(enc, f"{name}_encode")(*args, **kw)
        self.server.receive(self.memory.peer, msg.pack(enc))
        enc.seq = (enc.seq + 1) % 256

    def collect(self) -> None:
        for data in self.memory.sent:
            for m in self.parser.parse_buffer(data) or []:
                assert m.get_type() != "BAD_DATA", m
                self.inbox.append(m)
        self.memory.sent.clear()

    def take(self, kind: str | tuple[str, ...], condition=None) -> list:
        """Remove and return the received messages of a type (and condition)."""
        self.collect()
        kinds = (kind,) if isinstance(kind, str) else kind
        got = [m for m in self.inbox if m.get_type() in kinds and (condition is None or condition(m))]
        self.inbox = [m for m in self.inbox if not any(m is g for g in got)]
        return got

    def one(self, kind, condition=None):
        got = self.take(kind, condition)
        assert len(got) == 1, f"expected one {kind}, got {[str(g) for g in got]}"
        return got[0]

    def none(self, kind, condition=None) -> None:
        got = self.take(kind, condition)
        assert not got, f"unexpected {[str(g) for g in got]}"

    def texts(self) -> list[str]:
        """STATUSTEXTs received, long ones reassembled from their chunks (same id).  One
        service tick runs first: the autopilot's own texts go out with its events."""
        self.run(TICK_S * SERVICE_TICKS)
        out, chunks = [], {}
        for m in self.take("STATUSTEXT"):
            if m.id == 0:
                out.append(m.text)
                continue
            chunks.setdefault(m.id, {})[m.chunk_seq] = m.text
            if len(m.text) < STATUSTEXT_LEN:
                parts = chunks.pop(m.id)
                assert sorted(parts) == list(range(len(parts))), parts
                out.append("".join(parts[k] for k in sorted(parts)))
        return out

    def clear(self) -> None:
        self.collect()
        self.inbox.clear()

    def run(self, seconds: float, wall: bool = True) -> None:
        """Step simulation time (and the fake wall clock with it, unless ``wall`` is False)."""
        for _ in range(int(round(seconds / TICK_S))):
            self.server.step()
            if wall:
                self.now += TICK_S
        self.collect()

    # -- requests ----------------------------------------------------------------------
    def command(self, command: int, *params: float, target=(1, 1)):
        p = list(params) + [0.0] * (7 - len(params))
        self.send("command_long", *target, command, 0, *p)
        return self.one("COMMAND_ACK", lambda m: m.command == command)

    def command_int(self, command: int, *params: float, frame: int = M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                    x: int = 0, y: int = 0, z: float = 0.0):
        p = list(params) + [0.0] * (4 - len(params))
        self.send("command_int", 1, 1, frame, command, 0, 0, *p, x, y, z)
        return self.one("COMMAND_ACK", lambda m: m.command == command)

    def ready(self) -> "Harness":
        """Run until the EKF has a position and home is set (what arming needs): EKF3
        waits 10 s of good GPS and a learnt gyro bias, ~30 s from boot."""
        for _ in range(600):
            if self.ap.position_ok and self.ap.home is not None:
                self.run(0.5)
                self.clear()
                return self
            self.run(0.1)
        raise AssertionError("no position estimate after 60 s")

    def flying(self, alt_m: float = 10.0) -> "Harness":
        self.ready()
        assert self.command(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, Mode.GUIDED).result == ACCEPTED
        assert self.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == ACCEPTED
        assert self.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, alt_m).result == ACCEPTED
        for _ in range(300):
            self.run(0.1)
            if abs(self.ap.altitude_above_home_m - alt_m) < 0.3:
                self.clear()
                return self
        raise AssertionError(f"takeoff to {alt_m} m did not finish")


@pytest.fixture
def h():
    return Harness()


def param_value(h: Harness, name: str):
    h.send("param_request_read", 1, 1, name.encode(), -1)
    return h.one("PARAM_VALUE", lambda m: m.param_id == name)


def float_bits(value: float) -> float:
    """``value`` through a float32, as it travels in PARAM_VALUE."""
    return struct.unpack("<f", struct.pack("<f", value))[0]


# -- parameters ----------------------------------------------------------------------------
def test_param_request_list_streams_every_parameter_once(h):
    names = h.server.store.names
    h.send("param_request_list", 1, 1)
    h.run(0.5)
    got = h.take("PARAM_VALUE")
    assert len(got) == len(names) > 100
    assert sorted(m.param_index for m in got) == list(range(len(names)))
    assert {m.param_count for m in got} == {len(names)}
    assert {m.param_id for m in got} == set(names)
    # another vehicle's request is not ours
    h.send("param_request_list", 7, 1)
    h.run(0.5)
    h.none("PARAM_VALUE")


def test_param_read_by_name_and_index_with_arducopter_types(h):
    pv = param_value(h, "RTL_ALT")
    assert pv.param_type == M.MAV_PARAM_TYPE_REAL32 and pv.param_value == 1500
    # integer parameters: the type says INT8/INT16, the value is the integer as a float (C cast)
    pv = param_value(h, "FS_GCS_ENABLE")
    assert pv.param_type == M.MAV_PARAM_TYPE_INT8 and pv.param_value == 0.0
    pv = param_value(h, "SYSID_MYGCS")
    assert pv.param_type == M.MAV_PARAM_TYPE_INT16 and pv.param_value == 255.0
    index = h.server.store.index["ANGLE_MAX"]
    h.send("param_request_read", 1, 1, b"", index)
    pv = h.one("PARAM_VALUE")
    assert (pv.param_id, pv.param_index, pv.param_value) == ("ANGLE_MAX", index, 3000)
    # a 16-character name fills param_id with no terminating NUL
    name = next(n for n in h.server.store.names if len(n) == 16)
    assert param_value(h, name).param_id == name


def test_param_read_unknown_name_or_index_answers_a_statustext_only(h):
    h.send("param_request_read", 1, 1, b"NO_SUCH_PARAM", -1)
    h.none("PARAM_VALUE")
    assert any("NO_SUCH_PARAM" in t for t in h.texts())
    h.send("param_request_read", 1, 1, b"", 10_000)
    h.none("PARAM_VALUE")
    assert any("10000" in t for t in h.texts())


def test_param_set_broadcasts_the_new_value_and_acts(h):
    h.send("param_set", 1, 1, b"RTL_ALT", 2500.0, M.MAV_PARAM_TYPE_REAL32)
    pv = h.one("PARAM_VALUE")
    assert (pv.param_id, pv.param_value) == ("RTL_ALT", 2500.0)
    assert h.ap.params["RTL_ALT"] == 2500.0
    # an integer sent as its float (ArduPilot's encoding), whatever param_type the GCS says
    h.send("param_set", 1, 1, b"FS_GCS_ENABLE", 1.0, M.MAV_PARAM_TYPE_INT8)
    pv = h.one("PARAM_VALUE")
    assert (pv.param_type, pv.param_value) == (M.MAV_PARAM_TYPE_INT8, 1.0)
    assert h.ap.params["FS_GCS_ENABLE"] == 1
    # a GCS's float noise around a whole number is that number (AP_Param::set_float's
    # +0.01 before the int cast)
    h.send("param_set", 1, 1, b"SYSID_MYGCS", float_bits(253.996), M.MAV_PARAM_TYPE_INT16)
    assert h.one("PARAM_VALUE").param_value == 254.0
    assert h.ap.params["SYSID_MYGCS"] == 254
    # SIM_ parameters act on the running simulation
    h.send("param_set", 1, 1, b"SIM_WIND_SPD", 7.0, M.MAV_PARAM_TYPE_REAL32)
    assert h.one("PARAM_VALUE").param_value == 7.0
    h.run(1.0)
    assert abs(float((h.server.sim.aircraft.wind_ned ** 2).sum()) ** 0.5 - 7.0) < 3.0


@pytest.mark.parametrize("name,value,why", [
    ("NO_SUCH_PARAM", 1.0, "unknown"),
    ("ANGLE_MAX", 99999.0, "out of range"),
    ("ANGLE_MAX", NAN, "finite"),
    ("ANGLE_MAX", INF, "finite"),
    ("FS_GCS_ENABLE", 1.5, "whole number"),
])
def test_param_set_refused_keeps_the_value_and_says_why(h, name, value, why):
    before = dict(h.server.store.table.values)
    h.send("param_set", 1, 1, name.encode(), value, M.MAV_PARAM_TYPE_REAL32)
    texts = h.texts()
    assert any(why in t and name in t for t in texts), texts
    values = h.take("PARAM_VALUE")
    if name in before:            # the GCS is told the unchanged value, to stay in sync
        assert [(m.param_id, m.param_value) for m in values] == [(name, before[name])]
    else:
        assert values == []
    assert h.server.store.table.values == before


def test_param_set_for_another_vehicle_is_ignored(h):
    h.send("param_set", 9, 1, b"RTL_ALT", 2500.0, M.MAV_PARAM_TYPE_REAL32)
    h.none("PARAM_VALUE")
    assert h.ap.params["RTL_ALT"] == 1500


def test_params_persist_across_restarts_and_wipe_resets(tmp_path):
    path = tmp_path / "skyloop-I0.parm"
    a = Harness(persist_params=True, param_file=path)
    a.send("param_set", 1, 1, b"RTL_ALT", 3000.0, M.MAV_PARAM_TYPE_REAL32)
    assert a.one("PARAM_VALUE").param_value == 3000.0
    assert "RTL_ALT 3000" in path.read_text()
    b = Harness(persist_params=True, param_file=path)
    assert param_value(b, "RTL_ALT").param_value == 3000.0
    c = Harness(persist_params=True, param_file=path, wipe=True)
    assert param_value(c, "RTL_ALT").param_value == 1500.0


def test_long_statustext_is_sent_in_chunks_that_reassemble(h):
    text = "x" * 49 + "y" * 50 + "z" * 30
    h.server.text(h.memory.peer, M.MAV_SEVERITY_INFO, text)
    frames = h.take("STATUSTEXT")
    assert [f.chunk_seq for f in frames] == [0, 1, 2] and len({f.id for f in frames}) == 1 and frames[0].id
    h.server.text(h.memory.peer, M.MAV_SEVERITY_INFO, text)
    h.server.text(h.memory.peer, M.MAV_SEVERITY_INFO, "a" * 100)       # ends on a full chunk
    h.server.text(h.memory.peer, M.MAV_SEVERITY_INFO, "short")
    assert h.texts() == [text, "a" * 100, "short"]


# -- missions -------------------------------------------------------------------------------
MISSION, FENCE, RALLY = M.MAV_MISSION_TYPE_MISSION, M.MAV_MISSION_TYPE_FENCE, M.MAV_MISSION_TYPE_RALLY
D20 = 20.0 / 111_320.0                                   # 20 m in degrees of latitude


def square(n_wp: int = 3) -> list[MissionItem]:
    items = [MissionItem(0, 16, 0, x=HOME_LAT, y=HOME_LON, z=584.0), MissionItem(1, 22, z=10.0)]
    for k in range(n_wp):
        items.append(MissionItem(2 + k, 16, x=HOME_LAT + D20 * (k + 1), y=HOME_LON, z=10.0))
    return items


def as_sent(items: list[MissionItem]) -> list[MissionItem]:
    """The items as MISSION_ITEM_INT carries them (latitude/longitude in 1e-7 degrees)."""
    return [replace(it, x=int(round(it.x * 1e7)) / 1e7, y=int(round(it.y * 1e7)) / 1e7) for it in items]


def fence_items() -> list[MissionItem]:
    """A 4-point inclusion polygon around home (frame GLOBAL, param1 = vertex count)."""
    d = 2 * D20
    corners = ((-d, -d), (-d, d), (d, d), (d, -d))
    return [MissionItem(k, 5001, 0, param1=4, x=HOME_LAT + a, y=HOME_LON + b) for k, (a, b) in enumerate(corners)]


def rally_items() -> list[MissionItem]:
    return [MissionItem(0, 5100, 3, x=HOME_LAT + D20, y=HOME_LON, z=15.0)]


def send_item(h: Harness, it: MissionItem, mission_type: int = MISSION, legacy: bool = False, enc=None,
              seq: int | None = None) -> None:
    seq = it.seq if seq is None else seq
    if legacy:
        h.send("mission_item", 1, 1, seq, it.frame, it.command, 0, it.autocontinue, it.param1, it.param2,
               it.param3, it.param4, it.x, it.y, it.z, mission_type, enc=enc)
    else:
        h.send("mission_item_int", 1, 1, seq, it.frame, it.command, 0, it.autocontinue, it.param1,
               it.param2, it.param3, it.param4, int(round(it.x * 1e7)), int(round(it.y * 1e7)), it.z,
               mission_type, enc=enc)


def upload(h: Harness, items, mission_type: int = MISSION, legacy: bool = False):
    """MISSION_COUNT, answer every request, return the MISSION_ACK (and the requests seen)."""
    h.send("mission_count", 1, 1, len(items), mission_type)
    requests = []
    for _ in range(len(items) + 1):
        acks = h.take("MISSION_ACK")
        if acks:
            assert len(acks) == 1 and acks[0].mission_type == mission_type
            assert (acks[0].target_system, acks[0].target_component) == (GCS_SYS, GCS_COMP)
            return acks[0], requests
        req = h.one(("MISSION_REQUEST_INT", "MISSION_REQUEST"))
        assert (req.target_system, req.target_component, req.mission_type) == (GCS_SYS, GCS_COMP, mission_type)
        requests.append(req)
        send_item(h, items[req.seq], mission_type, legacy)
    raise AssertionError("upload never acknowledged")


def download(h: Harness, mission_type: int = MISSION, legacy: bool = False) -> list:
    h.send("mission_request_list", 1, 1, mission_type)
    count = h.one("MISSION_COUNT")
    assert count.mission_type == mission_type and count.target_system == GCS_SYS
    got = []
    for seq in range(count.count):
        if legacy:
            h.send("mission_request", 1, 1, seq, mission_type)
            got.append(h.one("MISSION_ITEM"))
        else:
            h.send("mission_request_int", 1, 1, seq, mission_type)
            got.append(h.one("MISSION_ITEM_INT"))
        assert got[-1].seq == seq and got[-1].mission_type == mission_type
    h.send("mission_ack", 1, 1, M.MAV_MISSION_ACCEPTED, mission_type)
    return got


def test_mission_upload_download_round_trip_with_home_at_seq_0(h):
    h.ready()
    items = square()
    ack, requests = upload(h, items)
    assert ack.type == M.MAV_MISSION_ACCEPTED
    assert [r.seq for r in requests] == list(range(len(items)))
    assert {r.get_type() for r in requests} == {"MISSION_REQUEST_INT"}
    assert h.ap.mission.count == len(items)
    got = download(h)
    home = h.ap.home
    assert got[0].command == 16 and abs(got[0].x / 1e7 - home.lat_deg) < 1e-7   # seq 0 reads back as home
    assert abs(got[0].y / 1e7 - home.lon_deg) < 1e-7 and abs(got[0].z - home.alt_m) < 0.01
    for sent, back in zip(items[1:], got[1:]):
        assert (back.command, back.frame, back.x, back.y) == \
            (sent.command, sent.frame, int(round(sent.x * 1e7)), int(round(sent.y * 1e7)))
        assert back.z == pytest.approx(sent.z)
    assert [m.current for m in got].count(1) <= 1


def test_legacy_mission_item_and_mission_request(h):
    h.ready()
    items = square(2)
    h.send("mission_count", 1, 1, len(items), MISSION)
    first = h.one("MISSION_REQUEST_INT")
    send_item(h, items[first.seq], legacy=True)            # a MAVLink-1 era GCS answers MISSION_ITEM
    seen = []
    while True:
        ack = h.take("MISSION_ACK")
        if ack:
            break
        req = h.one(("MISSION_REQUEST_INT", "MISSION_REQUEST"))
        seen.append(req.get_type())
        send_item(h, items[req.seq], legacy=True)
    assert ack[0].type == M.MAV_MISSION_ACCEPTED and set(seen) == {"MISSION_REQUEST"}
    got = download(h, legacy=True)
    # MISSION_ITEM carries degrees as float32: ~2e-6 deg (0.2 m) resolution
    assert got[2].x == pytest.approx(items[2].x, abs=4e-6) and got[2].z == pytest.approx(10.0)


@pytest.mark.parametrize("mission_type,items", [(FENCE, fence_items()), (RALLY, rally_items())])
def test_fence_and_rally_round_trip_and_clear(h, mission_type, items):
    h.ready()
    ack, _ = upload(h, items, mission_type)
    assert ack.type == M.MAV_MISSION_ACCEPTED
    got = download(h, mission_type)
    assert [(m.command, m.x, m.y) for m in got] == [(i.command, int(round(i.x * 1e7)), int(round(i.y * 1e7)))
                                                   for i in items]
    if mission_type == FENCE:
        assert len(h.ap.failsafe.regions) == 1 and len(h.ap.failsafe.regions[0].polygon) == 4
    assert h.ap.mission.count == 0                       # the other lists are untouched
    h.send("mission_clear_all", 1, 1, mission_type)
    assert h.one("MISSION_ACK").type == M.MAV_MISSION_ACCEPTED
    assert download(h, mission_type) == []
    if mission_type == FENCE:
        assert h.ap.failsafe.regions == []


def test_fence_refuses_non_fence_items_and_rally_non_rally_points(h):
    h.ready()
    ack, _ = upload(h, [MissionItem(0, 16, 0, x=HOME_LAT, y=HOME_LON)], FENCE)
    assert ack.type == M.MAV_MISSION_UNSUPPORTED
    ack, _ = upload(h, [MissionItem(0, 5001, 0, param1=4, x=HOME_LAT, y=HOME_LON)], RALLY)
    assert ack.type == M.MAV_MISSION_UNSUPPORTED


def test_mission_clear_all(h):
    h.ready()
    assert upload(h, square())[0].type == M.MAV_MISSION_ACCEPTED
    h.send("mission_clear_all", 1, 1, MISSION)
    assert h.one("MISSION_ACK").type == M.MAV_MISSION_ACCEPTED
    assert h.ap.mission.count == 0
    assert len(download(h)) == 1                         # home only


def test_mission_set_current_message_and_command(h):
    h.ready()
    upload(h, square())
    h.send("mission_set_current", 1, 1, 3)
    assert h.one("MISSION_CURRENT").seq == 3
    assert h.ap.runner.next_seq == 3
    h.send("mission_set_current", 1, 1, 99)
    h.none("MISSION_CURRENT")
    assert any("99" in t for t in h.texts())
    assert h.command(M.MAV_CMD_DO_SET_MISSION_CURRENT, 2).result == ACCEPTED
    assert h.ap.runner.next_seq == 2
    assert h.command(M.MAV_CMD_DO_SET_MISSION_CURRENT, 99).result == M.MAV_RESULT_DENIED


def test_partial_write_replaces_a_range_and_can_append(h):
    h.ready()
    items = as_sent(square(3))
    upload(h, items)
    moved = MissionItem(3, 16, x=HOME_LAT - D20, y=HOME_LON + D20, z=25.0)
    h.send("mission_write_partial_list", 1, 1, 3, 3, MISSION)
    req = h.one("MISSION_REQUEST_INT")
    assert req.seq == 3
    send_item(h, moved)
    assert h.one("MISSION_ACK").type == M.MAV_MISSION_ACCEPTED
    stored = h.ap.mission.items
    assert len(stored) == len(items) and stored[3].z == 25.0 and stored[2] == items[2] and stored[4] == items[4]
    # end one past the last item appends
    extra = MissionItem(len(items), 20)
    h.send("mission_write_partial_list", 1, 1, len(items), len(items), MISSION)
    assert h.one("MISSION_REQUEST_INT").seq == len(items)
    send_item(h, extra)
    assert h.one("MISSION_ACK").type == M.MAV_MISSION_ACCEPTED
    assert h.ap.mission.count == len(items) + 1 and h.ap.mission.items[-1].command == 20
    # a range outside the list, or reversed
    for start, end in ((2, 1), (3, 99), (50, 60)):
        h.send("mission_write_partial_list", 1, 1, start, end, MISSION)
        assert h.one("MISSION_ACK").type == M.MAV_MISSION_ERROR
    assert h.ap.mission.count == len(items) + 1


BAD_ITEMS = [   # (item 2 of the upload, MISSION_ACK result, words of the reason)
    (MissionItem(2, 31000, z=10), M.MAV_MISSION_UNSUPPORTED, "unsupported command"),
    (MissionItem(2, 16, 1, x=1, y=1, z=1), M.MAV_MISSION_UNSUPPORTED_FRAME, "frame"),
    (MissionItem(2, 16, x=95.0, y=HOME_LON, z=10), M.MAV_MISSION_INVALID_PARAM5_X, "latitude"),
    (MissionItem(2, 16, x=HOME_LAT, y=200.0, z=10), M.MAV_MISSION_INVALID_PARAM6_Y, "longitude"),
    (MissionItem(2, 22, z=-5.0), M.MAV_MISSION_INVALID_PARAM7, "takeoff altitude"),
    (MissionItem(2, 16, param1=-1, x=HOME_LAT, y=HOME_LON, z=10), M.MAV_MISSION_INVALID_PARAM1, "hold"),
    (MissionItem(2, 177, param1=40, param2=1), M.MAV_MISSION_INVALID_PARAM1, "jump target"),
    (MissionItem(2, 16, param1=NAN, x=HOME_LAT, y=HOME_LON, z=10), M.MAV_MISSION_INVALID_PARAM1, "non-finite"),
    (MissionItem(2, 16, param2=INF, x=HOME_LAT, y=HOME_LON, z=10), M.MAV_MISSION_INVALID_PARAM2, "non-finite"),
    (MissionItem(2, 16, param4=INF, x=HOME_LAT, y=HOME_LON, z=10), M.MAV_MISSION_INVALID_PARAM4, "non-finite"),
    (MissionItem(2, 19, param4=NAN, x=HOME_LAT, y=HOME_LON, z=10), M.MAV_MISSION_INVALID_PARAM4, "non-finite"),
    (MissionItem(2, 16, x=HOME_LAT, y=HOME_LON, z=NAN), M.MAV_MISSION_INVALID_PARAM7, "non-finite"),
]


@pytest.mark.parametrize("bad,result,why", BAD_ITEMS)
def test_invalid_item_refused_with_its_field_and_old_mission_kept(h, bad, result, why):
    h.ready()
    old = square()
    upload(h, old)
    h.clear()
    new = square(1)[:2] + [bad]
    ack, _ = upload(h, new)
    assert ack.type == result
    assert any(why in t for t in h.texts())
    assert h.ap.mission.items == as_sent(old)


def test_nan_yaw_of_a_waypoint_is_accepted_as_arducopter_does(h):
    """QGroundControl and MAVSDK send param4 = NaN ("yaw unchanged") for waypoints,
    takeoff and land; ArduCopter accepts it and does not store it."""
    h.ready()
    items = square(1) + [MissionItem(3, 21, param4=NAN)]
    items[1] = MissionItem(1, 22, param4=NAN, z=10.0)
    items[2] = MissionItem(2, 16, param4=NAN, x=HOME_LAT + D20, y=HOME_LON, z=10.0)
    assert upload(h, items)[0].type == M.MAV_MISSION_ACCEPTED
    assert [m.param4 for m in download(h)[1:]] == [0.0, 0.0, 0.0]


def test_out_of_sequence_item_ends_the_upload_and_a_repeat_is_ignored(h):
    h.ready()
    old = square()
    upload(h, old)
    new = square(2)
    h.send("mission_count", 1, 1, len(new), MISSION)
    assert h.one("MISSION_REQUEST_INT").seq == 0
    send_item(h, new[0])
    assert h.one("MISSION_REQUEST_INT").seq == 1
    send_item(h, new[0])                                # a duplicate of the last item: ignored
    h.none("MISSION_ACK")
    send_item(h, new[1])
    assert h.one("MISSION_REQUEST_INT").seq == 2
    send_item(h, new[3], seq=3)                         # skips 2
    assert h.one("MISSION_ACK").type == M.MAV_MISSION_INVALID_SEQUENCE
    assert any("out of sequence" in t for t in h.texts())
    assert h.ap.mission.items == as_sent(old)
    send_item(h, new[2])                                # the upload is over: nothing happens
    h.none(("MISSION_ACK", "MISSION_REQUEST_INT"))


def test_upload_retries_then_times_out_and_keeps_the_old_mission(h):
    h.ready()
    old = square()
    upload(h, old)
    h.send("mission_count", 1, 1, 4, MISSION)
    assert h.one("MISSION_REQUEST_INT").seq == 0
    send_item(h, square()[0])
    assert h.one("MISSION_REQUEST_INT").seq == 1
    h.run(RETRY_S + 0.1)                               # quiet: the request is repeated
    assert [r.seq for r in h.take("MISSION_REQUEST_INT")] == [1]
    h.run(TIMEOUT_S - RETRY_S - 0.3)                   # still waiting, still asking
    assert len(h.take("MISSION_REQUEST_INT")) >= 5
    h.none("MISSION_ACK")
    h.run(0.5)                                         # TIMEOUT_S after the last item
    assert h.one("MISSION_ACK").type == M.MAV_MISSION_OPERATION_CANCELLED
    assert any("timed out" in t for t in h.texts())
    assert h.ap.mission.items == as_sent(old)
    h.run(2.0)
    h.none(("MISSION_REQUEST_INT", "MISSION_ACK"))


def test_upload_timeout_needs_simulation_and_wall_time_both(h):
    """A real-time client against a fast simulation is not timed out by simulation time
    alone (nor, at a slow speed-up, by wall time alone)."""
    h.ready()
    h.send("mission_count", 1, 1, 3, MISSION)
    h.one("MISSION_REQUEST_INT")
    h.run(TIMEOUT_S * 3, wall=False)                   # simulation races, the wall clock does not
    h.none("MISSION_ACK")
    assert h.take("MISSION_REQUEST_INT") == []         # no retries either: no wall time passed
    h.now += TIMEOUT_S * 3                             # wall time passes, the simulation does not
    h.none("MISSION_ACK")
    h.run(0.1, wall=False)                             # the next service tick sees both
    assert h.one("MISSION_ACK").type == M.MAV_MISSION_OPERATION_CANCELLED


def test_second_gcs_is_denied_during_an_upload(h):
    h.ready()
    other = M.MAVLink(None, srcSystem=250, srcComponent=190)
    items = square()
    h.send("mission_count", 1, 1, len(items), MISSION)
    assert h.one("MISSION_REQUEST_INT").seq == 0
    for name, args in (("mission_count", (1, 1, 2, MISSION)), ("mission_request_list", (1, 1, MISSION)),
                       ("mission_clear_all", (1, 1, MISSION)),
                       ("mission_write_partial_list", (1, 1, 0, 0, MISSION))):
        h.send(name, *args, enc=other)
        ack = h.one("MISSION_ACK")
        assert (ack.type, ack.target_system) == (M.MAV_MISSION_DENIED, 250), name
    send_item(h, items[0], enc=other)
    ack = h.one("MISSION_ACK")
    assert (ack.type, ack.target_system) == (M.MAV_MISSION_DENIED, 250)
    h.none("MISSION_REQUEST_INT")
    # a fence upload by the other GCS is a separate transfer
    assert upload_as(h, other, fence_items(), FENCE).type == M.MAV_MISSION_ACCEPTED
    # the first GCS carries on and finishes
    for it in items:
        send_item(h, it)
        if it.seq < len(items) - 1:
            req = h.one("MISSION_REQUEST_INT")
            assert (req.seq, req.target_system) == (it.seq + 1, GCS_SYS)
    ack = h.one("MISSION_ACK")
    assert (ack.type, ack.target_system) == (M.MAV_MISSION_ACCEPTED, GCS_SYS)
    assert h.ap.mission.count == len(items)


def upload_as(h: Harness, enc, items, mission_type: int):
    h.send("mission_count", 1, 1, len(items), mission_type, enc=enc)
    while True:
        acks = h.take("MISSION_ACK")
        if acks:
            return acks[-1]
        req = h.one(("MISSION_REQUEST_INT", "MISSION_REQUEST"), lambda m: m.mission_type == mission_type)
        assert req.target_system == enc.srcSystem
        send_item(h, items[req.seq], mission_type, enc=enc)


def test_uploader_may_restart_or_cancel(h):
    h.ready()
    old = square()
    upload(h, old)
    h.send("mission_count", 1, 1, 5, MISSION)
    h.one("MISSION_REQUEST_INT")
    assert upload(h, square(1))[0].type == M.MAV_MISSION_ACCEPTED    # a new count restarts
    assert h.ap.mission.count == 3
    h.send("mission_count", 1, 1, 5, MISSION)
    h.one("MISSION_REQUEST_INT")
    h.send("mission_ack", 1, 1, M.MAV_MISSION_OPERATION_CANCELLED, MISSION)   # MAVSDK's cancel
    assert any("cancelled" in t for t in h.texts())
    h.run(2.0)
    h.none(("MISSION_REQUEST_INT", "MISSION_ACK"))
    assert h.ap.mission.count == 3


def test_count_limits_types_and_empty_upload(h):
    h.ready()
    upload(h, square())
    h.send("mission_count", 1, 1, 5000, MISSION)
    assert h.one("MISSION_ACK").type == M.MAV_MISSION_NO_SPACE
    h.send("mission_count", 1, 1, 3, 17)                      # no such list
    assert h.one("MISSION_ACK").type == M.MAV_MISSION_UNSUPPORTED
    h.send("mission_request_list", 1, 1, 17)
    assert h.one("MISSION_ACK").type == M.MAV_MISSION_UNSUPPORTED
    h.send("mission_count", 1, 1, 0, MISSION)                 # an empty upload clears
    assert h.one("MISSION_ACK").type == M.MAV_MISSION_ACCEPTED
    assert h.ap.mission.count == 0


def test_request_outside_the_list_answers_count_and_invalid_sequence(h):
    h.ready()
    upload(h, square())
    h.send("mission_request_int", 1, 1, 40, MISSION)
    assert h.one("MISSION_COUNT").count == len(square())
    assert h.one("MISSION_ACK").type == M.MAV_MISSION_INVALID_SEQUENCE
    h.send("mission_request", 1, 1, 40, MISSION)
    assert h.one("MISSION_ACK").type == M.MAV_MISSION_INVALID_SEQUENCE


def test_mission_messages_for_another_vehicle_are_ignored(h):
    h.ready()
    h.send("mission_count", 2, 1, 3, MISSION)
    h.send("mission_request_list", 2, 1, MISSION)
    h.send("mission_clear_all", 2, 1, MISSION)
    h.none(("MISSION_ACK", "MISSION_REQUEST_INT", "MISSION_COUNT"))


# -- commands ---------------------------------------------------------------------------------
CUSTOM = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
LOCATION_COMMANDS = {M.MAV_CMD_DO_REPOSITION, M.MAV_CMD_DO_SET_HOME}


@pytest.fixture(params=["COMMAND_LONG", "COMMAND_INT"])
def cmd(request):
    """Send a command either way; returns its COMMAND_ACK."""
    def send(h: Harness, command: int, *params: float, frame: int | None = None):
        p = list(params) + [0.0] * (7 - len(params))
        if request.param == "COMMAND_LONG":
            return h.command(command, *p)
        as_int = (lambda v: int(round(v * 1e7))) if command in LOCATION_COMMANDS else int   # degE7 for locations
        x, y = (as_int(v) if math.isfinite(v) else 0 for v in p[4:6])    # NaN has no integer: 0
        f = M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT if frame is None else frame
        if command == M.MAV_CMD_DO_SET_HOME and frame is None:
            f = M.MAV_FRAME_GLOBAL_INT
        return h.command_int(command, *p[:4], frame=f, x=x, y=y, z=p[6])
    send.kind = request.param
    return send


def heartbeat_after(h: Harness):
    """The HEARTBEAT the server sends right after an arming or mode change."""
    h.run(TICK_S * 4)
    return h.take("HEARTBEAT")[-1]


def test_arm_disarm_force_and_refusals(h, cmd):
    ack = cmd(h, M.MAV_CMD_COMPONENT_ARM_DISARM, 1)          # no EKF yet: pre-arm fails
    assert ack.result == M.MAV_RESULT_FAILED and (ack.target_system, ack.target_component) == (GCS_SYS, GCS_COMP)
    assert any(t.startswith("Arm:") for t in h.texts())      # ArduPilot: "Arm: ..." while arming
    assert not h.ap.armed
    h.ready()
    assert cmd(h, M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == ACCEPTED
    assert heartbeat_after(h).base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
    assert cmd(h, M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == ACCEPTED       # already armed
    assert cmd(h, M.MAV_CMD_COMPONENT_ARM_DISARM, 0).result == ACCEPTED
    assert not heartbeat_after(h).base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
    assert cmd(h, M.MAV_CMD_COMPONENT_ARM_DISARM, 2).result == M.MAV_RESULT_UNSUPPORTED
    assert cmd(h, M.MAV_CMD_COMPONENT_ARM_DISARM, NAN).result == M.MAV_RESULT_DENIED
    assert not h.ap.armed


def test_force_arm_and_in_flight_disarm(cmd):
    h = Harness()
    assert cmd(h, M.MAV_CMD_COMPONENT_ARM_DISARM, 1, 2989).result == ACCEPTED   # ArduPilot's force arm
    assert cmd(h, M.MAV_CMD_COMPONENT_ARM_DISARM, 0).result == ACCEPTED
    assert cmd(h, M.MAV_CMD_COMPONENT_ARM_DISARM, 1, 21196).result == ACCEPTED  # MAVSDK's arm_force
    assert cmd(h, M.MAV_CMD_COMPONENT_ARM_DISARM, 0).result == ACCEPTED
    h.flying(5.0)
    assert cmd(h, M.MAV_CMD_COMPONENT_ARM_DISARM, 0).result == M.MAV_RESULT_FAILED      # flying
    assert any("Disarm" in t for t in h.texts()) and h.ap.armed
    assert cmd(h, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196).result == ACCEPTED         # forced
    assert not h.ap.armed


def test_do_set_mode_and_set_mode_message(h, cmd):
    assert cmd(h, M.MAV_CMD_DO_SET_MODE, CUSTOM, Mode.GUIDED).result == M.MAV_RESULT_FAILED   # no position
    assert any("GUIDED" in t for t in h.texts())
    h.ready()
    assert cmd(h, M.MAV_CMD_DO_SET_MODE, CUSTOM, Mode.GUIDED).result == ACCEPTED
    hb = heartbeat_after(h)
    assert hb.custom_mode == Mode.GUIDED and hb.base_mode & M.MAV_MODE_FLAG_GUIDED_ENABLED
    assert cmd(h, M.MAV_CMD_DO_SET_MODE, 0, Mode.LOITER).result == M.MAV_RESULT_DENIED    # no custom flag
    assert cmd(h, M.MAV_CMD_DO_SET_MODE, CUSTOM, 99).result == M.MAV_RESULT_FAILED
    assert h.ap.mode == Mode.GUIDED
    # the SET_MODE message: ArduPilot answers a COMMAND_ACK for "command" 11 (the message id)
    h.send("set_mode", 1, CUSTOM, Mode.LOITER)
    ack = h.one("COMMAND_ACK")
    assert (ack.command, ack.result) == (M.MAVLINK_MSG_ID_SET_MODE, ACCEPTED) and h.ap.mode == Mode.LOITER
    h.send("set_mode", 1, 0, Mode.GUIDED)
    assert h.one("COMMAND_ACK").result == M.MAV_RESULT_DENIED
    h.send("set_mode", 5, CUSTOM, Mode.GUIDED)                          # another vehicle's
    h.none("COMMAND_ACK")
    assert h.ap.mode == Mode.LOITER


def test_takeoff_land_rtl(h, cmd):
    h.ready()
    assert cmd(h, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 10).result == M.MAV_RESULT_FAILED  # STABILIZE
    cmd(h, M.MAV_CMD_DO_SET_MODE, CUSTOM, Mode.GUIDED)
    assert cmd(h, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 10).result == M.MAV_RESULT_FAILED  # disarmed
    assert any("Takeoff" in t for t in h.texts())
    cmd(h, M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert cmd(h, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, NAN).result == M.MAV_RESULT_DENIED
    assert cmd(h, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0.1).result == M.MAV_RESULT_FAILED  # too low
    # NaN in the parameters takeoff ignores (yaw, lat, lon) is fine
    assert cmd(h, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, NAN, NAN, NAN, 8).result == ACCEPTED
    h.run(8.0)
    assert h.ap.altitude_above_home_m == pytest.approx(8.0, abs=0.5)
    assert cmd(h, M.MAV_CMD_NAV_RETURN_TO_LAUNCH).result == ACCEPTED and h.ap.mode == Mode.RTL
    assert cmd(h, M.MAV_CMD_NAV_LAND, NAN, NAN, NAN, NAN, NAN, NAN, NAN).result == ACCEPTED
    assert h.ap.mode == Mode.LAND
    for _ in range(60):
        h.run(1.0)
        if not h.ap.armed:
            break
    assert not h.ap.armed and h.ap.altitude_above_home_m < 0.5


def test_rtl_refused_without_position(h, cmd):
    assert cmd(h, M.MAV_CMD_NAV_RETURN_TO_LAUNCH).result == M.MAV_RESULT_FAILED


def test_mission_start(h, cmd):
    h.ready()
    assert cmd(h, M.MAV_CMD_MISSION_START).result == M.MAV_RESULT_FAILED        # no mission
    upload(h, square())
    assert cmd(h, M.MAV_CMD_MISSION_START, 9).result == M.MAV_RESULT_DENIED     # no item 9
    assert cmd(h, M.MAV_CMD_MISSION_START, 2).result == ACCEPTED
    assert h.ap.mode == Mode.AUTO and h.ap.runner.next_seq == 2
    assert cmd(h, M.MAV_CMD_MISSION_START).result == ACCEPTED                    # already AUTO: restart


def test_reposition_goes_there_in_guided(cmd):
    h = Harness().flying(10.0)
    lat, lon = HOME_LAT + D20, HOME_LON
    ack = cmd(h, M.MAV_CMD_DO_REPOSITION, -1, 1, 0, NAN, lat, lon, 15.0)       # speed default, yaw NaN
    assert ack.result == ACCEPTED
    h.run(15.0)
    here = h.ap.location
    assert abs(here.lat_deg - lat) * 111_320 < 1.0 and abs(here.lon_deg - lon) * 90_000 < 1.0
    assert h.ap.altitude_above_home_m == pytest.approx(15.0, abs=0.5)
    assert cmd(h, M.MAV_CMD_DO_REPOSITION, -1, 1, 0, 0, 95.0, lon, 15.0).result == M.MAV_RESULT_DENIED
    assert cmd(h, M.MAV_CMD_DO_REPOSITION, -1, 1, 0, 0, lat, lon, NAN).result == M.MAV_RESULT_DENIED
    if cmd.kind == "COMMAND_INT":                                               # a local frame: refused
        assert cmd(h, M.MAV_CMD_DO_REPOSITION, -1, 1, 0, 0, lat, lon, 15, frame=M.MAV_FRAME_LOCAL_NED).result \
            == M.MAV_RESULT_DENIED
    # outside GUIDED: only with the change-mode flag
    cmd(h, M.MAV_CMD_DO_SET_MODE, CUSTOM, Mode.LOITER)
    assert cmd(h, M.MAV_CMD_DO_REPOSITION, -1, 0, 0, 0, lat, lon, 15.0).result == M.MAV_RESULT_DENIED
    assert h.ap.mode == Mode.LOITER
    assert cmd(h, M.MAV_CMD_DO_REPOSITION, -1, 1, 0, 0, HOME_LAT, HOME_LON, 12.0).result == ACCEPTED
    assert h.ap.mode == Mode.GUIDED


def test_change_speed(cmd):
    h = Harness().flying(5.0)
    assert cmd(h, M.MAV_CMD_DO_CHANGE_SPEED, 1, 3.0, -1).result == ACCEPTED
    assert h.ap.mode_obj._speed_xy == 3.0
    assert cmd(h, M.MAV_CMD_DO_CHANGE_SPEED, 1, 0.0).result == M.MAV_RESULT_FAILED
    assert cmd(h, M.MAV_CMD_DO_CHANGE_SPEED, 1, 500.0).result == M.MAV_RESULT_DENIED
    assert cmd(h, M.MAV_CMD_DO_CHANGE_SPEED, 1, NAN).result == M.MAV_RESULT_DENIED
    cmd(h, M.MAV_CMD_DO_SET_MODE, CUSTOM, Mode.ALT_HOLD)
    assert cmd(h, M.MAV_CMD_DO_CHANGE_SPEED, 1, 3.0).result == M.MAV_RESULT_FAILED


def test_set_home_and_get_home(h, cmd):
    assert cmd(h, M.MAV_CMD_GET_HOME_POSITION).result == M.MAV_RESULT_FAILED     # no home yet
    assert cmd(h, M.MAV_CMD_DO_SET_HOME, 1).result == M.MAV_RESULT_FAILED        # no position yet
    h.ready()
    assert cmd(h, M.MAV_CMD_GET_HOME_POSITION).result == ACCEPTED
    hp = h.one("HOME_POSITION")
    assert abs(hp.latitude / 1e7 - h.ap.home.lat_deg) < 1e-6
    lat, lon, alt = HOME_LAT + D20, HOME_LON + D20, 590.0
    assert cmd(h, M.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, lat, lon, alt).result == ACCEPTED
    hp = h.one("HOME_POSITION")
    tol = 1 if cmd.kind == "COMMAND_INT" else 80          # COMMAND_LONG's float32 degrees: < 1 m
    assert abs(hp.latitude - lat * 1e7) <= tol and abs(hp.longitude - lon * 1e7) <= tol
    assert hp.altitude == 590_000 and h.ap.home.alt_m == pytest.approx(alt)
    assert cmd(h, M.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, 91.0, lon, alt).result == M.MAV_RESULT_DENIED
    assert cmd(h, M.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, lat, lon, 584.0 + 60_000).result == M.MAV_RESULT_FAILED
    assert cmd(h, M.MAV_CMD_DO_SET_HOME, 1).result == ACCEPTED                   # here
    assert abs(h.one("HOME_POSITION").latitude / 1e7 - h.ap.location.lat_deg) < 1e-6
    if cmd.kind == "COMMAND_INT":                                                # relative altitude frame
        ack = cmd(h, M.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, lat, lon, 10.0,
                  frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
        assert ack.result == ACCEPTED
        assert h.ap.home.alt_m == pytest.approx(h.ap.origin.alt_m + 10.0, abs=1.0)


def test_set_message_interval_rates(h, cmd):
    h.ready()
    attitude = M.MAVLINK_MSG_ID_ATTITUDE

    def rate(name: str, seconds: float = 2.0) -> float:
        h.clear()
        h.run(seconds)
        return len(h.take(name)) / seconds

    assert rate("ATTITUDE") == pytest.approx(10, abs=1)                 # default
    assert cmd(h, M.MAV_CMD_SET_MESSAGE_INTERVAL, attitude, 20_000).result == ACCEPTED
    assert rate("ATTITUDE") == pytest.approx(50, abs=1)
    assert cmd(h, M.MAV_CMD_SET_MESSAGE_INTERVAL, attitude, -1).result == ACCEPTED
    assert rate("ATTITUDE") == 0
    assert cmd(h, M.MAV_CMD_SET_MESSAGE_INTERVAL, attitude, 0).result == ACCEPTED    # back to default
    assert rate("ATTITUDE") == pytest.approx(10, abs=1)
    assert cmd(h, M.MAV_CMD_SET_MESSAGE_INTERVAL, attitude, 10).result == ACCEPTED   # < 1 ms: fastest
    assert rate("ATTITUDE", 1.0) == pytest.approx(100, abs=2)          # the 100 Hz service tick
    hil = M.MAVLINK_MSG_ID_HIL_STATE_QUATERNION                        # not streamed by default
    assert cmd(h, M.MAV_CMD_SET_MESSAGE_INTERVAL, hil, 0).result == M.MAV_RESULT_FAILED
    assert cmd(h, M.MAV_CMD_SET_MESSAGE_INTERVAL, hil, 200_000).result == ACCEPTED
    assert rate("HIL_STATE_QUATERNION") == pytest.approx(5, abs=1)
    assert cmd(h, M.MAV_CMD_SET_MESSAGE_INTERVAL, 9999, 100_000).result == M.MAV_RESULT_FAILED
    assert cmd(h, M.MAV_CMD_SET_MESSAGE_INTERVAL, attitude, NAN).result == M.MAV_RESULT_DENIED


def test_request_data_stream_groups(h):
    h.ready()

    def rates(seconds: float = 2.0) -> dict[str, float]:
        h.clear()
        h.run(seconds)
        counts: dict[str, int] = {}
        for m in h.take(("ATTITUDE", "VFR_HUD", "GLOBAL_POSITION_INT", "SYS_STATUS", "HEARTBEAT")):
            counts[m.get_type()] = counts.get(m.get_type(), 0) + 1
        return {k: v / seconds for k, v in counts.items()}

    h.send("request_data_stream", 1, 1, M.MAV_DATA_STREAM_EXTRA1, 25, 1)
    r = rates()
    assert r["ATTITUDE"] == pytest.approx(25, abs=1) and r["VFR_HUD"] == pytest.approx(4, abs=1)
    h.send("request_data_stream", 1, 1, M.MAV_DATA_STREAM_ALL, 4, 1)      # what MAVProxy sends
    r = rates()
    assert all(r[k] == pytest.approx(4, abs=1) for k in ("ATTITUDE", "VFR_HUD", "GLOBAL_POSITION_INT",
                                                          "SYS_STATUS"))
    h.send("request_data_stream", 1, 1, M.MAV_DATA_STREAM_ALL, 0, 0)      # stop all
    r = rates()
    assert set(r) == {"HEARTBEAT"} and r["HEARTBEAT"] == pytest.approx(1, abs=0.5)


def test_request_message(h, cmd):
    ack = cmd(h, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_HOME_POSITION)
    assert ack.result == M.MAV_RESULT_FAILED                                    # no home yet
    h.ready()
    assert cmd(h, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION).result == ACCEPTED
    av = h.one("AUTOPILOT_VERSION")
    for cap in (M.MAV_PROTOCOL_CAPABILITY_MISSION_INT, M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT,
                M.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT, M.MAV_PROTOCOL_CAPABILITY_MAVLINK2,
                M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED,
                M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT,
                M.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE, M.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY):
        assert av.capabilities & cap, cap
    assert not av.capabilities & M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE      # C-cast encoding
    for mid, name in ((M.MAVLINK_MSG_ID_HOME_POSITION, "HOME_POSITION"),
                      (M.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN, "GPS_GLOBAL_ORIGIN"),
                      (M.MAVLINK_MSG_ID_SYS_STATUS, "SYS_STATUS"),
                      (M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, "EXTENDED_SYS_STATE"),
                      (M.MAVLINK_MSG_ID_HIL_STATE_QUATERNION, "HIL_STATE_QUATERNION")):
        assert cmd(h, M.MAV_CMD_REQUEST_MESSAGE, mid).result == ACCEPTED, name
        assert len(h.take(name)) >= 1, name
    origin = h.ap.origin
    h.command(M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN)
    go = h.one("GPS_GLOBAL_ORIGIN")
    assert abs(go.latitude / 1e7 - origin.lat_deg) < 1e-6
    assert cmd(h, M.MAV_CMD_REQUEST_MESSAGE, 9999).result == M.MAV_RESULT_FAILED
    assert cmd(h, M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, 1).result == ACCEPTED
    assert h.one("AUTOPILOT_VERSION").capabilities == av.capabilities
    h.send("autopilot_version_request", 1, 1)            # the deprecated message: same answer
    assert h.one("AUTOPILOT_VERSION").capabilities == av.capabilities
    h.send("autopilot_version_request", 9, 1)            # another vehicle's
    h.none("AUTOPILOT_VERSION")


def test_preflight_calibration_and_unknown_commands(h, cmd):
    h.ready()
    assert cmd(h, M.MAV_CMD_PREFLIGHT_CALIBRATION, 1).result == ACCEPTED
    cmd(h, M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert cmd(h, M.MAV_CMD_PREFLIGHT_CALIBRATION, 1).result == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert cmd(h, 31000).result == M.MAV_RESULT_UNSUPPORTED
    assert cmd(h, M.MAV_CMD_DO_SET_CAM_TRIGG_INTERVAL).result == M.MAV_RESULT_UNSUPPORTED   # ArduPilot has no handler


def test_commands_for_another_vehicle_get_no_ack(h):
    h.send("command_long", 2, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    h.send("command_long", 1, 42, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    h.send("command_int", 2, 1, 0, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 0, 10)
    h.none("COMMAND_ACK")
    h.send("command_long", 0, 0, M.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0)   # broadcast: ours
    assert h.one("COMMAND_ACK").result == ACCEPTED


# -- guided and pilot inputs --------------------------------------------------------------------
POS_ONLY = 0xDF8            # SET_POSITION_TARGET type_mask: position used; velocity, accel, yaw, rate ignored
VEL_ONLY = 0xDC7            # velocity used
POS_YAW = 0x9F8             # position and yaw


def local_target(h: Harness, frame: int, mask: int, pos=(0.0, 0.0, 0.0), vel=(0.0, 0.0, 0.0), yaw=0.0,
                 yaw_rate=0.0, target=(1, 1)) -> None:
    h.send("set_position_target_local_ned", 0, *target, frame, mask, *pos, *vel, 0, 0, 0, yaw, yaw_rate)


def test_set_position_target_local_ned_position_velocity_and_frames():
    h = Harness().flying(10.0)
    start = h.ap.position_ned
    goal = (start[0] + 8.0, start[1] - 4.0, start[2] - 3.0)
    local_target(h, M.MAV_FRAME_LOCAL_NED, POS_YAW, goal, yaw=math.radians(90))
    h.run(12.0)
    assert float(((h.ap.position_ned - goal) ** 2).sum()) ** 0.5 < 0.5
    assert h.ap.euler[2] == pytest.approx(math.radians(90), abs=0.05)
    # offsets from here; NaN in the fields the mask ignores is fine
    here = h.ap.position_ned
    local_target(h, M.MAV_FRAME_LOCAL_OFFSET_NED, POS_ONLY, (0.0, 5.0, 0.0), vel=(NAN, NAN, NAN), yaw=NAN)
    h.run(10.0)
    assert h.ap.position_ned[1] - here[1] == pytest.approx(5.0, abs=0.5)
    assert not any("non-finite" in t for t in h.texts())
    # velocity: 2 m/s north
    local_target(h, M.MAV_FRAME_LOCAL_NED, VEL_ONLY, (NAN, NAN, NAN), vel=(2.0, 0.0, 0.0), yaw=NAN)
    h.run(3.0)
    assert h.ap.velocity_ned[0] == pytest.approx(2.0, abs=0.3)
    # body frame: the vehicle faces east, so body-forward is east
    local_target(h, M.MAV_FRAME_BODY_OFFSET_NED, VEL_ONLY, vel=(1.5, 0.0, 0.0))
    h.run(3.0)
    assert h.ap.velocity_ned[1] == pytest.approx(1.5, abs=0.3) and abs(h.ap.velocity_ned[0]) < 0.3


def test_set_position_target_refusals():
    h = Harness().flying(10.0)
    held = h.ap.position_ned
    local_target(h, M.MAV_FRAME_LOCAL_NED, POS_ONLY, (NAN, 0.0, -10.0))
    local_target(h, M.MAV_FRAME_LOCAL_NED, VEL_ONLY, vel=(INF, 0.0, 0.0))
    texts = h.texts()
    assert sum("non-finite" in t for t in texts) == 2, texts
    local_target(h, M.MAV_FRAME_GLOBAL, POS_ONLY, (1.0, 1.0, 1.0))             # not a local frame
    assert any("frame" in t for t in h.texts())
    local_target(h, M.MAV_FRAME_LOCAL_NED, POS_ONLY, (50.0, 0.0, -10.0), target=(3, 1))   # another vehicle
    h.run(3.0)
    assert float(((h.ap.position_ned - held) ** 2).sum()) ** 0.5 < 0.5
    h.command(M.MAV_CMD_DO_SET_MODE, CUSTOM, Mode.BRAKE)                      # holds, no pilot needed
    local_target(h, M.MAV_FRAME_LOCAL_NED, POS_ONLY, (50.0, 0.0, -10.0))       # not GUIDED: ignored
    h.run(3.0)
    assert float(((h.ap.position_ned - held) ** 2).sum()) ** 0.5 < 1.0


def test_set_position_target_global_int():
    h = Harness().flying(10.0)
    lat, lon = HOME_LAT - D20 / 2, HOME_LON
    h.send("set_position_target_global_int", 0, 1, 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, POS_ONLY,
           int(round(lat * 1e7)), int(round(lon * 1e7)), 14.0, 0, 0, 0, 0, 0, 0, 0, 0)
    h.run(12.0)
    assert abs(h.ap.location.lat_deg - lat) * 111_320 < 0.5
    assert h.ap.altitude_above_home_m == pytest.approx(14.0, abs=0.5)
    h.send("set_position_target_global_int", 0, 1, 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, POS_ONLY,
           950_000_000, 0, 14.0, 0, 0, 0, 0, 0, 0, 0, 0)
    h.send("set_position_target_global_int", 0, 1, 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, POS_ONLY,
           int(lat * 1e7), int(lon * 1e7), NAN, 0, 0, 0, 0, 0, 0, 0, 0)
    texts = h.texts()
    assert any("latitude" in t for t in texts) and any("non-finite" in t for t in texts)


def quaternion(roll: float, pitch: float, yaw: float) -> list[float]:
    cr, sr, cp, sp = math.cos(roll / 2), math.sin(roll / 2), math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return [cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy]


def test_set_attitude_target():
    h = Harness().flying(10.0)
    yaw = h.ap.euler[2]
    h.send("set_attitude_target", 0, 1, 1, 0x07, quaternion(math.radians(10), 0.0, yaw), 0, 0, 0, 0.5)
    h.run(0.8)
    assert h.ap.euler[0] == pytest.approx(math.radians(10), abs=math.radians(2))
    assert h.ap.altitude_above_home_m == pytest.approx(10.0, abs=1.0)          # thrust 0.5: hold height
    for bad in ([NAN, 0, 0, 0], [0, 0, 0, 0]):
        h.send("set_attitude_target", 0, 1, 1, 0x07, bad, 0, 0, 0, 0.5)
    h.send("set_attitude_target", 0, 1, 1, 0x87, [1, 0, 0, 0], 0.1, 0, 0, 0.5)  # rates only
    texts = h.texts()
    assert sum("SET_ATTITUDE_TARGET" in t for t in texts) == 3, texts


def test_manual_control_sticks():
    h = Harness().ready()
    pilot = h.server.sim.pilot
    h.send("manual_control", 1, 500, -250, 700, 100, 0)
    assert (pilot.pitch, pilot.roll, pilot.throttle, pilot.yaw) == (-0.5, -0.25, 0.7, 0.1)
    h.send("manual_control", 1, 32767, 32767, 300, 32767, 0)          # INT16_MAX: axis not given
    assert (pilot.pitch, pilot.roll, pilot.throttle, pilot.yaw) == (-0.5, -0.25, 0.3, 0.1)
    h.send("manual_control", 1, 0, 0, -100, 0, 0)                      # negative thrust: dropped
    h.send("manual_control", 4, 0, 0, 900, 0, 0)                       # another vehicle
    assert pilot.throttle == 0.3 and pilot.pitch == -0.5
    h.run(3.5)                                                          # RC_OVERRIDE_TIME: released
    assert (pilot.pitch, pilot.roll, pilot.throttle, pilot.yaw) == (0.0, 0.0, 0.0, 0.0)


def test_rc_channels_override():
    h = Harness().ready()
    pilot = h.server.sim.pilot

    def override(*chans, target=(1, 1)):
        chans = list(chans) + [65535] * (8 - len(chans))
        h.send("rc_channels_override", *target, *chans)

    override(1600, 1400, 1700, 1500)
    assert (pilot.roll, pilot.pitch, pilot.throttle, pilot.yaw) == pytest.approx((0.2, -0.2, 0.7, 0.0))
    override(65535, 0, 3000, 1250)                                      # ignore, release, invalid, set
    assert (pilot.roll, pilot.pitch, pilot.throttle, pilot.yaw) == pytest.approx((0.2, -0.2, 0.7, -0.5))
    override(1000, 1000, 1000, 1000, target=(9, 1))
    assert pilot.throttle == pytest.approx(0.7)


def test_gcs_heartbeat_tracking_and_timesync(h):
    peer = h.memory.peer
    h.run(1.0)
    assert h.ap.last_gcs_heartbeat_s is None
    other = M.MAVLink(None, srcSystem=42, srcComponent=1)
    h.send("heartbeat", M.MAV_TYPE_ONBOARD_CONTROLLER, M.MAV_AUTOPILOT_INVALID, 0, 0, 0, enc=other)
    assert h.ap.last_gcs_heartbeat_s is None and not peer.is_gcs        # not SYSID_MYGCS
    h.send("heartbeat", M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    assert h.ap.last_gcs_heartbeat_s == pytest.approx(h.ap.time_s) and peer.is_gcs
    assert peer.last_heartbeat_wall == h.now
    h.send("timesync", 0, 123_456)
    ts = h.one("TIMESYNC")
    assert ts.ts1 == 123_456 and ts.tc1 == h.server.sim.time_us * 1000
    h.send("timesync", 5, 6)                                            # a reply: not answered
    h.none("TIMESYNC")


def test_own_echo_and_garbage_are_dropped(h):
    echo = M.MAVLink(None, srcSystem=1, srcComponent=1)                # our own identity
    h.send("command_long", 1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0, enc=echo)
    h.none("COMMAND_ACK")
    peer = h.memory.peer
    frame = h.enc.command_long_encode(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0).pack(h.enc)
    bad_crc = frame[:-1] + bytes([frame[-1] ^ 0xFF])
    h.server.receive(peer, b"\xfd\x09garbage" + bad_crc + frame[:7])     # noise, bad CRC, a truncated start
    h.none("COMMAND_ACK")
    h.server.receive(peer, frame[7:] + frame)                           # ...its rest, then a whole one
    assert len(h.take("COMMAND_ACK")) == 2
    assert h.server.stats["handler_errors"] == 0 and peer.parser.bad >= 1


def test_absurd_guided_targets_are_refused_and_the_vehicle_holds():
    h = Harness().flying(10.0)
    held = h.ap.position_ned
    local_target(h, M.MAV_FRAME_LOCAL_NED, POS_ONLY, (1e38, -1e38, -1e38))
    h.send("set_position_target_global_int", 0, 1, 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, POS_ONLY,
           int(HOME_LAT * 1e7), int(HOME_LON * 1e7), 1e38, 0, 0, 0, 0, 0, 0, 0, 0)
    local_target(h, M.MAV_FRAME_LOCAL_NED, VEL_ONLY, vel=(1e38, 0.0, 0.0))
    local_target(h, M.MAV_FRAME_LOCAL_NED, 0xDC0, tuple(held), vel=(3e5, 0.0, 0.0))   # position + huge feed-forward
    texts = h.texts()
    assert sum("too far" in t for t in texts) == 2 and sum("velocity too high" in t for t in texts) == 2, texts
    assert h.command(M.MAV_CMD_DO_REPOSITION, -1, 1, 0, 0, HOME_LAT, HOME_LON, 1e30).result == M.MAV_RESULT_DENIED
    # a yaw rate far beyond ATC_RATE_Y_MAX spins at that limit and the vehicle keeps its height
    local_target(h, M.MAV_FRAME_LOCAL_NED, 0x5F8, tuple(held), yaw_rate=1e38)
    h.run(5.0)
    assert float(((h.ap.position_ned - held) ** 2).sum()) ** 0.5 < 1.0
    assert h.server.stats["handler_errors"] == 0


def test_encoder_sends_out_of_range_floats_as_inf_like_a_c_cast(h):
    data = h.server.link.encoder.position_target_local_ned(0, 1, 0, 1e39, -1e300, 1.0, 0, 0, 0, 0, 0, 0, NAN, 0)
    (m,) = h.parser.parse_buffer(data)
    assert (m.x, m.y, m.z) == (INF, -INF, 1.0) and math.isnan(m.yaw)


def test_parser_drops_a_frame_that_fails_to_decode_and_keeps_the_rest():
    from sitl.mavlink.codec import Parser
    parser = Parser()
    enc = M.MAVLink(None, srcSystem=255, srcComponent=190)
    frames = [enc.heartbeat_encode(6, 8, 0, 0, 0).pack(enc) for _ in range(3)]
    decode, calls = parser.mav.decode, []

    def failing(buf):
        calls.append(1)
        if len(calls) == 2:
            raise struct.error("unpack requires a buffer of 9 bytes")
        return decode(buf)

    parser.mav.decode = failing
    assert len(parser.feed(b"".join(frames))) == 2 and parser.bad == 1


def test_udp_parser_does_not_let_a_truncated_frame_swallow_the_next_datagrams():
    from sitl.mavlink.codec import Parser
    enc = M.MAVLink(None, srcSystem=255, srcComponent=190)
    command = enc.command_long_encode(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0).pack(enc)
    big = enc.statustext_encode(6, b"x" * 50).pack(enc)
    garbage = b"\xfd\xff\x00\x00\x07\x01\x01\x00\x00\x00"    # a v2 header claiming a 255-byte payload
    stream, udp = Parser(), Parser(datagrams=True)
    for parser in (stream, udp):
        assert parser.feed(garbage) == []
    assert stream.feed(command) == []                          # as a byte stream: swallowed
    assert [m.get_type() for m in udp.feed(command)] == ["COMMAND_LONG"]
    assert udp.bad == 1
    # a frame split across two datagrams still joins up
    assert udp.feed(big[:20]) == [] and [m.get_type() for m in udp.feed(big[20:] + command)] == \
        ["STATUSTEXT", "COMMAND_LONG"]


# -- MAVLink FTP -----------------------------------------------------------------------------
def _ftp(h: Harness, seq: int, opcode: int, data: bytes = b"", session: int = 0, target=(1, 1)):
    payload = struct.pack("<HBBBBBBI", seq, session, opcode, len(data), 0, 0, 0, 0) + data
    h.send("file_transfer_protocol", 0, *target, list(payload.ljust(251, b"\0")))
    return h.take("FILE_TRANSFER_PROTOCOL")


def _ftp_reply(msg):
    seq, session, opcode, size, req, _burst, _pad, offset = struct.unpack_from("<HBBBBBBI", bytes(msg.payload))
    return seq, session, opcode, size, req, bytes(msg.payload)[12:12 + size]


@pytest.mark.parametrize("opcode, reply, error", [
    (4, 129, 10),           # OpenFileRO "@PARAM/param.pck" -> NAK FileNotFound (MAVProxy falls back)
    (3, 129, 10),           # ListDirectory -> FileNotFound
    (14, 129, 10),          # CalcFileCRC32 -> FileNotFound
    (6, 129, 9),            # CreateFile -> FileProtected
    (5, 129, 4),            # ReadFile without a session -> InvalidSession
    (15, 129, 4),           # BurstReadFile -> InvalidSession
    (1, 128, None),         # TerminateSession -> ACK
    (2, 128, None),         # ResetSessions -> ACK
    (77, 129, 7),           # nonsense opcode -> UnknownCommand
])
def test_ftp_requests_are_answered_as_by_an_empty_read_only_file_system(h, opcode, reply, error):
    got = _ftp(h, 41, opcode, b"@PARAM/param.pck?withdefaults=1", session=3)
    assert len(got) == 1
    m = got[0]
    assert (m.target_system, m.target_component, m.target_network) == (GCS_SYS, GCS_COMP, 0)
    seq, session, op, size, req, data = _ftp_reply(m)
    assert (seq, session, op, req) == (42, 3, reply, opcode)
    assert data == (b"" if error is None else bytes([error]))


def test_ftp_for_another_vehicle_or_replies_are_ignored(h):
    assert _ftp(h, 1, 4, b"x", target=(7, 1)) == []
    assert _ftp(h, 1, 128) == []                     # an ACK is not a request
    seq, *_ = _ftp_reply(_ftp(h, 65535, 4, b"x")[0])
    assert seq == 0                                  # the sequence number wraps
    h.send("file_transfer_protocol", 0, 1, 1, [0] * 251)   # opcode None
    assert _ftp_reply(h.one("FILE_TRANSFER_PROTOCOL"))[2] == 129
    assert h.server.stats["handler_errors"] == 0
