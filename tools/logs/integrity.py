"""Walking an MCAP file record by record and checking every byte of it.

What is checked (MCAP spec, https://mcap.dev/spec): the magic at both ends; that every
record's opcode is known and its length stays inside the file; that its body parses to
exactly its length; a chunk decompresses to its ``uncompressed_size`` with its
``uncompressed_crc``, its inner records fit, and its message times span exactly its
``message_start_time``-``message_end_time``; a message index lists exactly the messages
of its channel in the chunk before it; an attachment has its CRC; the data end's
``data_section_crc`` matches all bytes before it; the footer's ``summary_crc`` matches
the summary.  Records with no checksum of their own (header, schemas, channels,
metadata; and a chunk's compressed bytes, which can change yet decompress the same) are
checked against the record-CRC table skyloop writes as its last attachment
(``sitl.recording.mcapwriter.RECORD_CRCS``), so a flipped byte anywhere is found and the
record it hit is named.

A damaged record is skipped and reading goes on at the next record: the summary's chunk
index says where the chunks are when the summary is intact, otherwise the next chunk is
found by its layout.  A file that just stops (the recorder was killed) is *truncated*,
not damaged.
"""
from __future__ import annotations

import io
import json
import struct
import zlib
from dataclasses import dataclass, field

import lz4.frame
import numpy as np
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import (Attachment, Channel, Chunk, ChunkIndex, DataEnd, Footer, Header, Metadata,
                          Schema)

from sitl.recording.chunkkernel import MESSAGE_RECORD_OVERHEAD, OP_MESSAGE, scan_chunk_nb
from sitl.recording.mcapwriter import RECORD_CRCS

MAGIC = b"\x89MCAP0\r\n"
RECORD_HEAD = 9                                   # opcode + u64 length
FOOTER_BYTES = RECORD_HEAD + 20 + len(MAGIC)
DECOMPRESS = {"": lambda data, size: bytes(data),
              "lz4": lambda data, size: lz4.frame.decompress(data),
              "zstd": lambda data, size: zstandard.ZstdDecompressor().decompress(data, max_output_size=size)}
KNOWN = {int(op) for op in Opcode}
CHUNK_FIXED = 8 + 8 + 8 + 4                       # start, end, uncompressed size, crc
NAMES = {Opcode.HEADER: "header", Opcode.SCHEMA: "schema", Opcode.CHANNEL: "channel",
         Opcode.METADATA: "metadata", Opcode.ATTACHMENT: "attachment", Opcode.DATA_END: "data end",
         Opcode.MESSAGE_INDEX: "message index", Opcode.MESSAGE: "message", Opcode.CHUNK: "chunk"}


class Damaged(Exception):
    """A record that fails a check (the reason is the message)."""


@dataclass
class Damage:
    """Bytes ``start``-``end`` of the file hold ``what`` (a record, a region), which fails
    because of ``why``."""

    start: int
    end: int
    what: str
    why: str

    def describe(self) -> str:
        return f"{self.what} at bytes {self.start:,}-{self.end:,}: {self.why}"


@dataclass
class ChunkData:
    """A chunk that passed its checks: its records decompressed and indexed."""

    offset: int
    start_ns: int
    end_ns: int
    raw: bytes
    op: np.ndarray
    channel: np.ndarray
    time: np.ndarray
    start: np.ndarray
    length: np.ndarray


@dataclass
class Scan:
    """What :func:`scan` found: the good records in file order as (offset, record or
    :class:`ChunkData`), the schemas and channels of an intact summary, the damage, and
    whether the file just stops (``truncated``) or ends with its footer."""

    size: int
    items: list = field(default_factory=list)
    summary_records: list = field(default_factory=list)
    damage: list[Damage] = field(default_factory=list)
    truncated: bool = False
    footer: bool = False


def _u64(buf, pos: int) -> int:
    return struct.unpack_from("<Q", buf, pos)[0]


def _parse(cls, body: bytes):
    stream = ReadDataStream(io.BytesIO(body))
    try:
        record = cls.read(stream)
    except Exception as exc:                       # noqa: BLE001 -- any parse failure is damage
        raise Damaged(f"does not parse ({type(exc).__name__})") from None
    if stream.count != len(body):
        raise Damaged(f"its fields fill {stream.count} of its {len(body)} bytes")
    return record


