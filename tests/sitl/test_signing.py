"""MAVLink 2 message signing, as ArduPilot does it: real sockets, real clients (pymavlink,
MAVProxy's ``signing`` module, ``skyloop run`` as a process), plus the edge cases on an
in-memory link with a fake wall clock.

Signatures are checked here with this file's own few lines of SHA-256 (not skyloop's
code): a frame's signature is the first 6 bytes of SHA-256(key + the frame up to it).
"""
from __future__ import annotations

import hashlib
import json
import socket
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot import Mode
from sitl.mavlink.links import Link, Peer
from sitl.mavlink.signing import Signing, Verdict, redact_secrets, timestamp_at, unsigned
from sitl.mavlink.signing_key import KeyFile, SigningKeyError, passphrase_key, read_key_file
from sitl.mavlink.signing_service import REPORT_PERIOD_S, SAVE_PERIOD_S
from sitl.server import SERVICE_TICKS, SitlServer
from sitl.testing import (SitlClient, SitlTimeout, config_for_tests, free_tcp_port, free_udp_port,
                          sitl_instance, sitl_server)
from tests.sitl.test_mavproxy import MavProxy
from tests.sitl.test_run import _heartbeats, _skyloop, _stop

M = mavlink
PASSPHRASE = "correct-horse-battery-staple"              # one word: MAVProxy splits on spaces
KEY = hashlib.sha256(PASSPHRASE.encode()).digest()        # as MAVProxy derives it
WRONG = hashlib.sha256(b"not the key").digest()
KEY2 = bytes(range(100, 132))
EPOCH_2015 = 1420070400
TICK_S = 0.0025
FORCE_ARM = 21196                                         # MAV_CMD_COMPONENT_ARM_DISARM param2
DEFAULT_SPEED = 1000                                      # WPNAV_SPEED, cm/s
INTRUDER = 77                                             # system id of an unsigned client


# -- an independent reading of signed frames -----------------------------------------------------
def frames(data: bytes) -> list[bytes]:
    out, i = [], 0
    while i < len(data):
        assert data[i] == 0xFD, f"not a MAVLink 2 frame: {data[i:i + 12].hex()}"
        n = 12 + data[i + 1] + (13 if data[i + 2] & 1 else 0)
        out.append(data[i:i + n])
        i += n
    return out


def signature_ok(frame: bytes, key: bytes) -> bool:
    return bool(frame[2] & 1) and hashlib.sha256(key + frame[:-6]).digest()[:6] == frame[-6:]


def link_id_and_stamp(frame: bytes) -> tuple[int, int]:
    return frame[-13], int.from_bytes(frame[-12:-6], "little")


def msgid(frame: bytes) -> int:
    return frame[7] | frame[8] << 8 | frame[9] << 16


def wall_stamp() -> int:
    return int((time.time() - EPOCH_2015) * 100_000)


def until(condition, timeout_s: float = 5.0) -> None:
    end = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < end, "condition not met in time"
        time.sleep(0.01)


def signed_connection(conn, key: bytes, link_id: int = 0):
    """Sign with ``key`` -- on a connection that already speaks MAVLink 2 (pymavlink
    forgets the key when it switches versions on the first MAVLink 2 frame it hears)."""
    assert conn.mavlink20(), "wait for a heartbeat before setting up signing"
    conn.setup_signing(key, sign_outgoing=True, link_id=link_id)
    return conn


def mavlink2_connection(device: str, source_system: int = 255):
    """A pymavlink connection that hears the vehicle, so it speaks MAVLink 2."""
    conn = mavutil.mavlink_connection(device, source_system=source_system)
    if device.startswith("udpout"):
        conn.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)   # become a peer
    assert conn.wait_heartbeat(timeout=30) is not None
    return conn


# -- in-memory bench ------------------------------------------------------------------------------
class WireLink(Link):
    """No socket: one peer; every frame sent is kept as it would go on the wire."""

    name = "wire"

    def __init__(self, host: str | None = None) -> None:
        self.sent: list[bytes] = []
        self.peer = Peer("wire", self, host=host)

    def sockets(self):
        return []

    def peers(self):
        return [self.peer]

    def send_to(self, peer, data):
        self.sent.append(self._outgoing(peer, data))


