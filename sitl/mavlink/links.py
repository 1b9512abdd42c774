"""Transport links: UDP out (send to a GCS port, hear its replies on the same socket),
UDP in (listen; answer whoever talks), TCP server (several clients).  All non-blocking;
the loop polls them with one ``select``.  A *peer* is one remote endpoint; replies go to
the peer a request came from, telemetry to every peer.

Closed by default: the listening sockets bind 127.0.0.1 unless asked for another address
(``skyloop run --bind``), and a UDP-out socket hears only its target's host -- bound to
127.0.0.1 for a loopback target, and for a remote one every datagram from another host is
dropped (and counted), so an out-link is no back door into the vehicle.
"""
from __future__ import annotations

import errno
import ipaddress
import logging
import select
import socket
import time
from dataclasses import dataclass, field

from sitl.mavlink.codec import Parser
from skyloop.errors import SkyloopError

log = logging.getLogger(__name__)
MAX_DATAGRAM = 65535
MAX_TCP_CLIENTS = 16
LOOPBACK = "127.0.0.1"


class LinkConfigError(SkyloopError, ValueError):
    """A link setting (bind address) is not what a socket can use."""


def bind_address(text: str) -> str:
    """The IPv4 address ``text`` names, normalised ('0.0.0.0': every interface); a
    host name or anything else is refused, so a typo never widens what listens."""
    try:
        return str(ipaddress.IPv4Address(text.strip()))
    except (ipaddress.AddressValueError, AttributeError):
        raise LinkConfigError(f"--bind: expected an IPv4 address such as 127.0.0.1 or 0.0.0.0, "
                              f"got {text!r}") from None


def is_loopback(address: str) -> bool:
    """Whether an IPv4 address is on this machine only (127.0.0.0/8)."""
    try:
        return ipaddress.IPv4Address(address).is_loopback
    except ipaddress.AddressValueError:
        return False


@dataclass
class Peer:
    """One remote endpoint with its own parser state."""

    name: str
    link: "Link"
    address: object = None            # UDP: (host, port); TCP: the connected socket
    parser: Parser = field(default_factory=Parser)
    host: str | None = None           # the remote IPv4 address, when known
    sysid: int = 255                  # learned from the peer's messages
    compid: int = 190
    last_heartbeat_wall: float | None = None
    is_gcs: bool = False

    def __hash__(self) -> int:
        return id(self)

    def __eq__(self, other) -> bool:
        return self is other

    def send(self, data: bytes) -> None:
        self.link.send_to(self, data)


class Link:
    name = "link"
    tap = None          # tap(peer, data) is called with every frame sent (recorders)
    signer = None       # signer(link_id, data) -> data signed (MAVLink 2 signing is on)
    link_id = 0         # MAVLink 2 signing link id (one per link, set by the server)

    def _outgoing(self, peer: Peer, data: bytes) -> bytes:
        """``data`` as it goes on the wire (signed when a signer is set), recorded."""
        signer = self.signer
        if signer is not None:
            data = signer(self.link_id, data)
        if self.tap is not None:
            self.tap(peer, data)
        return data

    def sockets(self) -> list[socket.socket]:
        raise NotImplementedError

    def readable(self, sock: socket.socket) -> list[tuple[Peer, bytes]]:
        raise NotImplementedError

    def peers(self) -> list[Peer]:
        raise NotImplementedError

    def send_to(self, peer: Peer, data: bytes) -> None:
        raise NotImplementedError

    def broadcast(self, data: bytes) -> None:
        for peer in self.peers():
            self.send_to(peer, data)

    def close(self) -> None:
        for s in self.sockets():
            s.close()


class UdpOutLink(Link):
    """Sends to HOST:PORT from an ephemeral port; what comes back from HOST is that peer.

    A loopback target is reached from a socket bound to 127.0.0.1 (nothing off this
    machine can reach it); a remote one needs a socket on every interface, so datagrams
    from any host other than the target's are dropped and counted in ``foreign``.  The
    port may differ: a GCS answers from where it listens."""

    def __init__(self, host: str, port: int) -> None:
        self.name = f"udp:{host}:{port}"
        self.target = (socket.gethostbyname(host), port)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setblocking(False)
        self.sock.bind((LOOPBACK if is_loopback(self.target[0]) else "0.0.0.0", 0))
        self.peer = Peer(self.name, self, self.target, parser=Parser(datagrams=True), host=self.target[0])
        self.foreign = 0                 # datagrams dropped: not from the target's host

    def sockets(self):
        return [self.sock]

    def peers(self):
        return [self.peer]

    def readable(self, sock):
        out = []
        while True:
            try:
                data, addr = sock.recvfrom(MAX_DATAGRAM)
            except BlockingIOError:
                break
            except OSError as exc:          # ICMP port unreachable etc.: nobody listening yet
                if exc.errno not in (errno.ECONNREFUSED, errno.EAGAIN):
                    log.debug("%s: %s", self.name, exc)
                break
            if addr[0] != self.target[0]:
                self.foreign += 1
                if self.foreign == 1 or self.foreign % 1000 == 0:
                    log.warning("%s: dropped %d datagram(s) from %s:%d, which is not the target host",
                                self.name, self.foreign, addr[0], addr[1])
                continue
            if addr != self.peer.address:
                self.peer.address = addr    # the GCS answers from where it listens
            out.append((self.peer, data))
        return out

    def send_to(self, peer, data):
        data = self._outgoing(peer, data)
        try:
            self.sock.sendto(data, peer.address or self.target)
        except OSError as exc:
            log.debug("%s: send failed: %s", self.name, exc)