def _chunk(offset: int, body: bytes) -> ChunkData:
    c = _parse(Chunk, body)
    try:
        raw = DECOMPRESS[c.compression](c.data, c.uncompressed_size)
    except KeyError:
        raise Damaged(f"unknown compression {c.compression[:20]!r}") from None
    except Exception as exc:                       # noqa: BLE001 -- the libraries raise their own
        raise Damaged(f"does not decompress ({type(exc).__name__})") from None
    if len(raw) != c.uncompressed_size:
        raise Damaged(f"decompresses to {len(raw)} bytes, not the {c.uncompressed_size} it says")
    if c.uncompressed_crc and zlib.crc32(raw) != c.uncompressed_crc:
        raise Damaged("CRC mismatch")
    buf = np.frombuffer(raw, dtype=np.uint8)
    cap = len(buf) // 9 + 1
    arrays = [np.empty(cap, np.int64) for _ in range(5)]
    n = scan_chunk_nb(buf, *arrays)
    if n < 0:
        raise Damaged("its records run past its end")
    op, ch, t, start, length = (a[:n] for a in arrays)
    times = t[op == OP_MESSAGE]
    if len(times) and (int(times.min()), int(times.max())) != (c.message_start_time, c.message_end_time):
        raise Damaged("its message times do not match its header")
    return ChunkData(offset, c.message_start_time, c.message_end_time, raw, op, ch, t, start, length)


def _check_index(body: bytes, chunk: ChunkData | None) -> None:
    """A message index must list exactly its channel's messages in the chunk before it."""
    if len(body) < 6:
        raise Damaged("shorter than its fields")
    channel, nbytes = struct.unpack_from("<HI", body, 0)
    if nbytes % 16 or 6 + nbytes != len(body):
        raise Damaged("its entries do not fill it")
    if chunk is None:
        raise Damaged("no chunk before it")
    entries = np.frombuffer(body, dtype="<u8", offset=6).reshape(-1, 2).astype(np.int64)
    mine = (chunk.op == OP_MESSAGE) & (chunk.channel == channel)
    expected = np.stack([chunk.time[mine], chunk.start[mine] - MESSAGE_RECORD_OVERHEAD], axis=1)
    if not np.array_equal(entries[np.lexsort(entries.T[::-1])], expected[np.lexsort(expected.T[::-1])]):
        raise Damaged(f"does not match the messages of channel {channel} in the chunk before it")


PARSED = {Opcode.HEADER: Header, Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel,
          Opcode.METADATA: Metadata, Opcode.ATTACHMENT: Attachment, Opcode.DATA_END: DataEnd}


def _check_record(op: int, body: bytes):
    """Parse one record outside the chunks; Damaged if it fails its own check."""
    cls = PARSED.get(op)
    if cls is None:
        return None
    record = _parse(cls, body)
    if op == Opcode.ATTACHMENT and struct.unpack_from("<I", body, len(body) - 4)[0] != zlib.crc32(body[:-4]):
        raise Damaged("CRC mismatch")
    return record


def _label(op: int, record, summary: dict | None = None) -> str:
    """'schema 3 'skyloop/Truth'', 'metadata 'parameters'' ...: the name from the summary's
    intact copy when there is one (the record itself may be what is damaged)."""
    name = NAMES.get(op, f"record 0x{op:02x}")
    rid = getattr(record, "id", None)
    if summary and (op, rid) in summary:
        record = summary[op, rid]
    detail = getattr(record, "name", None) or getattr(record, "topic", None)
    ident = f" {rid}" if rid is not None else ""
    return f"{name}{ident} {detail!r}" if detail else f"{name}{ident}"


def scan(buf) -> Scan:
    """Walk ``buf`` (the whole file: bytes or an mmap) and check it (module docstring)."""
    out = Scan(len(buf))
    if bytes(buf[:len(MAGIC)]) != MAGIC:
        out.damage.append(Damage(0, len(MAGIC), "the leading MCAP magic", "wrong bytes"))
    footer_at, summary_start, chunk_starts = _footer(buf, out)
    _walk(buf, out, summary_start or footer_at or out.size, chunk_starts)
    return out