class Bench:
    """A lockstep SITL on a WireLink, a GCS encoder, a fake wall clock."""

    def __init__(self, **cfg) -> None:
        self.wire = WireLink()
        self.server = SitlServer(config_for_tests(speedup=0, **cfg), links=[self.wire])
        self.now = 1000.0
        self.server.link.wall = lambda: self.now
        self.gcs = M.MAVLink(None, srcSystem=255, srcComponent=190)

    @property
    def ap(self):
        return self.server.sim.autopilot

    def sign_with(self, key: bytes | None) -> None:
        s = self.gcs.signing
        s.secret_key, s.sign_outgoing, s.link_id, s.timestamp = key, key is not None, 0, wall_stamp()

    def frame(self, name: str, *args, mavlink1: bool = False) -> bytes:
        data = getattr(self.gcs, f"{name}_encode")(*args).pack(self.gcs, force_mavlink1=mavlink1)
        self.gcs.seq = (self.gcs.seq + 1) % 256
        return data

    def send(self, name: str, *args, mavlink1: bool = False) -> bytes:
        data = self.frame(name, *args, mavlink1=mavlink1)
        self.server.receive(self.wire.peer, data)
        return data

    def run(self, seconds: float) -> None:
        for _ in range(int(round(seconds / TICK_S))):
            self.server.step()
            self.now += TICK_S

    def take(self) -> list[bytes]:
        out = [f for data in self.wire.sent for f in frames(data)]
        self.wire.sent.clear()
        return out

    def texts(self) -> list[str]:
        self.run(TICK_S * SERVICE_TICKS)
        parser = M.MAVLink(None)
        return [m.text for f in self.take() for m in (parser.parse_buffer(f) or [])
                if m.get_type() == "STATUSTEXT"]

    def ready(self) -> "Bench":
        for _ in range(300):
            if self.ap.position_ok and self.ap.home is not None:
                self.run(0.5)
                return self
            self.run(0.1)
        raise AssertionError("no position estimate after 30 s")


def setup_signing_args(key: bytes, stamp: int | None = None):
    return (1, 1, list(key), wall_stamp() if stamp is None else stamp)


# -- 1. the right key -----------------------------------------------------------------------------
def test_right_key_client_flies_and_every_vehicle_packet_verifies():
    with sitl_instance(speedup=10) as c:
        c.wait_heartbeat()
        assert not c.server.signing.active
        c.setup_signing(KEY)
        c.recv("STATUSTEXT", 10, lambda m: m.text.startswith("Signing on"))
        assert c.server.signing.active and c.server.signing.signing.matches(KEY)
        # everything after that text was sent signed; pymavlink (key set, no unsigned
        # callback) turns any unsigned or badly signed frame into a receive error
        errors0, good0 = c.mav.mav.total_receive_errors, c.mav.mav.signing.goodsig_count
        c.set_mode("GUIDED")
        c.arm()
        c.takeoff(5)
        c.wait_altitude(5, tolerance=0.7, timeout=60)
        assert c.set_param("WPNAV_SPEED", 650) == 650
        assert c.server.sim.autopilot.params["WPNAV_SPEED"] == 650
        c.set_mode("LAND")
        c.wait_disarmed(timeout=90)
        assert c.mav.mav.total_receive_errors == errors0
        assert c.mav.mav.signing.goodsig_count - good0 > 200
        assert c.server.stats["signing_rejected"] == 0 and c.server.stats["handler_errors"] == 0


def test_vehicle_frames_signed_per_link_with_rising_wall_clock_timestamps():
    """Two links: every frame on each verifies with the key, carries that link's own id,
    and timestamps in 10 us units since 2015 that rise strictly and track the wall clock."""
    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(2)]
    try:
        for s in socks:
            s.bind(("127.0.0.1", 0))
            s.settimeout(0.2)
        outs = [f"udp:127.0.0.1:{s.getsockname()[1]}" for s in socks]
        with sitl_server(None, outs=outs, signing_key=KEY) as sitl:
            got: list[list[bytes]] = [[], []]
            end = time.monotonic() + 60
            while time.monotonic() < end and min(len(g) for g in got) < 100:
                for s, g in zip(socks, got):
                    try:
                        g.extend(frames(s.recvfrom(65535)[0]))
                    except socket.timeout:
                        pass
            assert sitl.server.signing.active
        ids = []
        for g in got:
            assert len(g) >= 100
            assert all(signature_ok(f, KEY) for f in g)
            assert not any(signature_ok(f, WRONG) for f in g)
            link_ids = {link_id_and_stamp(f)[0] for f in g}
            assert len(link_ids) == 1
            ids.append(link_ids.pop())
            stamps = [link_id_and_stamp(f)[1] for f in g]
            assert all(b > a for a, b in zip(stamps, stamps[1:]))
            assert abs(stamps[-1] - wall_stamp()) < 10 * 100_000      # within 10 s of the clock
        assert ids[0] != ids[1]
    finally:
        for s in socks:
            s.close()