class UdpInLink(Link):
    """Listens on a UDP port (of 127.0.0.1 unless told another address); every distinct
    sender becomes a peer."""

    def __init__(self, port: int, host: str = LOOPBACK) -> None:
        self.name = f"udpin:{host}:{port}"
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.setblocking(False)
        self.sock.bind((host, port))
        self._peers: dict[object, Peer] = {}

    def sockets(self):
        return [self.sock]

    def peers(self):
        return list(self._peers.values())

    def readable(self, sock):
        out = []
        while True:
            try:
                data, addr = sock.recvfrom(MAX_DATAGRAM)
            except (BlockingIOError, OSError):
                break
            peer = self._peers.get(addr)
            if peer is None:
                peer = self._peers[addr] = Peer(f"{self.name}<-{addr[0]}:{addr[1]}", self, addr,
                                                parser=Parser(datagrams=True), host=addr[0])
            out.append((peer, data))
        return out

    def send_to(self, peer, data):
        data = self._outgoing(peer, data)
        try:
            self.sock.sendto(data, peer.address)
        except OSError as exc:
            log.debug("%s: send failed: %s", self.name, exc)


class TcpServerLink(Link):
    """TCP server (ArduPilot SITL's SERIAL0 on 5760), on 127.0.0.1 unless told another
    address: each client is a peer."""

    def __init__(self, port: int, host: str = LOOPBACK) -> None:
        self.name = f"tcp:{host}:{port}"
        self.server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.server.bind((host, port))
        self.server.listen(4)
        self.server.setblocking(False)
        self.clients: dict[socket.socket, Peer] = {}

    def sockets(self):
        return [self.server, *self.clients]

    def peers(self):
        return list(self.clients.values())

    def readable(self, sock):
        if sock is self.server:
            try:
                conn, addr = self.server.accept()
            except OSError:
                return []
            if len(self.clients) >= MAX_TCP_CLIENTS:
                conn.close()
                return []
            conn.setblocking(False)
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self.clients[conn] = Peer(f"{self.name}<-{addr[0]}:{addr[1]}", self, conn, host=addr[0])
            log.info("%s: client %s connected", self.name, addr)
            return []
        peer = self.clients.get(sock)
        if peer is None:
            return []
        try:
            data = sock.recv(MAX_DATAGRAM)
        except (BlockingIOError, InterruptedError):
            return []
        except OSError:
            data = b""
        if not data:
            self._drop(sock)
            return []
        return [(peer, data)]

    def _drop(self, sock):
        self.clients.pop(sock, None)
        try:
            sock.close()
        except OSError:
            pass

    def send_to(self, peer, data):
        data = self._outgoing(peer, data)
        sock = peer.address
        try:
            sock.sendall(data)
        except (BlockingIOError, InterruptedError):
            log.debug("%s: client too slow, frame dropped", self.name)
        except OSError:
            self._drop(sock)

    def close(self):
        for s in list(self.clients):
            self._drop(s)
        self.server.close()


class LinkSet:
    """All links of one vehicle, polled together."""

    def __init__(self, links: list[Link]) -> None:
        self.links = links

    def poll(self, timeout_s: float = 0.0) -> list[tuple[Peer, bytes]]:
        owners = {}
        for link in self.links:
            for s in link.sockets():
                owners[s] = link
        if not owners:
            if timeout_s > 0:
                time.sleep(timeout_s)          # nothing to wait on: still wait, never spin
            return []
        try:
            ready, _, _ = select.select(list(owners), [], [], timeout_s)
        except (OSError, ValueError):
            return []
        out = []
        for s in ready:
            out.extend(owners[s].readable(s))
        return out

    def broadcast(self, data: bytes) -> None:
        for link in self.links:
            link.broadcast(data)

    def peers(self) -> list[Peer]:
        return [p for link in self.links for p in link.peers()]

    def close(self) -> None:
        for link in self.links:
            link.close()
