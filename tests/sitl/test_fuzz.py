"""Fuzzing the SITL over a real UDP socket: garbage must never stop the loop.

For ``FUZZ_S`` seconds of wall time a seeded generator sends random bytes, truncated
frames, frames with a corrupted CRC or payload, MAVLink 1 and 2 frames of random message
types with random field values (NaN, inf, absurd numbers), random COMMAND_LONG /
COMMAND_INT, protocol messages (parameters, missions, guided targets, pilot input) and
messages addressed to other systems, single or several per datagram and split across
datagrams.  Afterwards the loop must still be running without a handler error or a
logged traceback, stream heartbeats and answer REQUEST_MESSAGE.
"""
from __future__ import annotations

import logging
import math
import socket
import time

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.testing import sitl_server

M = mavlink
SEED = 20_261_213
FUZZ_S = 10.0
SPEEDUP = 10.0
VERIFIER_COMPID = 250
FLY_EVERY_S = 1.0                # wall seconds between the fuzzer's own GUIDED/arm/takeoff
INT_RANGES = {"int8_t": (-2**7, 2**7 - 1), "uint8_t": (0, 2**8 - 1), "int16_t": (-2**15, 2**15 - 1),
              "uint16_t": (0, 2**16 - 1), "int32_t": (-2**31, 2**31 - 1), "uint32_t": (0, 2**32 - 1),
              "int64_t": (-2**63, 2**63 - 1), "uint64_t": (0, 2**64 - 1)}
SPECIAL_FLOATS = (math.nan, math.inf, -math.inf, 0.0, -0.0, 1.0, -1.0, 0.5, 1e38, -1e38, 3.4e38,
                  1e-45, 1e7, -1e7, 65535.0, 21196.0, 2.0**31)
FLOAT32_MAX = 3.4028234e38
# what the services handle, sent more often than the ~300 other message types
PROTOCOL = ("HEARTBEAT", "SET_MODE", "COMMAND_LONG", "COMMAND_INT", "PARAM_REQUEST_LIST",
            "PARAM_REQUEST_READ", "PARAM_SET", "MISSION_COUNT", "MISSION_ITEM", "MISSION_ITEM_INT",
            "MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_REQUEST_LIST", "MISSION_CLEAR_ALL",
            "MISSION_SET_CURRENT", "MISSION_WRITE_PARTIAL_LIST", "MISSION_ACK",
            "SET_POSITION_TARGET_LOCAL_NED", "SET_POSITION_TARGET_GLOBAL_INT", "SET_ATTITUDE_TARGET",
            "MANUAL_CONTROL", "RC_CHANNELS_OVERRIDE", "TIMESYNC", "REQUEST_DATA_STREAM",
            "FILE_TRANSFER_PROTOCOL")
COMMANDS = (400, 176, 22, 21, 20, 300, 192, 178, 179, 410, 511, 512, 520, 241, 115, 246, 183, 31000)