# -- 2. wrong key, no key, replays ----------------------------------------------------------------
def _attack(conn, mavlink1: bool = False) -> None:
    """Everything a client would do to take over the vehicle, blind (no answers needed)."""
    mav = conn.mav

    def send(msg):
        mav.send(msg, force_mavlink1=mavlink1)

    conn.mav.srcSystem = 255
    send(mav.heartbeat_encode(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0))
    send(mav.command_long_encode(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, FORCE_ARM, 0, 0, 0, 0, 0))
    send(mav.command_long_encode(1, 1, M.MAV_CMD_DO_SET_MODE, 0, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                                 int(Mode.LAND), 0, 0, 0, 0, 0))
    send(mav.set_mode_encode(1, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, int(Mode.STABILIZE)))
    send(mav.param_set_encode(1, 1, b"WPNAV_SPEED", 1234.0, M.MAV_PARAM_TYPE_REAL32))
    if not mavlink1:                                     # MAVLink 2 only messages
        send(mav.mission_count_encode(1, 1, 2, M.MAV_MISSION_TYPE_MISSION))
        for seq in range(2):
            send(mav.mission_item_int_encode(1, 1, seq, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 16, 0, 1,
                                             0, 0, 0, 0, -353632610, 1491652300, 20, M.MAV_MISSION_TYPE_MISSION))
        send(mav.setup_signing_encode(1, 1, [0] * 32, 0))             # switch signing off
        send(mav.setup_signing_encode(1, 1, list(WRONG), wall_stamp()))   # or take it over


def test_wrong_key_unsigned_mavlink1_and_replayed_packets_change_nothing():
    conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=255)
    udp_in = free_udp_port()
    attackers = []
    try:
        port = conn.port.getsockname()[1]
        with sitl_server(None, outs=[f"udp:127.0.0.1:{port}"], udp_in_port=udp_in, signing_key=KEY) as sitl:
            good = SitlClient(conn, sitl.server)
            good.wait_heartbeat(timeout=60)
            signed_connection(conn, KEY)
            ap = sitl.server.sim.autopilot
            good.set_mode("GUIDED")
            good.arm()                                    # the vehicle can be armed ...
            assert good.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 0, FORCE_ARM).result == M.MAV_RESULT_ACCEPTED
            good.wait_disarmed(timeout=10)
            # a legitimate PARAM_SET whose exact bytes an eavesdropper keeps
            recorded = conn.mav.param_set_encode(1, 1, b"WPNAV_SPEED", 700.0, M.MAV_PARAM_TYPE_REAL32).pack(conn.mav)
            conn.write(recorded)
            good.recv("PARAM_VALUE", 5, lambda m: m.param_id == "WPNAV_SPEED" and m.param_value == 700)
            assert good.set_param("WPNAV_SPEED", 500) == 500

            unsigned_gcs = mavlink2_connection(f"udpout:127.0.0.1:{udp_in}")
            wrong_gcs = signed_connection(mavlink2_connection(f"udpout:127.0.0.1:{udp_in}"), WRONG)
            replayer = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            attackers += [unsigned_gcs, wrong_gcs]
            end = time.monotonic() + 4.0
            while time.monotonic() < end:             # ~4 s of attempts, 40 rounds
                _attack(unsigned_gcs)
                _attack(unsigned_gcs, mavlink1=True)
                _attack(wrong_gcs)
                replayer.sendto(recorded, ("127.0.0.1", udp_in))
                time.sleep(0.1)
            replayer.close()
            text = good.recv("STATUSTEXT", 15, lambda m: m.text.startswith("Signing: refused"))
            assert "no valid signature" in text.text
            good.pump(1.0)

            assert not ap.armed
            assert ap.mode == Mode.GUIDED
            assert ap.params["WPNAV_SPEED"] == 500
            assert ap.mission.count == 0
            signing = sitl.server.signing
            assert signing.active and signing.signing.matches(KEY)
            reasons = signing.rejected
            assert {"unsigned", "mavlink1", "bad signature", "replayed"} <= set(reasons), reasons
            assert sitl.server.stats["signing_rejected"] == sum(reasons.values()) > 400
            # the attackers hear the (signed) telemetry -- signing authenticates, it does not
            # hide -- but were never answered
            for a in attackers:
                end = time.monotonic() + 1.0
                while time.monotonic() < end:
                    m = a.recv_match(blocking=True, timeout=0.1)
                    assert m is None or m.get_type() not in ("COMMAND_ACK", "PARAM_VALUE", "MISSION_REQUEST_INT",
                                                "MISSION_REQUEST", "MISSION_ACK"), m
            # and the vehicle still flies for its owner
            good.arm()
            assert ap.armed
            assert sitl.server.stats["handler_errors"] == 0
    finally:
        for a in attackers:
            a.close()
        conn.close()


# -- 3. MAVProxy's signing module -----------------------------------------------------------------
def _until_accepted(mp: MavProxy, command: str, accepted: str, timeout_s: float = 60) -> None:
    """Send a MAVProxy command again until it is accepted (pre-arm checks, GPS lock)."""
    deadline = time.monotonic() + timeout_s
    while True:
        mark = len(mp.lines)
        mp.send(command)
        try:
            mp.since(mark, accepted, 3)
            return
        except AssertionError:
            if time.monotonic() > deadline:
                raise


