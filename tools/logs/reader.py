"""Reading a flight recording (MCAP) -- whole, cut short by a crash, or damaged.

:mod:`tools.logs.integrity` walks the file record by record and checks every byte of it
(CRCs, record structure); chunks are decompressed and their records indexed by a numba
kernel.  A file that ends without its summary (the recorder was killed, the machine lost
power) is read up to its last complete chunk and flagged ``truncated``; a damaged record
(a flipped byte anywhere) is skipped, named with its offset in ``damage`` and the
warnings, and reading goes on after it -- ``damaged`` logs are refused by the analysis
commands unless asked to work on what was recovered (``--allow-partial``).  Channels are
decoded by their schema: fixed-layout ROS 1 messages (every skyloop state channel) into
NumPy structured arrays, JSON channels into dicts, ``skyloop/MavlinkPacket`` into raw
packets; anything else is counted and reported, not decoded.
"""
from __future__ import annotations

import io
import json
import logging
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Attachment, Channel, Message, Metadata, Schema

from sitl.recording.chunkkernel import OP_MESSAGE
from sitl.recording.structs import SchemaParseError, dtype_from_msgdef
from skyloop.errors import LogError
from tools.logs.integrity import MAGIC as MCAP_MAGIC, ChunkData, Damage, scan

log = logging.getLogger(__name__)
MAGIC_FLIPS = 2                  # more differing bytes than this: not MCAP at all, not a damaged one


@dataclass
class ChannelInfo:
    """One channel and its messages, kept as slices of the decompressed chunks until
    asked for (``data``: list of bytes; :meth:`fixed`: an (N, size) byte array)."""

    topic: str
    schema_name: str
    schema_encoding: str
    message_encoding: str
    schema: bytes = b""
    parts: list = field(default_factory=list)     # (times ns, buffer, starts, lengths)
    _data: list | None = None

    def add(self, times: np.ndarray, buf: np.ndarray, starts: np.ndarray, lengths: np.ndarray) -> None:
        self.parts.append((times, buf, starts, lengths))
        self._data = None

    @property
    def count(self) -> int:
        return sum(len(p[0]) for p in self.parts)

    @property
    def times_ns(self) -> np.ndarray:
        return np.concatenate([p[0] for p in self.parts]) if self.parts else np.zeros(0, dtype=np.int64)

    @property
    def data(self) -> list[bytes]:
        if self._data is None:
            self._data = [buf[a:a + n].tobytes() for _, buf, st, ln in self.parts
                          for a, n in zip(st.tolist(), ln.tolist())]
        return self._data

    def fixed(self, size: int) -> np.ndarray | None:
        """(N, size) uint8 of all payloads, or None if any payload has another size."""
        rows = []
        for _, buf, st, ln in self.parts:
            if len(ln) and (ln != size).any():
                return None
            rows.append(buf[st[:, None] + np.arange(size)])
        return np.concatenate(rows) if rows else np.zeros((0, size), dtype=np.uint8)

    @property
    def rate_hz(self) -> float:
        t = self.times_ns
        if len(t) < 2:
            return 0.0
        span = (t.max() - t.min()) * 1e-9
        return (len(t) - 1) / span if span > 0 else 0.0


@dataclass(frozen=True)
class Packet:
    t_us: int
    direction: str
    peer: str
    msg_id: int
    data: bytes