class Fuzzer:
    """Seeded generator of hostile datagrams."""

    def __init__(self, rng: np.random.Generator, param_names: list[str]) -> None:
        self.rng = rng
        self.param_names = param_names
        # not SETUP_SIGNING: a random key addressed to the vehicle switches signing on and
        # (rightly) locks the unsigned verifier out; tests/sitl/test_signing.py fuzzes it
        self.classes = sorted((c for c in M.mavlink_map.values() if c.id != M.MAVLINK_MSG_ID_SETUP_SIGNING),
                              key=lambda c: c.id)
        self.by_name = {c.msgname: c for c in self.classes}
        self.encoders = [M.MAVLink(None, srcSystem=s, srcComponent=c)
                         for s, c in ((255, 190), (255, 230), (1, 1), (42, 1), (0, 0), (200, 158))]

    # -- values -------------------------------------------------------------------
    def number(self, ftype: str):
        rng = self.rng
        if ftype in ("float", "double"):
            if rng.random() < 0.5:
                return SPECIAL_FLOATS[rng.integers(len(SPECIAL_FLOATS))]
            if ftype == "double" and rng.random() < 0.2:
                return float(rng.choice((1e300, -1e300, 1e-300)))
            return float(np.clip(rng.normal(0.0, 10.0 ** rng.integers(0, 9)), -FLOAT32_MAX, FLOAT32_MAX))
        lo, hi = INT_RANGES[ftype]
        pick = rng.random()
        if pick < 0.3:
            return (lo, hi, 0, 1, max(lo, -1))[rng.integers(5)]
        if pick < 0.6:
            return int(rng.integers(max(lo, -300), min(hi, 300) + 1))
        return int(rng.integers(lo, hi, endpoint=True, dtype=np.uint64 if lo == 0 else np.int64))

    def field(self, ftype: str, length: int):
        if ftype == "char":
            if self.rng.random() < 0.3 and self.param_names:
                return self.param_names[self.rng.integers(len(self.param_names))].encode()[:length]
            return bytes(self.rng.integers(0, 256, length, dtype=np.uint8))
        if length:
            return [self.number(ftype) for _ in range(length)]
        return self.number(ftype)

    def message(self, cls) -> object:
        lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths))
        kw = {name: self.field(ftype, lengths[name]) for name, ftype in zip(cls.fieldnames, cls.fieldtypes)}
        for name in ("target_system", "target"):
            if name in kw and self.rng.random() < 0.7:
                kw[name] = (1, 0, 1)[self.rng.integers(3)]
        if "target_component" in kw and self.rng.random() < 0.7:
            kw["target_component"] = (1, 0)[self.rng.integers(2)]
        if cls.msgname in ("COMMAND_LONG", "COMMAND_INT") and self.rng.random() < 0.7:
            kw["command"] = COMMANDS[self.rng.integers(len(COMMANDS))]
        if cls.msgname == "PARAM_SET" and self.rng.random() < 0.5:
            kw["param_id"] = self.param_names[self.rng.integers(len(self.param_names))].encode()
        msg = cls(**kw)
        return keep_heartbeat(msg)

    # -- frames -----------------------------------------------------------------------
    def valid_frame(self) -> bytes:
        rng = self.rng
        if rng.random() < 0.6:
            cls = self.by_name[PROTOCOL[rng.integers(len(PROTOCOL))]]
        else:
            cls = self.classes[rng.integers(len(self.classes))]
        enc = self.encoders[rng.integers(len(self.encoders))]
        msg = self.message(cls)
        v1 = cls.id < 256 and rng.random() < 0.2
        data = msg.pack(enc, force_mavlink1=v1)
        enc.seq = (enc.seq + 1) % 256
        return data

    def datagram(self) -> bytes:
        rng = self.rng
        kind = rng.random()
        if kind < 0.10:                                            # noise
            return bytes(rng.integers(0, 256, rng.integers(1, 300), dtype=np.uint8))
        frame = self.valid_frame()
        if kind < 0.20:                                            # truncated
            return frame[:rng.integers(1, len(frame))]
        if kind < 0.30:                                            # corrupted CRC or payload byte
            b = bytearray(frame)
            i = rng.integers(1, len(b))
            b[i] ^= int(rng.integers(1, 256))
            return bytes(b)
        if kind < 0.40:                                            # several, with noise between
            parts = [frame] + [self.valid_frame() for _ in range(rng.integers(1, 5))]
            parts.insert(rng.integers(len(parts)), bytes(rng.integers(0, 256, 7, dtype=np.uint8)))
            return b"".join(parts)
        return frame


def keep_heartbeat(msg):
    """The one *valid* request not sent: SET_MESSAGE_INTERVAL HEARTBEAT -1 would (as on
    ArduPilot) legitimately stop the heartbeats this test then checks."""
    if msg.get_type() in ("COMMAND_LONG", "COMMAND_INT") and msg.command == M.MAV_CMD_SET_MESSAGE_INTERVAL:
        if finite_int(msg.param1) == M.MAVLINK_MSG_ID_HEARTBEAT:
            msg.param1 = float(M.MAVLINK_MSG_ID_ATTITUDE)
    return msg


def finite_int(v: float) -> int | None:
    return int(v) if math.isfinite(v) else None