def test_mavproxy_signing_setup_installs_the_key_then_flies_and_others_are_refused(tmp_path):
    port, udp_in = free_udp_port(), free_udp_port()
    mp = MavProxy(port, tmp_path)
    other = None
    try:
        with sitl_server(None, outs=[f"udp:127.0.0.1:{port}"], udp_in_port=udp_in, speedup=5.0) as sitl:
            ap = sitl.server.sim.autopilot
            mp.send("set param_ftp False")
            mp.expect("online system 1", 60)
            mp.expect(" parameters", 60)
            mark = len(mp.lines)
            mp.send(f"signing setup {PASSPHRASE}")
            mp.since(mark, "Setup signing key", 10)
            mp.since(mark, "AP: Signing on", 15)
            signing = sitl.server.signing
            assert signing.active and signing.signing.matches(KEY)
            mark = len(mp.lines)
            _until_accepted(mp, "mode GUIDED", "DO_SET_MODE: ACCEPTED")
            _until_accepted(mp, "arm throttle", "COMPONENT_ARM_DISARM: ACCEPTED")
            mp.send("takeoff 5")
            mp.since(mark, "NAV_TAKEOFF: ACCEPTED", 15)

            other = mavlink2_connection(f"udpout:127.0.0.1:{udp_in}", source_system=254)   # reads signed frames
            for _ in range(20):                     # a second, unsigned ground station
                other.mav.command_long_send(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, FORCE_ARM, 0, 0, 0, 0, 0)
                other.mav.command_long_send(1, 1, M.MAV_CMD_DO_SET_MODE, 0, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                                            int(Mode.LAND), 0, 0, 0, 0, 0)
                time.sleep(0.05)
            mp.since(mark, "AP: Signing: refused", 20)
            mp.since(mark, "AP: Takeoff complete", 60)
            assert ap.armed and ap.mode == Mode.GUIDED
            assert signing.rejected["unsigned"] >= 40
            assert other.recv_match(type="COMMAND_ACK", blocking=True, timeout=1.0) is None
            assert sitl.server.stats["handler_errors"] == 0
    finally:
        if other is not None:
            other.close()
        mp.close()


def test_skyloop_run_signing_passphrase_with_mavproxy_signing_key(tmp_path):
    port = free_udp_port()
    mp = MavProxy(port, tmp_path)
    proc = _skyloop(["--speedup", "5", "--no-default-outs", "--out", f"udp:127.0.0.1:{port}",
                     "--udp-in", "0", "--tcp", "0", "--wipe", "--no-log",
                     "--signing-passphrase", PASSPHRASE], tmp_path)
    try:
        mp.send("set param_ftp False")
        mp.expect("online system 1", 60)          # MAVProxy without a key reads signed frames
        mp.expect("AP: Signing: refused", 30)     # ... but its own heartbeats are refused
        mark = len(mp.lines)
        mp.send(f"signing key {PASSPHRASE}")
        mp.since(mark, "Setup signing key", 10)
        _until_accepted(mp, "mode GUIDED", "DO_SET_MODE: ACCEPTED")
        _until_accepted(mp, "arm throttle", "COMPONENT_ARM_DISARM: ACCEPTED")
        mp.send("takeoff 5")
        mp.since(mark, "AP: Takeoff complete", 60)
    finally:
        out = _stop(proc)
        mp.close()
    assert "MAVLink 2 signing on (key from the command line)" in out, out
    assert "Traceback" not in out
    assert (tmp_path / "skyloop-I0.signing").is_file()


# -- 4. where the key lives -------------------------------------------------------------------------
def test_key_kept_across_restarts_wipe_forgets_and_all_zero_key_disables(tmp_path):
    parm = tmp_path / "skyloop-I0.parm"
    keyfile = tmp_path / "skyloop-I0.signing"
    persist = dict(persist_params=True, param_file=parm)
    with sitl_instance(speedup=10, **persist) as c:
        c.wait_heartbeat()
        c.setup_signing(KEY)
        c.recv("STATUSTEXT", 10, lambda m: m.text.startswith("Signing on"))
    assert stat.S_IMODE(keyfile.stat().st_mode) == 0o600
    text = keyfile.read_text()
    assert KEY.hex() in text
    stored_stamp = int(text.split("timestamp ")[1])
    assert abs(stored_stamp - wall_stamp()) < 60 * 100_000
    assert not parm.exists() or KEY.hex() not in parm.read_text()        # not a parameter

    with sitl_instance(speedup=10, **persist) as c:       # restarted: still signed
        assert c.server.signing.active and c.server.signing.source == str(keyfile)
        assert c.server.signing.signing.timestamp > stored_stamp
        c.wait_heartbeat()
        with pytest.raises(SitlTimeout):
            c.get_param("WPNAV_SPEED", timeout=3)                          # unsigned: no answer
        signed_connection(c.mav, KEY)
        assert c.get_param("WPNAV_SPEED") == DEFAULT_SPEED
        c.mav.mav.setup_signing_send(1, 1, [0] * 32, 0)                 # signed all-zero: off
        c.recv("STATUSTEXT", 10, lambda m: m.text.startswith("Signing off"))
        until(lambda: not c.server.signing.active)          # said just before switching off
        assert not keyfile.exists()
        c.mav.disable_signing()
        assert c.get_param("WPNAV_SPEED") == DEFAULT_SPEED              # unsigned works again
        c.setup_signing(KEY2)
        c.recv("STATUSTEXT", 10, lambda m: m.text.startswith("Signing on"))
    assert KEY2.hex() in keyfile.read_text()

    with sitl_instance(speedup=10, wipe=True, **persist) as c:      # --wipe forgets the key
        assert not c.server.signing.active and not keyfile.exists()
        c.wait_heartbeat()
        assert c.get_param("WPNAV_SPEED") == DEFAULT_SPEED