def _footer(buf, out: Scan) -> tuple[int | None, int | None, list[int]]:
    """Check the footer and the summary: (footer offset, start of an intact summary,
    chunk offsets of its index); Nones when there is no footer or no intact summary."""
    size = out.size
    at = size - FOOTER_BYTES
    if at < len(MAGIC) or buf[at] != Opcode.FOOTER or _u64(buf, at + 1) != 20:
        return None, None, []
    out.footer = True
    if bytes(buf[size - len(MAGIC):]) != MAGIC:
        out.damage.append(Damage(size - len(MAGIC), size, "the trailing MCAP magic", "wrong bytes"))
    f = _parse(Footer, bytes(buf[at + RECORD_HEAD:at + RECORD_HEAD + 20]))
    if not f.summary_start:
        return at, None, []
    if not (len(MAGIC) <= f.summary_start <= f.summary_offset_start <= at
            and zlib.crc32(buf[f.summary_start:at + RECORD_HEAD + 16]) == f.summary_crc):
        out.damage.append(Damage(min(f.summary_start, at), size,
                                 "the summary section (or the footer pointing at it)", "CRC mismatch"))
        return at, None, []
    starts, pos = [], f.summary_start
    while pos + RECORD_HEAD <= f.summary_offset_start:
        op, n = buf[pos], _u64(buf, pos + 1)
        body = bytes(buf[pos + RECORD_HEAD:pos + RECORD_HEAD + n])
        if op == Opcode.CHUNK_INDEX:
            starts.append(_parse(ChunkIndex, body).chunk_start_offset)
        elif op in (Opcode.SCHEMA, Opcode.CHANNEL):
            out.summary_records.append(_parse(Schema if op == Opcode.SCHEMA else Channel, body))
        pos += RECORD_HEAD + n
    return at, f.summary_start, sorted(starts)


def _resync(buf, pos: int, end: int, chunk_starts: list[int]) -> int:
    """Where the next record is likely to start after a damaged one at ``pos``: the next
    chunk of an intact summary's index, else the next place laid out like a chunk record
    or like the data end record, else ``end``."""
    for start in chunk_starts:
        if start > pos:
            return start
    best = end
    for comp in (b"lz4", b"zstd"):
        sig = struct.pack("<I", len(comp)) + comp
        at = buf.find(sig, pos + 1, end)
        while at != -1:
            rec = at - RECORD_HEAD - CHUNK_FIXED
            if rec > pos and buf[rec] == Opcode.CHUNK and at + len(sig) + 8 <= end:
                n = _u64(buf, rec + 1)
                if n == CHUNK_FIXED + len(sig) + 8 + _u64(buf, at + len(sig)) and rec + RECORD_HEAD + n <= end:
                    best = min(best, rec)
                    break
            at = buf.find(sig, at + 1, end)
    data_end = buf.find(bytes([Opcode.DATA_END]) + struct.pack("<Q", 4), pos + 1, end)
    return min(best, data_end) if data_end != -1 else best


