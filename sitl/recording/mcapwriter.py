"""An MCAP writer that takes whole batches of messages per chunk.

``mcap.writer.Writer.add_message`` costs about 3 us of Python per message; at 100 Hz on
the half-dozen state channels that alone is ~25 % of the lockstep loop's time.  This
writer keeps the file format and every record type of the ``mcap`` library (header,
schemas, channels, chunks, chunk and message indexes, statistics, summary offsets,
footer -- all serialised with :mod:`mcap.records`) but builds the Message and
MessageIndex records of a chunk with NumPy, a batch per channel at a time.

Integrity: the data end record carries the CRC of the whole data section (the MCAP
spec's optional ``data_section_crc``), and an attachment ``skyloop/record-crcs.json``
written last holds the CRC of every record that has no checksum of its own (header,
schemas, channels, metadata) and of every chunk record as written (its own CRC covers
only what it decompresses to), so a reader can name any record a flipped byte hit.

Crash safety: every :meth:`write_chunk` ends with the chunk and its message indexes
written through to the operating system, so a SIGKILL loses only what was not yet handed
to ``write_chunk``; :meth:`sync` (called by the recorder about once a wall-clock second)
also survives power loss.  Schema and channel records go in the data section before the
first message of their channel, so a reader of a file cut short still decodes it.
"""
from __future__ import annotations

import json
import os
import struct
import zlib
from dataclasses import dataclass
from typing import BinaryIO

import lz4.frame
import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (Attachment, AttachmentIndex, Channel, Chunk, ChunkIndex, DataEnd,
                          Footer, Header, Metadata, MetadataIndex, Schema, Statistics,
                          SummaryOffset)

from sitl.recording.chunkkernel import INDEX_HEADER, MESSAGE_RECORD_OVERHEAD, VARIABLE, build_chunk_nb

MCAP_MAGIC = b"\x89MCAP0\r\n"
RECORD_CRCS = "skyloop/record-crcs.json"     # attachment: [offset, length, crc32] per record
ZSTD_LEVEL = 1                          # ~3x faster than the default 3, ~10 % larger


@dataclass
class Batch:
    """Messages of one channel for one chunk.

    ``log_time_ns``: int64 array (N,), non-decreasing.  ``payload``: either a structured
    array of N fixed-size messages (encoded by ``tobytes``) or a list of N ``bytes``."""

    channel_id: int
    log_time_ns: np.ndarray
    payload: object

    def __len__(self) -> int:
        return len(self.log_time_ns)


def _payload_bytes(batch: Batch) -> tuple[np.ndarray, int, np.ndarray | None]:
    """(payload bytes as uint8, message size or VARIABLE, per-message lengths or None)."""
    if isinstance(batch.payload, np.ndarray):
        data = np.ascontiguousarray(batch.payload)
        return data.view(np.uint8).reshape(-1), data.dtype.itemsize, None
    lengths = np.fromiter((len(d) for d in batch.payload), dtype=np.int64, count=len(batch.payload))
    return np.frombuffer(b"".join(batch.payload), dtype=np.uint8), VARIABLE, lengths