class Listener:
    """The fuzzer's UDP socket and a parser for what the SITL sends back."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        self.parser = M.MAVLink(None)
        self.parser.robust_parsing = True
        self.vehicle = None
        # a component id none of the fuzzer's encoders uses: its acks are told apart from
        # replies to fuzz still queued in the vehicle's socket
        self.enc = M.MAVLink(None, srcSystem=255, srcComponent=VERIFIER_COMPID)

    def drain(self) -> list:
        msgs = []
        while True:
            try:
                data, addr = self.sock.recvfrom(65535)
            except (BlockingIOError, ConnectionRefusedError):
                return msgs
            self.vehicle = addr
            msgs.extend(m for m in (self.parser.parse_buffer(data) or []) if m.get_type() != "BAD_DATA")

    def send(self, data: bytes) -> None:
        if self.vehicle is not None:
            try:
                self.sock.sendto(data, self.vehicle)
            except OSError:                 # buffer full: the datagram is lost, as on a real link
                pass

    def wait(self, condition, timeout: float) -> list:
        end, seen = time.monotonic() + timeout, []
        while time.monotonic() < end:
            got = [m for m in self.drain() if condition(m)]
            if got:
                return got
            time.sleep(0.01)
        return seen

    def fly(self) -> None:
        """GUIDED, arm, take off (valid commands amid the fuzz)."""
        for command, params in ((M.MAV_CMD_DO_SET_MODE, (M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4)),
                                (M.MAV_CMD_COMPONENT_ARM_DISARM, (1,)),
                                (M.MAV_CMD_NAV_TAKEOFF, (0, 0, 0, 0, 0, 0, 20))):
            p = list(params) + [0.0] * (7 - len(params))
            self.send(self.enc.command_long_encode(1, 1, command, 0, *p).pack(self.enc))

    def request(self, message_id: int, reply: str, timeout: float = 5.0):
        """REQUEST_MESSAGE (resent each second) -> the message and an ACCEPTED COMMAND_ACK."""
        end = time.monotonic() + timeout
        got, ack = None, None
        while time.monotonic() < end and (got is None or ack is None):
            msg = self.enc.command_long_encode(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, message_id, 0, 0, 0, 0, 0, 0)
            self.send(msg.pack(self.enc))
            for m in self.wait(lambda m: m.get_type() in (reply, "COMMAND_ACK"), 1.0):
                if m.get_type() == reply:
                    got = m
                elif m.command == M.MAV_CMD_REQUEST_MESSAGE and m.target_component == VERIFIER_COMPID:
                    ack = m
        return got, ack


def test_fuzz_loop_survives_and_still_answers(caplog):
    caplog.set_level(logging.WARNING)
    listener = Listener()
    with sitl_server(listener.port, speedup=SPEEDUP) as sitl:
        server = sitl.server
        assert listener.wait(lambda m: m.get_type() == "HEARTBEAT", 30), "no heartbeat before fuzzing"
        fuzz = Fuzzer(np.random.default_rng(SEED), list(server.store.names))
        sent, heartbeats_during, flights, highest = 0, 0, 0, 0.0
        start = time.monotonic()
        end = start + 60.0
        ready = False
        while time.monotonic() < end:
            if not ready and server.sim.autopilot.position_ok:
                # fuzzed while the filter aligned (~30 s of vehicle time); now FUZZ_S more
                # with a vehicle that can fly, however slow the machine made the boot
                ready, start = True, time.monotonic()
                end = start + FUZZ_S
            if ready and time.monotonic() > start + flights * FLY_EVERY_S:
                listener.fly()           # get airborne again, so the flight-time handlers see fuzz too
                flights += 1
            for _ in range(20):
                listener.send(fuzz.datagram())
                sent += 1
            heartbeats_during += sum(m.get_type() == "HEARTBEAT" for m in listener.drain())
            highest = max(highest, server.sim.autopilot.altitude_above_home_m)
            time.sleep(0.002)
        assert ready, "the vehicle never got a position estimate under fuzz"
        assert highest > 2.0, "the vehicle never flew: the flight-time handlers were not fuzzed"
        # the loop is alive, without a handler error or traceback
        assert sitl.thread.is_alive() and sitl.error is None
        assert server.stats["handler_errors"] == 0
        problems = [r for r in caplog.records if r.exc_info or r.levelno >= logging.ERROR]
        assert not problems, "\n".join(r.getMessage() for r in problems)
        peer = server.links.peers()[0]
        assert peer.parser.bad > 100 and peer.parser.good > 1000, (peer.parser.bad, peer.parser.good, sent)
        assert heartbeats_during >= 0.5 * FUZZ_S * SPEEDUP * 0.5

        # still streaming and answering, once the fuzz still queued has been read
        quiet_until = time.monotonic() + 10.0
        rx = -1
        while server.stats["rx"] != rx and time.monotonic() < quiet_until:
            rx = server.stats["rx"]
            time.sleep(0.3)
        listener.drain()
        beats = listener.wait(lambda m: m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 1, 5)
        assert beats and beats[0].autopilot == M.MAV_AUTOPILOT_ARDUPILOTMEGA
        version, ack = listener.request(M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, "AUTOPILOT_VERSION")
        assert version is not None and ack is not None and ack.result == M.MAV_RESULT_ACCEPTED, (version, ack)
        assert version.capabilities & M.MAV_PROTOCOL_CAPABILITY_MISSION_INT
        home, ack = listener.request(M.MAVLINK_MSG_ID_HOME_POSITION, "HOME_POSITION")
        assert home is not None and ack is not None and ack.result == M.MAV_RESULT_ACCEPTED, (home, ack)
        att, ack = listener.request(M.MAVLINK_MSG_ID_ATTITUDE, "ATTITUDE")
        assert att is not None and ack is not None and ack.result == M.MAV_RESULT_ACCEPTED, (att, ack)
        assert server.stats["handler_errors"] == 0