class _Walk:
    """State of one walk through the data section."""

    def __init__(self, buf, out: Scan, end: int, chunk_starts: list[int]) -> None:
        self.buf, self.out, self.end, self.chunk_starts = buf, out, end, chunk_starts
        self.last_chunk: ChunkData | None = None
        self.chunk_damaged = False
        self.chunks: set[int] = set()                # offsets of the chunks read
        self.crc_table = None
        self.labels: dict[int, str] = {}             # offset -> what the record is
        self.summary = {(Opcode.SCHEMA if isinstance(r, Schema) else Opcode.CHANNEL, r.id): r
                        for r in out.summary_records}
        self.found = 0                               # damage found in the data section
        self.data_end = False

    def damage(self, start: int, stop: int, what: str, why: str) -> None:
        self.out.damage.append(Damage(start, stop, what, why))
        self.found += 1

    def run(self) -> None:
        buf, out, end = self.buf, self.out, self.end
        pos = len(MAGIC)
        while pos < end and not self.data_end:
            if pos + RECORD_HEAD > end:
                if out.footer:
                    self.damage(pos, end, "the end of the data section", "a partial record")
                else:
                    out.truncated = True
                break
            op, n = buf[pos], _u64(buf, pos + 1)
            stop = pos + RECORD_HEAD + n
            if op not in KNOWN or stop > end:
                nxt = _resync(buf, pos, end, self.chunk_starts)
                if nxt >= end and not out.footer and op in KNOWN:
                    out.truncated = True             # the last record was being written
                    break
                why = f"unknown record type 0x{op:02x}" if op not in KNOWN else "its length runs past the data"
                what = "the header" if pos == len(MAGIC) else f"a record ({NAMES.get(op, 'unknown')}?)"
                self.damage(pos, nxt, what, f"{why}; {nxt - pos:,} bytes skipped")
                pos = nxt
                continue
            self.record(pos, op, stop)
            pos = stop
        if not self.data_end and not out.footer:
            out.truncated = True                     # stopped between records: cut short
        elif not self.data_end and not out.truncated:
            self.damage(pos, out.size, "the data end record", "missing")
        elif self.data_end and not out.footer:
            if _summary_whole(buf, pos, out.size - FOOTER_BYTES):
                self.damage(out.size - FOOTER_BYTES, out.size, "the footer", "not a valid footer record")
            else:
                out.truncated = True                 # cut short in its summary: all data is there

    def record(self, pos: int, op: int, stop: int) -> None:
        body = bytes(self.buf[pos + RECORD_HEAD:stop])
        try:
            if op == Opcode.CHUNK:
                self.last_chunk, self.chunk_damaged = None, True
                self.last_chunk = _chunk(pos, body)
                self.chunk_damaged = False
                self.chunks.add(pos)
                self.labels[pos] = _chunk_label(self.buf, pos)
                self.out.items.append((pos, self.last_chunk))
                return
            if op == Opcode.MESSAGE_INDEX:
                if self.last_chunk is not None or not self.chunk_damaged:
                    _check_index(body, self.last_chunk)     # (a damaged chunk's index: nothing to check)
                return
            record = _check_record(op, body)
            if op == Opcode.HEADER and pos != len(MAGIC):
                raise Damaged("a second header")
            if op == Opcode.DATA_END:
                self.data_end = True
                if record.data_section_crc and zlib.crc32(self.buf[:pos]) != record.data_section_crc:
                    self.localise(pos)
                return
            self.labels[pos] = _label(op, record, self.summary)
            if op == Opcode.ATTACHMENT and record.name == RECORD_CRCS:
                self.crc_table = json.loads(record.data)["records"]
            elif record is not None:
                self.out.items.append((pos, record))
        except Damaged as exc:
            if op == Opcode.CHUNK:
                what = _chunk_label(self.buf, pos)
            else:
                try:                             # its name, if it parses (a CRC failed)
                    what = _label(op, _parse(PARSED[op], body), self.summary)
                except (Damaged, KeyError):
                    what = _label(op, None)
            self.damage(pos, stop, "the header" if pos == len(MAGIC) else what, str(exc))

    def localise(self, data_end_at: int) -> None:
        """The data section CRC failed: name the record(s) the record-CRC table says changed."""
        if self.crc_table is None:
            if not self.found:
                self.damage(0, data_end_at, "a header, schema, channel or metadata record",
                            "the data section CRC does not match (no record-CRC table says which)")
            return
        known = {d.start for d in self.out.damage}
        bad = set()
        for offset, length, crc in self.crc_table:
            if offset not in known and zlib.crc32(self.buf[offset:offset + length]) != crc:
                bad.add(offset)
                self.damage(offset, offset + length, self.labels.get(offset, "a record"),
                            "CRC mismatch (record-CRC table)" if offset not in self.chunks else
                            "its compressed bytes changed (its messages still check out and were read)")
        # a chunk whose bytes changed but still decompress to its CRC keeps its messages
        self.out.items = [(o, r) for o, r in self.out.items if o not in bad or isinstance(r, ChunkData)]
        if not self.found:
            self.damage(data_end_at, data_end_at + RECORD_HEAD + 4, "the data end record",
                        "its data section CRC is wrong (every record checks out)")


def _summary_whole(buf, pos: int, footer_at: int) -> bool:
    """Whether summary records run from ``pos`` exactly to ``footer_at`` (then a damaged
    footer follows them; a file cut short in its summary ends mid-record instead)."""
    while pos + RECORD_HEAD <= footer_at:
        if buf[pos] not in KNOWN:
            return False
        pos += RECORD_HEAD + _u64(buf, pos + 1)
    return pos == footer_at


def _walk(buf, out: Scan, end: int, chunk_starts: list[int]) -> None:
    _Walk(buf, out, end, chunk_starts).run()


def _chunk_label(buf, pos: int) -> str:
    try:
        t0, t1 = struct.unpack_from("<QQ", buf, pos + RECORD_HEAD)
    except struct.error:
        return "a chunk"
    return f"the chunk of log time {t0 * 1e-9:.2f}-{t1 * 1e-9:.2f} s"
