"""``skyloop replay``: re-send a recording's vehicle-side MAVLink stream to ground
stations with its original timing (scaled by ``speed``), so QGroundControl or MAVProxy
show the flight again.  Commands the ground station sends meanwhile are answered with a
STATUSTEXT saying this is a replay (and COMMAND_ACK DENIED), never executed.

A replay is not the vehicle: frames recorded signed (MAVLink 2 signing) are sent
unsigned, since their signatures carry stale timestamps a keyed ground station would
refuse as replays anyway.  As ``skyloop run``'s out-links, the socket is bound to
127.0.0.1 when every target is on this machine and hears only the targets' hosts.
"""
from __future__ import annotations

import gc
import socket
import sys
import time
from collections import Counter
from dataclasses import dataclass

from sitl.mavlink.links import is_loopback
from sitl.mavlink.signing import unsigned
from sitl.recording.mavcodec import ReplayResponder, frame_ids
from skyloop.errors import LogError
from tools.logs.reader import FlightLog, Packet

MAX_SLEEP_S = 0.05            # answer ground-station commands at least this often
PROGRESS_PERIOD_S = 0.1


@dataclass(frozen=True)
class ReplayWindow:
    start_s: float | None = None     # seconds from the start of the recording
    end_s: float | None = None


def parse_udp(text: str) -> tuple[str, int]:
    """'udp:HOST:PORT' (or 'HOST:PORT') -> (host, port)."""
    body = text[4:] if text.startswith("udp:") else text
    host, _, port = body.rpartition(":")
    try:
        number = int(port)
    except ValueError:
        number = -1
    if not host or not 0 < number < 65536:
        raise LogError(f"--out: expected udp:HOST:PORT, got {text!r}")
    return host, number


def select_packets(flight: FlightLog, window: ReplayWindow, peer: str | None = None) -> list[Packet]:
    """The vehicle-side packets to replay: direction "out", one peer (the given one, or
    the one that received the most), within the window."""
    packets = flight.packets("out")
    if not packets:
        raise LogError(f"{flight.path}: no outgoing MAVLink packets recorded, nothing to replay")
    peers = Counter(p.peer for p in packets)
    chosen = peer or peers.most_common(1)[0][0]
    if chosen not in peers:
        raise LogError(f"--peer {peer!r}: not in the recording (peers: {', '.join(sorted(peers))})")
    t0 = flight.start_ns // 1000
    lo = -float("inf") if window.start_s is None else t0 + window.start_s * 1e6
    hi = float("inf") if window.end_s is None else t0 + window.end_s * 1e6
    if window.start_s is not None and window.end_s is not None and window.end_s <= window.start_s:
        raise LogError(f"--end {window.end_s} must be after --start {window.start_s}")
    out = [p for p in packets if p.peer == chosen and lo <= p.t_us <= hi]
    if not out:
        raise LogError(f"no packets between {window.start_s} and {window.end_s} s of the recording")
    return out


class Progress:
    """A one-line progress bar on a terminal stream (carriage return, ~10 Hz); nothing
    when the stream is not a terminal (a pipe, a file: a log of carriage returns helps
    nobody)."""

    def __init__(self, stream, total_s: float, width: int = 30) -> None:
        self.stream = stream if _is_terminal(stream) else None
        self.total_s = max(total_s, 1e-9)
        self.width = width
        self._last = -1.0

    def update(self, done_s: float, now: float, force: bool = False) -> None:
        if self.stream is None or (not force and now - self._last < PROGRESS_PERIOD_S):
            return
        self._last = now
        frac = min(1.0, max(0.0, done_s / self.total_s))
        filled = int(round(frac * self.width))
        self.stream.write(f"\r[{'#' * filled}{'-' * (self.width - filled)}] {frac * 100:5.1f}% "
                          f"{done_s:7.1f}/{self.total_s:.1f} s")
        self.stream.flush()

    def done(self) -> None:
        if self.stream is not None:
            self.stream.write("\n")
            self.stream.flush()


def _is_terminal(stream) -> bool:
    try:
        return stream is not None and stream.isatty()
    except (AttributeError, ValueError, OSError):
        return False


class Replayer:
    """Sends ``packets`` to ``outs`` from one UDP socket and answers what comes back."""

    def __init__(self, packets: list[Packet], outs: list[tuple[str, int]], speed: float = 1.0) -> None:
        if not speed > 0:
            raise LogError(f"--speed: expected a positive factor, got {speed}")
        self.packets = packets
        self.frames = [unsigned(p.data) for p in packets]     # prepared here, not in the timed loop
        try:
            self.outs = [(socket.gethostbyname(host), port) for host, port in outs]
        except OSError as exc:
            raise LogError(f"--out: cannot resolve a host in {outs}: {exc}") from None
        self.hosts = {host for host, _ in self.outs}
        self.speed = speed
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1" if all(is_loopback(h) for h in self.hosts) else "0.0.0.0", 0))
        self.sock.setblocking(False)
        self.responder = ReplayResponder(*frame_ids(packets[0].data))
        self.sent = 0
        self.replies = 0
        self.gcs: set[tuple[str, int]] = set()

    def play_once(self, progress: Progress | None = None) -> None:
        # what is loaded (the log, its integrity records, the packets) stays put: moved out
        # of the collector's way, a full collection does not stall the sender mid-stream
        gc.collect()
        gc.freeze()
        first = self.packets[0].t_us
        total = (self.packets[-1].t_us - first) * 1e-6
        start = time.perf_counter()
        for p, data in zip(self.packets, self.frames):
            offset = (p.t_us - first) * 1e-6 / self.speed
            self._wait_until(start + offset)
            for addr in self.outs:
                try:
                    self.sock.sendto(data, addr)
                except OSError:
                    pass                    # nobody listening there (ICMP): keep going
            self.sent += 1
            if progress is not None:
                progress.update((p.t_us - first) * 1e-6, time.perf_counter())
        if progress is not None:
            progress.update(total, time.perf_counter(), force=True)

    def _wait_until(self, target: float) -> None:
        """Sleep (never spin: a sleeping process is woken promptly on a busy machine,
        a spinning one is not) until ``target``, answering the GCS meanwhile."""
        while True:
            self._serve_inbound()
            remaining = target - time.perf_counter()
            if remaining <= 0:
                return
            time.sleep(min(remaining, MAX_SLEEP_S))

    def _serve_inbound(self) -> None:
        while True:
            try:
                data, addr = self.sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return                      # ICMP port unreachable from an absent GCS
            if addr[0] not in self.hosts:
                continue                    # not a ground station we replay to
            self.gcs.add(addr)
            for reply in self.responder.handle(data, time.monotonic()):
                self.sock.sendto(reply, addr)
                self.replies += 1

    def close(self) -> None:
        self.sock.close()


def replay(flight: FlightLog, outs: list[str], speed: float = 1.0, window: ReplayWindow = ReplayWindow(),
           loop: bool = False, peer: str | None = None, progress_stream=sys.stderr) -> Replayer:
    packets = select_packets(flight, window, peer)
    targets = [parse_udp(o) for o in outs]
    player = Replayer(packets, targets, speed)
    total = (packets[-1].t_us - packets[0].t_us) * 1e-6
    try:
        while True:
            progress = Progress(progress_stream, total)
            player.play_once(progress)
            progress.done()
            if not loop:
                break
    finally:
        player.close()
    return player
