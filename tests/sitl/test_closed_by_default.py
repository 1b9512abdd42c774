"""Closed by default: every socket of a default SITL is on 127.0.0.1, a client on this
machine's network address reaches nothing unless ``--bind 0.0.0.0`` asks for it, and a
UDP-out link hears only its target's host.  Real sockets, real addresses."""
from __future__ import annotations

import socket
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.mavlink.links import LinkConfigError, LinkSet, UdpOutLink, bind_address
from sitl.server import ServerConfig, SitlServer
from sitl.testing import free_tcp_port, free_udp_port, lan_ipv4, sitl_server
from tests.sitl.test_run import _skyloop, _stop

M = mavlink
LAN = lan_ipv4()
needs_lan = pytest.mark.skipif(LAN is None, reason="this machine has no non-loopback IPv4 address")
REPLY_WAIT_S = 2.0


def _client_frames() -> bytes:
    """A GCS HEARTBEAT and a COMMAND_LONG asking for the vehicle's HEARTBEAT."""
    mav = M.MAVLink(None, srcSystem=255, srcComponent=190)
    return (mav.heartbeat_encode(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0).pack(mav)
            + mav.command_long_encode(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 0, 0, 0, 0, 0, 0, 0).pack(mav))


def _udp_reply(src: str, dst: tuple[str, int], timeout_s: float = REPLY_WAIT_S) -> bytes | None:
    """Send the client frames from a socket bound to ``src`` to ``dst``; what comes back."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind((src, 0))
        s.settimeout(0.2)
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            s.sendto(_client_frames(), dst)
            try:
                data, _ = s.recvfrom(65535)
            except (socket.timeout, ConnectionRefusedError):
                continue
            return data
    return None


def _tcp_heartbeat(src: str, dst: tuple[str, int]) -> bytes:
    """Connect from ``src`` (ConnectionRefusedError when nothing listens there) and read."""
    with socket.create_connection(dst, timeout=REPLY_WAIT_S, source_address=(src, 0)) as s:
        s.settimeout(REPLY_WAIT_S)
        s.sendall(_client_frames())
        return s.recv(65535)


def test_default_server_sockets_are_all_loopback():
    cfg = ServerConfig(instance=17, persist_params=False, outs=["udp:localhost:14999"],
                       udp_in_port=free_udp_port(), tcp_port=free_tcp_port())
    server = SitlServer(cfg)                   # default outs, an --out, UDP-in, TCP: all opened
    try:
        socks = [s for link in server.links.links for s in link.sockets()]
        assert len(socks) == 5
        for s in socks:
            assert s.getsockname()[0] == "127.0.0.1", s
        assert not cfg.listens_beyond_loopback()
    finally:
        server.close()


@needs_lan
def test_listening_ports_unreachable_from_the_network_unless_bind_all():
    udp, tcp = free_udp_port(), free_tcp_port()
    with sitl_server(None, udp_in_port=udp, tcp_port=tcp) as sitl:
        # the same client on loopback is answered (once the loop runs): the probe sees replies
        assert _udp_reply("127.0.0.1", ("127.0.0.1", udp), timeout_s=60) is not None
        assert _tcp_heartbeat("127.0.0.1", ("127.0.0.1", tcp))
        assert _udp_reply(LAN, (LAN, udp)) is None
        with pytest.raises(ConnectionRefusedError):
            _tcp_heartbeat(LAN, (LAN, tcp))
        assert not [p for p in sitl.server.links.peers() if p.host == LAN]
    udp, tcp = free_udp_port(), free_tcp_port()
    with sitl_server(None, udp_in_port=udp, tcp_port=tcp, bind="0.0.0.0") as sitl:
        assert sitl.server.cfg.listens_beyond_loopback()
        reply = _udp_reply(LAN, (LAN, udp), timeout_s=60)
        assert reply is not None
        assert _tcp_heartbeat(LAN, (LAN, tcp))
    msgs = M.MAVLink(None).parse_buffer(reply) or []
    assert msgs and msgs[0].get_srcSystem() == 1


@needs_lan
def test_out_link_hears_only_its_target_host():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as gcs_lan, \
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as stranger, \
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as gcs_other_port:
        gcs_lan.bind((LAN, 0))
        stranger.bind(("127.0.0.1", 0))
        gcs_other_port.bind((LAN, 0))
        link = UdpOutLink(LAN, gcs_lan.getsockname()[1])     # a "remote" target: every interface
        links = LinkSet([link])
        try:
            assert link.sock.getsockname()[0] == "0.0.0.0"
            port = link.sock.getsockname()[1]
            stranger.sendto(b"from elsewhere", ("127.0.0.1", port))
            time.sleep(0.1)
            assert links.poll(0.2) == []
            assert link.foreign == 1
            gcs_lan.sendto(b"from the target", (LAN, port))
            assert [(p.name, d) for p, d in links.poll(1.0)] == [(link.name, b"from the target")]
            # the GCS may answer from another port of its host: that becomes the peer's address
            gcs_other_port.sendto(b"other port", (LAN, port))
            got = links.poll(1.0)
            assert [d for _, d in got] == [b"other port"]
            assert link.peer.address == gcs_other_port.getsockname()
            link.send_to(link.peer, b"reply")
            gcs_other_port.settimeout(1.0)
            assert gcs_other_port.recvfrom(100)[0] == b"reply"
            assert link.foreign == 1
        finally:
            links.close()


@needs_lan
def test_loopback_out_link_cannot_be_reached_from_the_network():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as gcs:
        gcs.bind(("127.0.0.1", 0))
        link = UdpOutLink("127.0.0.1", gcs.getsockname()[1])
        links = LinkSet([link])
        try:
            assert link.sock.getsockname()[0] == "127.0.0.1"
            port = link.sock.getsockname()[1]
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as outsider:
                outsider.bind((LAN, 0))
                outsider.sendto(b"x", (LAN, port))     # nothing listens on LAN:port
            gcs.sendto(b"gcs", ("127.0.0.1", port))
            assert [d for _, d in links.poll(1.0)] == [b"gcs"]
        finally:
            links.close()


@pytest.mark.parametrize("text", ["0.0.0.0", "127.0.0.1", " 192.168.1.7 "])
def test_bind_address_accepts_ipv4(text):
    assert bind_address(text) == text.strip()


@pytest.mark.parametrize("text", ["localhost", "", "1.2.3", "256.0.0.1", "::1", "0.0.0.0:5760"])
def test_bind_address_refuses_anything_else(text):
    with pytest.raises(LinkConfigError, match="--bind: expected an IPv4 address"):
        bind_address(text)
    with pytest.raises(LinkConfigError):
        SitlServer(ServerConfig(bind=text, persist_params=False))   # before any socket opens


def test_run_warns_once_when_listening_beyond_loopback(tmp_path):
    common = ["--speedup", "max", "--duration", "1", "--no-default-outs", "--no-log", "--wipe"]
    proc = _skyloop([*common, "--bind", "0.0.0.0", "--udp-in", str(free_udp_port()),
                     "--tcp", str(free_tcp_port())], tmp_path)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 0, out
    warnings = [line for line in out.splitlines() if "WARNING: listening on 0.0.0.0" in line]
    assert len(warnings) == 1, out
    assert "anyone" in warnings[0] and "signing" in warnings[0]
    proc = _skyloop([*common, "--udp-in", str(free_udp_port()), "--tcp", "0"], tmp_path)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 0, out
    assert "WARNING: listening" not in out
    proc = _skyloop([*common, "--bind", "everywhere"], tmp_path)
    try:
        out, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            _stop(proc)
    assert proc.returncode == 2 and "--bind: expected an IPv4 address" in out, out
    assert "Traceback" not in out