class FlightLog:
    """Everything in one recording.  ``truncated``: the file had no summary (or ended
    mid-record); ``damage``: records that failed their checks (skipped); ``warnings``:
    what could not be read or decoded, in words."""

    def __init__(self, path) -> None:
        self.path = Path(path)
        self.channels: dict[str, ChannelInfo] = {}
        self.metadata: dict[str, dict[str, str]] = {}
        self.attachments: dict[str, bytes] = {}
        self.warnings: list[str] = []
        self.damage: list[Damage] = []
        self.truncated = False
        self._tables: dict[str, np.ndarray] = {}
        self._spans: list[tuple[int, int]] = []       # log-time span of each chunk read
        self._read()

    @property
    def damaged(self) -> bool:
        return bool(self.damage)

    # ------------------------------------------------------------------ loading
    def _read(self) -> None:
        try:
            data = self.path.read_bytes()
        except OSError as exc:
            raise LogError(f"{self.path}: cannot read: {exc.strerror or exc}") from None
        if not data:
            raise LogError(f"{self.path}: the file is empty (not a flight recording)")
        head = data[:len(MCAP_MAGIC)]
        if sum(a != b for a, b in zip(head.ljust(len(MCAP_MAGIC), b"\0"), MCAP_MAGIC)) > MAGIC_FLIPS:
            raise LogError(f"{self.path}: not an MCAP file (expected the MCAP magic bytes, "
                           f"found {head[:8]!r})")
        result = scan(data)
        self._schemas: dict[int, Schema] = {}
        self._by_id: dict[int, ChannelInfo] = {}
        for record in result.summary_records:       # an intact summary repeats every schema and channel
            self._record(record)
        for _, item in result.items:
            if isinstance(item, ChunkData):
                self._chunk(item)
            else:
                self._record(item)
        self.truncated, self.damage = result.truncated, result.damage
        if self.truncated:
            self.warnings.insert(0, f"{self.path}: the recording was cut short (no summary at the end of "
                                    f"the file): read up to its last complete chunk, "
                                    f"{self.duration_s:.2f} s of data")

    def damage_report(self) -> list[str]:
        """One line per damaged record, then what was read around them (empty if none)."""
        if not self.damage:
            return []
        return [f"{self.path}: DAMAGED: {d.describe()}" for d in self.damage] + [
            f"{self.path}: {self.recovered()}"]

    def recovered(self) -> str:
        """What was read around the damage, in log time."""
        if not self._spans:
            return "no messages could be read"
        period_ns = int(self.meta("skyloop", "batch_period_us", "500000") or 500000) * 1000
        spans = []
        for t0, t1 in sorted(self._spans):
            if spans and t0 - spans[-1][1] <= period_ns // 2:
                spans[-1][1] = max(spans[-1][1], t1)
            else:
                spans.append([t0, t1])
        text = ", ".join(f"{a * 1e-9:.2f}-{b * 1e-9:.2f} s" for a, b in spans)
        return f"read around the damage: log time {text} ({len(self._spans)} chunks)"

    def _record(self, record) -> None:
        if isinstance(record, Message):
            ch = self._by_id.get(record.channel_id)
            if ch is not None:
                buf = np.frombuffer(record.data, dtype=np.uint8)
                ch.add(np.array([record.log_time], dtype=np.int64), buf, np.zeros(1, dtype=np.int64),
                       np.array([len(buf)], dtype=np.int64))
        elif isinstance(record, Channel):
            if record.id not in self._by_id:
                sch = self._schemas.get(record.schema_id)
                self._by_id[record.id] = self.channels[record.topic] = ChannelInfo(
                    record.topic, sch.name if sch else "", sch.encoding if sch else "",
                    record.message_encoding, sch.data if sch else b"")
        elif isinstance(record, Schema):
            self._schemas.setdefault(record.id, record)
        elif isinstance(record, Metadata):
            self.metadata[record.name] = dict(record.metadata)
        elif isinstance(record, Attachment):
            self.attachments[record.name] = record.data

    def _chunk(self, chunk: ChunkData) -> None:
        """A checked chunk's messages join their channels (schemas/channels in it register)."""
        buf = np.frombuffer(chunk.raw, dtype=np.uint8)
        op, ch, t, start, length = chunk.op, chunk.channel, chunk.time, chunk.start, chunk.length
        for i in np.flatnonzero(op != OP_MESSAGE).tolist():          # schemas/channels in chunks
            self._inner_record(int(op[i]), chunk.raw[start[i]:start[i] + length[i]])
        msg = op == OP_MESSAGE
        if msg.any():
            self._spans.append((chunk.start_ns, chunk.end_ns))
        for cid in np.unique(ch[msg]).tolist():
            info = self._by_id.get(cid)
            if info is not None:
                sel = msg & (ch == cid)
                info.add(t[sel], buf, start[sel], length[sel])

    def _inner_record(self, opcode: int, body: bytes) -> None:
        cls = {Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel}.get(opcode)
        if cls is not None:
            try:
                self._record(cls.read(ReadDataStream(io.BytesIO(body))))
            except Exception:              # noqa: BLE001 -- the chunk's CRC held: a foreign writer's record
                self.warnings.append(f"a {cls.__name__} record inside a chunk does not parse, skipped")

    # ------------------------------------------------------------------ channels
    def has(self, topic: str) -> bool:
        return topic in self.channels and self.channels[topic].count > 0

    def table(self, topic: str) -> np.ndarray:
        """Messages of a fixed-layout ROS 1 channel as a structured array (empty if the
        channel is missing; LogError if it is not such a channel)."""
        if topic in self._tables:
            return self._tables[topic]
        ch = self.channels.get(topic)
        if ch is None:
            return np.zeros(0, dtype=[("t_us", "<i8")])
        if ch.schema_encoding != "ros1msg" or ch.message_encoding != "ros1":
            raise LogError(f"{self.path}: channel {topic} is {ch.message_encoding}, not a fixed-layout table")
        try:
            dtype = dtype_from_msgdef(ch.schema.decode())
        except (SchemaParseError, UnicodeDecodeError) as exc:
            raise LogError(f"{self.path}: channel {topic} ({ch.schema_name}): {exc}") from None
        block = ch.fixed(dtype.itemsize)
        if block is None:
            raise LogError(f"{self.path}: channel {topic}: messages are not {dtype.itemsize} "
                           f"bytes long as its schema says")
        arr = np.ascontiguousarray(block).view(dtype).reshape(len(block))
        if "t_us" in arr.dtype.names and len(arr):
            arr = arr[np.argsort(arr["t_us"], kind="stable")]
        self._tables[topic] = arr
        return arr

    def json(self, topic: str) -> list[dict]:
        """Messages of a JSON channel (empty list if missing), in log-time order."""
        ch = self.channels.get(topic)
        if ch is None:
            return []
        if ch.message_encoding != "json":
            raise LogError(f"{self.path}: channel {topic} is {ch.message_encoding}, not JSON")
        out = []
        for t, d in sorted(zip(ch.times_ns.tolist(), ch.data), key=lambda x: x[0]):
            try:
                out.append(json.loads(d))
            except ValueError:
                self.warnings.append(f"{topic}: a message at {t * 1e-9:.3f} s is not valid JSON, skipped")
        return out

    def packets(self, direction: str = "out") -> list[Packet]:
        """Raw MAVLink packets of /mavlink/<direction>, in recorded order."""
        ch = self.channels.get(f"/mavlink/{direction}")
        if ch is None:
            return []
        out = []
        for raw in ch.data:
            try:
                out.append(_decode_packet(raw))
            except (struct.error, ValueError, UnicodeDecodeError):
                self.warnings.append(f"/mavlink/{direction}: an undecodable packet record was skipped")
        return out

    # ------------------------------------------------------------------ summary
    @property
    def start_ns(self) -> int:
        times = [int(c.times_ns.min()) for c in self.channels.values() if c.count]
        return min(times) if times else 0

    @property
    def end_ns(self) -> int:
        times = [int(c.times_ns.max()) for c in self.channels.values() if c.count]
        return max(times) if times else 0

    @property
    def duration_s(self) -> float:
        return (self.end_ns - self.start_ns) * 1e-9

    def meta(self, name: str, key: str, default: str = "") -> str:
        return self.metadata.get(name, {}).get(key, default)

    @property
    def vehicle(self) -> str:
        return self.meta("skyloop", "vehicle", "?")

    @property
    def is_skyloop(self) -> bool:
        return "skyloop" in self.metadata and self.has("/truth")

    def require_skyloop(self, allow_partial: bool = False) -> None:
        """LogError unless this is a skyloop recording that can be analysed: not damaged
        (unless ``allow_partial``: work on what was recovered), with its skyloop metadata
        and /truth messages."""
        if self.damage and not allow_partial:
            raise LogError(f"{self.path} is damaged ({len(self.damage)} damaged "
                           f"record{'s' * (len(self.damage) > 1)}; first: {self.damage[0].describe()}); "
                           f"{self.recovered()}. `skyloop info` lists the damage; --allow-partial works "
                           f"on what was read")
        missing = []
        if "skyloop" not in self.metadata:
            missing.append("no 'skyloop' metadata record")
        if not self.has("/truth"):
            missing.append("no /truth channel" if "/truth" not in self.channels else "no /truth messages")
        if missing:
            raise LogError(f"{self.path}: not a skyloop flight recording ({' and '.join(missing)}); "
                           f"channels: {', '.join(sorted(self.channels)) or 'none'}")

    def undecodable(self) -> list[str]:
        """Channels this reader cannot decode (foreign encodings): topic (encoding)."""
        out = []
        for topic, ch in sorted(self.channels.items()):
            if ch.message_encoding == "json":
                continue
            if ch.schema_name == "skyloop/MavlinkPacket":
                continue
            if ch.schema_encoding == "ros1msg":
                try:
                    dtype_from_msgdef(ch.schema.decode())
                    continue
                except (SchemaParseError, UnicodeDecodeError):
                    pass
            out.append(f"{topic} ({ch.message_encoding or 'no encoding'}, schema {ch.schema_name or 'none'})")
        return out


def _decode_packet(raw: bytes) -> Packet:
    t_us = int.from_bytes(raw[0:8], "little", signed=True)
    pos = 8
    n = int.from_bytes(raw[pos:pos + 4], "little")
    direction = raw[pos + 4:pos + 4 + n].decode()
    pos += 4 + n
    n = int.from_bytes(raw[pos:pos + 4], "little")
    peer = raw[pos + 4:pos + 4 + n].decode()
    pos += 4 + n
    msg_id = int.from_bytes(raw[pos:pos + 4], "little")
    n = int.from_bytes(raw[pos + 4:pos + 8], "little")
    data = raw[pos + 8:pos + 8 + n]
    if len(data) != n:
        raise ValueError("packet shorter than its length")
    return Packet(t_us, direction, peer, msg_id, data)


def open_log(path) -> FlightLog:
    """Read a recording (LogError if it is not one); see ``FlightLog.warnings``."""
    return FlightLog(path)