def test_timestamp_starts_after_the_stored_one_and_is_saved_periodically(tmp_path):
    ahead = wall_stamp() + 3600 * 100_000                  # stored an hour ahead of the clock
    KeyFile(tmp_path / "skyloop-I0.signing").save(KEY, ahead)
    b = Bench(persist_params=True, param_file=tmp_path / "skyloop-I0.parm")
    assert b.server.signing.active
    b.run(0.5)
    sent = b.take()
    assert sent and all(signature_ok(f, KEY) for f in sent)
    assert min(link_id_and_stamp(f)[1] for f in sent) > ahead
    kf = KeyFile(tmp_path / "skyloop-I0.signing")
    assert kf.load()[1] == ahead
    b.now += SAVE_PERIOD_S + 1
    b.run(0.05)
    saved = kf.load()[1]
    assert saved > ahead
    b.run(0.5)
    b.server.close()                                        # and on close
    assert kf.load()[1] > saved


def test_damaged_key_file_stops_the_start_and_key_files_are_checked(tmp_path):
    bad = tmp_path / "skyloop-I0.signing"
    bad.write_text("key 1234\n")
    with pytest.raises(SigningKeyError, match="signing key file unusable"):
        SitlServer(config_for_tests(persist_params=True, param_file=tmp_path / "skyloop-I0.parm"))
    hexfile, rawfile, zero, junk = (tmp_path / n for n in ("k.hex", "k.bin", "zero.hex", "junk"))
    hexfile.write_text(KEY.hex() + "\n")
    rawfile.write_bytes(KEY)
    zero.write_text("00" * 32)
    junk.write_text("hello")
    assert read_key_file(hexfile) == read_key_file(rawfile) == KEY == passphrase_key(PASSPHRASE)
    with pytest.raises(SigningKeyError, match="all-zero"):
        read_key_file(zero)
    with pytest.raises(SigningKeyError, match="64 hexadecimal digits or 32 raw bytes"):
        read_key_file(junk)
    with pytest.raises(SigningKeyError, match="cannot read"):
        read_key_file(tmp_path / "missing")