class McapWriter:
    """Writes one MCAP stream: register schemas/channels, then :meth:`write_chunk` per
    batch period, then :meth:`finish`.  ``compression``: "zstd", "lz4" or ""."""

    def __init__(self, stream: BinaryIO, *, profile: str = "", library: str = "skyloop",
                 compression: str = "zstd") -> None:
        if compression not in ("zstd", "lz4", ""):
            raise ValueError(f"compression: expected zstd, lz4 or '', got {compression!r}")
        self._stream = stream
        self._compression = compression
        self._zstd = zstandard.ZstdCompressor(level=ZSTD_LEVEL) if compression == "zstd" else None
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._attachment_indexes: list[AttachmentIndex] = []
        self._counts: dict[int, int] = {}
        self._message_count = 0
        self._start_ns: int | None = None
        self._end_ns = 0
        self._offset = 0
        self._data_crc = 0                   # CRC-32 of everything written before the data end
        self._record_crcs: list[list[int]] = []
        self.finished = False
        self._write(MCAP_MAGIC)
        self._write_checked(self._record(Header(profile, library)))
        self.flush()

    # ------------------------------------------------------------------ registration
    def add_schema(self, name: str, encoding: str, data: bytes) -> int:
        schema = Schema(id=len(self._schemas) + 1, data=data, encoding=encoding, name=name)
        self._schemas.append(schema)
        self._write_checked(self._record(schema))
        return schema.id

    def add_channel(self, topic: str, message_encoding: str, schema_id: int,
                    metadata: dict[str, str] | None = None) -> int:
        channel = Channel(id=len(self._channels) + 1, topic=topic, message_encoding=message_encoding,
                          metadata=dict(metadata or {}), schema_id=schema_id)
        self._channels.append(channel)
        self._counts[channel.id] = 0
        self._write_checked(self._record(channel))
        return channel.id

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        raw = self._record(Metadata(name=name, metadata={str(k): str(v) for k, v in data.items()}))
        self._metadata_indexes.append(MetadataIndex(offset=self._offset, length=len(raw), name=name))
        self._write_checked(raw)

    def add_attachment(self, name: str, media_type: str, data: bytes, log_time_ns: int = 0,
                       create_time_ns: int = 0) -> None:
        raw = self._record(Attachment(create_time=create_time_ns, log_time=log_time_ns, name=name,
                                      media_type=media_type, data=data))
        self._attachment_indexes.append(AttachmentIndex(
            offset=self._offset, length=len(raw), log_time=log_time_ns, create_time=create_time_ns,
            data_size=len(data), name=name, media_type=media_type))
        self._write(raw)

    # ------------------------------------------------------------------ data
    def write_chunk(self, batches: list[Batch]) -> int:
        """Write the batches (at most one per channel) as one chunk -- messages in
        log-time order, stable in the given batch order -- plus its message indexes;
        returns the number of messages written."""
        batches = [b for b in batches if len(b)]
        if not batches:
            return 0
        blobs, times, var = [], [], []
        desc = np.empty((4, len(batches)), dtype=np.int64)      # count, size, channel, seq0
        for j, b in enumerate(batches):
            blob, size, lengths = _payload_bytes(b)
            blobs.append(blob)
            times.append(b.log_time_ns)
            if lengths is not None:
                var.append(lengths)
            n = len(b)
            desc[:, j] = (n, size, b.channel_id, self._counts[b.channel_id])
            self._counts[b.channel_id] += n
        payload = np.concatenate(blobs)
        t = np.concatenate(times).astype(np.int64, copy=False)
        n = len(t)
        records = np.empty(len(payload) + n * MESSAGE_RECORD_OVERHEAD, dtype=np.uint8)
        index = np.empty(len(batches) * INDEX_HEADER + 16 * n, dtype=np.uint8)
        index_offset = np.empty(len(batches), dtype=np.int64)
        var_lengths = np.concatenate(var) if var else np.zeros(0, dtype=np.int64)
        build_chunk_nb(payload, t, desc[0], desc[1], desc[2], desc[3], var_lengths, records, index,
                       index_offset)
        t_min, t_max = int(t.min()), int(t.max())
        self._write_chunk_record(records.tobytes(), t_min, t_max, index.tobytes(),
                                 dict(zip(desc[2].tolist(), index_offset.tolist())))
        self._message_count += n
        self._start_ns = t_min if self._start_ns is None else min(self._start_ns, t_min)
        self._end_ns = max(self._end_ns, t_max)
        self.flush()
        return n

    def _write_chunk_record(self, records: bytes, t_min: int, t_max: int, index: bytes,
                            index_offsets: dict[int, int]) -> None:
        if self._compression == "zstd":
            compressed = self._zstd.compress(records)
        elif self._compression == "lz4":
            compressed = lz4.frame.compress(records)
        else:
            compressed = records
        chunk = Chunk(compression=self._compression, data=compressed, message_start_time=t_min,
                      message_end_time=t_max, uncompressed_crc=zlib.crc32(records),
                      uncompressed_size=len(records))
        chunk_raw = self._record(chunk)
        chunk_start = self._offset
        self._write_checked(chunk_raw)          # compressed bytes can change yet decompress the same
        index_start = self._offset
        self._write(index)
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=t_min, message_end_time=t_max, chunk_start_offset=chunk_start,
            chunk_length=len(chunk_raw),
            message_index_offsets={cid: index_start + off for cid, off in index_offsets.items()},
            message_index_length=len(index), compression=self._compression,
            compressed_size=len(compressed), uncompressed_size=len(records)))

    # ------------------------------------------------------------------ end
    @property
    def message_counts(self) -> dict[int, int]:
        return dict(self._counts)

    def finish(self) -> None:
        """Data end, summary (schemas, channels, statistics, indexes, offsets), footer."""
        if self.finished:
            return
        table = json.dumps({"records": self._record_crcs}, separators=(",", ":")).encode()
        self.add_attachment(RECORD_CRCS, "application/json", table)      # its own CRC covers it
        self._write(self._record(DataEnd(self._data_crc)))
        summary_start = self._offset
        builder = RecordBuilder()
        offsets = []

        def group(opcode: Opcode, records) -> None:
            start = builder.count
            for r in records:
                r.write(builder)
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + start,
                                         group_length=builder.count - start))

        group(Opcode.SCHEMA, self._schemas)
        group(Opcode.CHANNEL, self._channels)
        group(Opcode.STATISTICS, [Statistics(
            attachment_count=len(self._attachment_indexes), channel_count=len(self._channels),
            channel_message_counts=dict(self._counts), chunk_count=len(self._chunk_indexes),
            message_count=self._message_count, message_end_time=self._end_ns,
            message_start_time=self._start_ns or 0, metadata_count=len(self._metadata_indexes),
            schema_count=len(self._schemas))])
        group(Opcode.CHUNK_INDEX, self._chunk_indexes)
        group(Opcode.ATTACHMENT_INDEX, self._attachment_indexes)
        group(Opcode.METADATA_INDEX, self._metadata_indexes)
        offset_start = summary_start + builder.count
        for o in offsets:
            o.write(builder)
        summary = builder.end()
        crc = zlib.crc32(summary)
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, offset_start), crc)
        self._write(summary + self._record(Footer(summary_start=summary_start,
                                                  summary_offset_start=offset_start,
                                                  summary_crc=crc)) + MCAP_MAGIC)
        self.flush()
        self.sync()
        self.finished = True

    # ------------------------------------------------------------------ io
    @staticmethod
    def _record(record) -> bytes:
        builder = RecordBuilder()
        record.write(builder)
        return builder.end()

    def _write(self, data: bytes) -> None:
        self._stream.write(data)
        self._offset += len(data)
        self._data_crc = zlib.crc32(data, self._data_crc)

    def _write_checked(self, raw: bytes) -> None:
        """A record whose bytes no checksum of its own covers: its CRC goes in the
        record-CRC table."""
        self._record_crcs.append([self._offset, len(raw), zlib.crc32(raw)])
        self._write(raw)

    def flush(self) -> None:
        self._stream.flush()

    def sync(self) -> None:
        """fsync when the stream is a real file (survives power loss)."""
        try:
            fd = self._stream.fileno()
        except (AttributeError, OSError, ValueError):
            return
        os.fsync(fd)