@pytest.mark.parametrize("args, message", [
    (["--signing-key", "nope.hex"], "--signing-key nope.hex: cannot read"),
    (["--signing-passphrase", ""], "--signing-passphrase: expected a non-empty passphrase"),
    (["--signing-key", "k", "--signing-passphrase", "p"], "not allowed with argument"),
])
def test_bad_signing_arguments_are_clear_errors(args, message, tmp_path):
    proc = subprocess.run([sys.executable, "-m", "skyloop", "run", "--no-log", *args], capture_output=True,
                          text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr and "Traceback" not in proc.stderr


# -- 5. recordings, exports, re-simulation ---------------------------------------------------------
def _secrets() -> list[bytes]:
    return [KEY, KEY2, KEY.hex().encode(), KEY2.hex().encode(), PASSPHRASE.encode(),
            bytes(reversed(KEY)), KEY[:16], KEY2[:16]]


def _mcap_contents(path: Path) -> list[bytes]:
    """Every message, metadata value and attachment of an MCAP file, decompressed."""
    out = []
    with open(path, "rb") as f:
        reader = make_reader(f)
        for _, channel, message in reader.iter_messages():
            out.append(message.data)
        for m in reader.iter_metadata():
            out.append(json.dumps(m.metadata).encode())
        for a in reader.iter_attachments():
            out.append(a.data)
    return out


def test_recording_export_and_resim_of_a_signed_flight_hold_no_key(tmp_path):
    conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=255)
    port = conn.port.getsockname()[1]
    udp_in = free_udp_port()
    log = tmp_path / "signed.mcap"
    proc = _skyloop(["--speedup", "5", "--duration", "45", "--no-default-outs", "--out", f"udp:127.0.0.1:{port}",
                     "--udp-in", str(udp_in), "--tcp", "0", "--wipe", "--seed", "4", "--log", str(log),
                     "--signing-passphrase", PASSPHRASE], tmp_path)
    stop = threading.Event()
    intruder = mavutil.mavlink_connection(f"udpout:127.0.0.1:{udp_in}", source_system=INTRUDER)
    try:
        s = SitlClient(conn, server=None)
        s.wait_heartbeat(timeout=60)
        signed_connection(conn, KEY)
        s.recv("SYS_STATUS", 30)                       # the loop runs: telemetry signed with KEY
        s.setup_signing(KEY2)                          # a new key, sent signed with the old one
        s.recv("STATUSTEXT", 10, lambda m: m.text.startswith("Signing on"))
        # (pymavlink's packing is not thread-safe: the GCS heartbeats start after the re-key)
        threading.Thread(target=_heartbeats, args=(conn, stop), daemon=True).start()
        s.set_mode("GUIDED")
        s.arm()
        s.takeoff(6)
        for _ in range(10):                            # an unsigned client tries to land it, ...
            intruder.mav.command_long_send(1, 1, M.MAV_CMD_DO_SET_MODE, 0, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                                           int(Mode.LAND), 0, 0, 0, 0, 0)
            intruder.mav.param_set_send(1, 1, b"WPNAV_SPEED", 900.0, M.MAV_PARAM_TYPE_REAL32)
            time.sleep(0.05)
        s.wait_altitude(6, tolerance=0.5, timeout=40)
        assert s.set_param("WPNAV_SPEED", 700) == 700
        s.set_mode("LAND")
        out, _ = proc.communicate(timeout=90)          # the run ends at --duration
    finally:
        stop.set()
        if proc.poll() is None:
            out = _stop(proc)
        conn.close()
        intruder.close()
    assert proc.returncode == 0, out
    assert "Traceback" not in out

    raw = log.read_bytes()
    contents = _mcap_contents(log)
    for secret in _secrets():
        assert secret not in raw
        assert not [c for c in contents if secret in c], secret
    from tools.logs.reader import FlightLog
    flight = FlightLog(log)
    assert flight.meta("run", "signing") == "on"
    assert int(flight.meta("result", "signing_rejected")) >= 20
    assert "--signing-passphrase" in flight.meta("skyloop", "command_line")
    events = [e for e in flight.json("/events") if e.get("kind") == "signing"]
    assert any("refused" in e["text"] for e in events) and any("signing on" in e["text"] for e in events)
    parser = M.MAVLink(None)
    inbound = [m for p in flight.packets("in") for m in (parser.parse_buffer(p.data) or [])]
    setups = [m for m in inbound if m.get_type() == "SETUP_SIGNING"]
    assert len(setups) == 1 and setups[0].secret_key == [0] * 32 and setups[0].initial_timestamp == 0
    assert not [m for m in inbound if m.get_srcSystem() == INTRUDER]      # refused: not recorded
    outbound = [f for p in flight.packets("out") for f in frames(p.data)]
    signed = [f for f in outbound if f[2] & 1]
    assert len(signed) > 0.95 * len(outbound)
    assert any(signature_ok(f, KEY2) for f in signed) and any(signature_ok(f, KEY) for f in signed)

    tlog, csv_dir = tmp_path / "signed.tlog", tmp_path / "csv"
    res = subprocess.run([sys.executable, "-m", "skyloop", "export", str(log), "--tlog", str(tlog),
                          "--csv", str(csv_dir)], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    exported = tlog.read_bytes() + b"".join(p.read_bytes() for p in csv_dir.iterdir())
    for secret in _secrets():
        assert secret not in exported

    res = subprocess.run([sys.executable, "-m", "skyloop", "replay", str(log), "--resim", "--json"],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    result = json.loads(res.stdout)
    assert result["match"] is True, result
    assert result["compared"] >= 4500
    keyfile = tmp_path / "skyloop-I0.signing"
    assert KEY2.hex() in keyfile.read_text() and stat.S_IMODE(keyfile.stat().st_mode) == 0o600


def test_recorder_strips_a_key_however_the_packet_arrives():
    enc = M.MAVLink(None, srcSystem=255, srcComponent=190)
    setup = enc.setup_signing_encode(1, 1, list(KEY), 123456789).pack(enc)
    hb = enc.heartbeat_encode(6, 8, 0, 0, 0).pack(enc)
    for data in (setup, hb + setup + hb, setup[:30], b"\x00junk" + setup[:-3]):
        clean = redact_secrets(data)
        assert KEY not in clean and KEY[:8] not in clean
        assert (123456789).to_bytes(8, "little") not in clean
    whole = M.MAVLink(None).parse_buffer(redact_secrets(hb + setup + hb))
    assert [m.get_type() for m in whole] == ["HEARTBEAT", "SETUP_SIGNING", "HEARTBEAT"]
    assert whole[1].secret_key == [0] * 32 and whole[1].target_system == 1
    assert redact_secrets(hb) == hb


def test_replay_sends_frames_unsigned():
    s = Signing()
    s.install(KEY)
    enc = M.MAVLink(None, srcSystem=1, srcComponent=1)
    plain = enc.attitude_encode(1, 0.1, 0.2, 0.3, 0, 0, 0).pack(enc)
    signed = s.sign(0, plain)
    assert signature_ok(signed, KEY) and unsigned(signed) == plain and unsigned(plain) == plain


# -- robustness and policy, in memory ------------------------------------------------------------
def test_nothing_a_client_sends_about_signing_raises_out_of_the_loop():
    b = Bench()
    good = b.frame("setup_signing", *setup_signing_args(KEY))
    bad_len = bytearray(good)
    bad_len[1] = 200                                      # claims a longer payload
    ts_overflow = b.frame("setup_signing", 1, 1, list(KEY), (1 << 64) - 1)
    for i, data in enumerate((bytes(bad_len), good[:20], good[:25] + good[:7], b"\xfd\x01\x01" * 50, bytes(300),
                              b.frame("setup_signing", 7, 1, list(KEY), 1),          # another vehicle's
                              ts_overflow)):
        b.server.receive(Peer(f"p{i}", b.wire), data)   # a peer each: a stuck fragment swallows no other
        b.run(0.01)
    assert not b.server.signing.active
    assert "Signing: malformed SETUP_SIGNING ignored" in b.texts()
    b.server.receive(b.wire.peer, good)
    assert b.server.signing.active
    b.sign_with(KEY)
    signed = b.frame("heartbeat", 6, 8, 0, 0, 0)
    rekey = b.frame("setup_signing", *setup_signing_args(WRONG))
    for i, data in enumerate((signed[:-1], signed + b"\x00", bytes(signed[:-6]) + b"\xff" * 6, signed[:-13],
                              rekey[:-6] + bytes(6))):              # a re-key with a forged signature
        b.server.receive(Peer(f"q{i}", b.wire), data)
        b.run(0.01)
    assert b.server.signing.signing.matches(KEY)
    assert b.server.stats["handler_errors"] == 0


def test_setup_signing_refused_while_armed():
    b = Bench().ready()
    b.send("command_long", 1, 1, M.MAV_CMD_DO_SET_MODE, 0, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, int(Mode.GUIDED),
           0, 0, 0, 0, 0)
    b.send("command_long", 1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    b.run(0.1)
    assert b.ap.armed
    b.send("setup_signing", *setup_signing_args(KEY))
    assert "ERROR: Won't setup signing when armed" in b.texts()
    assert not b.server.signing.active


def signing_texts(b: Bench) -> list[str]:
    return [t for t in b.texts() if t.startswith("Signing")]


def test_refusals_reported_at_most_once_per_period_with_counts():
    b = Bench(signing_key=KEY)
    b.run(0.1)
    b.take()
    for _ in range(50):
        b.send("heartbeat", 6, 8, 0, 0, 0)
    assert signing_texts(b) == ["Signing: refused 50 packets: no valid signature"]
    for _ in range(30):
        b.send("heartbeat", 6, 8, 0, 0, 0)
        b.run(0.1)                                      # 3 s: within the period
    assert not signing_texts(b)
    b.now += REPORT_PERIOD_S
    assert signing_texts(b) == ["Signing: refused 30 packets: no valid signature"]
    assert b.server.signing.rejected == {"unsigned": 80}
    b.now += 2 * REPORT_PERIOD_S
    assert not signing_texts(b)                                # quiet when nothing is refused


def test_radio_status_passes_unsigned_mavlink1_does_not():
    b = Bench(signing_key=KEY)
    b.send("radio_status", 200, 190, 100, 50, 40, 0, 0)
    b.send("heartbeat", 6, 8, 0, 0, 0, mavlink1=True)
    b.send("command_long", 1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0, mavlink1=True)
    assert b.server.signing.allowed_unsigned == 1
    assert b.server.signing.rejected == {"mavlink1": 2}
    b.run(0.05)
    assert not [f for f in b.take() if msgid(f) == M.MAVLINK_MSG_ID_AUTOPILOT_VERSION]


def test_a_fresh_stream_more_than_a_minute_old_is_stale():
    s = Signing()
    s.install(KEY)
    enc = M.MAVLink(None, srcSystem=255, srcComponent=190)
    enc.signing.secret_key, enc.signing.sign_outgoing = KEY, True
    enc.signing.timestamp = wall_stamp() - 61 * 100_000
    assert s.check(enc.heartbeat_encode(6, 8, 0, 0, 0).pack(enc)) is Verdict.STALE
    enc.signing.timestamp = wall_stamp() - 30 * 100_000
    frame = enc.heartbeat_encode(6, 8, 0, 0, 0).pack(enc)
    assert s.check(frame) is Verdict.SIGNED
    assert s.check(frame) is Verdict.REPLAYED
    assert s.timestamp >= timestamp_at(time.time()) - 100_000


@pytest.mark.parametrize("trusted", [False, True])
def test_local_tcp_exception_only_when_asked(trusted):
    tcp = free_tcp_port()
    with sitl_server(None, tcp_port=tcp, signing_key=KEY, signing_trust_local_tcp=trusted) as sitl:
        conn = mavutil.mavlink_connection(f"tcp:127.0.0.1:{tcp}", source_system=255, retries=20)
        try:
            client = SitlClient(conn, sitl.server)
            client.wait_heartbeat(timeout=60)               # readable without a key either way
            if trusted:
                assert client.get_param("WPNAV_SPEED") == DEFAULT_SPEED
                assert sitl.server.signing.allowed_unsigned >= 1
            else:
                with pytest.raises(SitlTimeout):
                    client.get_param("WPNAV_SPEED", timeout=3)
                assert sitl.server.signing.rejected["unsigned"] >= 1
        finally:
            conn.close()


def test_signing_off_costs_nothing_on_the_links():
    b = Bench()
    assert not b.server.signing.active and b.wire.signer is None
    b.run(0.2)
    assert all(not f[2] & 1 for f in b.take())


def test_fuzzed_setup_signing_never_breaks_the_loop():
    """Seeded SETUP_SIGNING storms -- keys (all-zero too), targets, timestamps up to
    2^64 - 1, signed with the right key, a wrong one or none, truncated, bit-flipped,
    doubled, on several peers -- interleaved with loop ticks."""
    rng = np.random.default_rng(20_260_110)
    b = Bench()
    peers = [Peer(f"fuzz{i}", b.wire) for i in range(3)]
    keys = [KEY, KEY2, bytes(32)]          # (a random key would lock the storm out for good)
    toggles, was = 0, False
    for i in range(600):
        signer = [KEY, KEY2, WRONG, None][rng.integers(4)]
        b.sign_with(signer)
        key = keys[rng.integers(len(keys))]
        stamps = [0, wall_stamp(), wall_stamp() - 10**7, 1 << 48, (1 << 64) - 1]
        stamp = stamps[rng.integers(len(stamps))]
        target = (0, 1, 7, 255)[rng.integers(4)]
        data = bytearray(b.frame("setup_signing", target, (0, 1, 190)[rng.integers(3)], list(key), stamp))
        action = rng.integers(4)
        if action == 1:
            data = data[:rng.integers(1, len(data))]
        elif action == 2:
            data[rng.integers(len(data))] ^= 1 << int(rng.integers(8))
        elif action == 3:
            data = data + data
        b.server.receive(peers[rng.integers(len(peers))], bytes(data))
        if i % 25 == 0:
            b.run(0.01)
        assert (b.wire.signer is not None) == b.server.signing.active
        toggles += b.server.signing.active != was
        was = b.server.signing.active
    assert toggles >= 5                                      # on and off, again and again
    assert b.server.stats["handler_errors"] == 0


def test_replayer_sends_recorded_signed_frames_unsigned_from_loopback():
    from tools.logs.reader import Packet
    from tools.logs.replay import Replayer
    s = Signing()
    s.install(KEY)
    enc = M.MAVLink(None, srcSystem=1, srcComponent=1)
    plain = [enc.heartbeat_encode(2, 3, 0, i, 4).pack(enc) for i in range(3)]
    packets = [Packet(i * 1000, "out", "udp:127.0.0.1:14550", 0, s.sign(0, f)) for i, f in enumerate(plain)]
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as gcs:
        gcs.bind(("127.0.0.1", 0))
        gcs.settimeout(2.0)
        player = Replayer(packets, [("127.0.0.1", gcs.getsockname()[1])], speed=10.0)
        try:
            assert player.sock.getsockname()[0] == "127.0.0.1"
            player.play_once()
            assert [gcs.recvfrom(300)[0] for _ in plain] == plain
        finally:
            player.close()


def test_boot_beacon_heartbeats_are_signed():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as gcs:
        gcs.bind(("127.0.0.1", 0))
        gcs.settimeout(10)
        server = SitlServer(config_for_tests(signing_key=KEY, outs=[f"udp:127.0.0.1:{gcs.getsockname()[1]}"]),
                            boot_beacon=True)
        try:
            frame = frames(gcs.recvfrom(300)[0])[0]       # sent while the vehicle is being built
        finally:
            server.close()
    hb = M.MAVLink(None).parse_char(frame)
    assert hb.get_type() == "HEARTBEAT" and hb.system_status == M.MAV_STATE_BOOT
    assert signature_ok(frame, KEY)


def test_recorded_command_line_hides_the_passphrase():
    from sitl.run import redacted_argv
    argv = ["skyloop", "run", "--signing-passphrase", "s3cret", "--signing-pass=s3cret", "--signing-p", "s3cret",
            "--signing-key", "key.hex", "--seed", "3"]
    assert redacted_argv(argv) == ["skyloop", "run", "--signing-passphrase", "***", "--signing-pass=***",
                                   "--signing-p", "***", "--signing-key", "key.hex", "--seed", "3"]
