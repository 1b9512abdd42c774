"""A damaged recording is reported as damaged -- a flipped byte anywhere (header, schemas,
channels, metadata, attachments, chunks, message indexes, data end, summary, footer, the
magic at either end) is found and named with its place in the file -- never passed off as
a truncated one; what was read around the damage is exact, and the analysis commands
refuse it unless asked to work on the part that was read (--allow-partial)."""
from __future__ import annotations

import re

import numpy as np
import pytest
from mcap.writer import Writer

from tests.recordings import record, run_cli
from tools.logs.integrity import ChunkData, scan
from tools.logs.reader import FlightLog

STRIDE = 23                           # bytes between flips outside the chunks
CHUNK_FLIPS = 150                     # random flips inside the chunks


@pytest.fixture(scope="module")
def short_log(tmp_path_factory):
    """A complete 2.2 s recording (a few chunks, every kind of record)."""
    return record(tmp_path_factory.mktemp("short") / "short.mcap", 3, lambda sim: sim.run_for(2.2))


def _offsets(data: bytes) -> list[int]:
    """Where to flip: every record's opcode, length, first and last bytes, every STRIDE-th byte
    outside the chunks (the summary and footer included), the last 64 bytes, and random
    bytes inside the chunks."""
    whole = scan(data)
    assert not whole.damage and not whole.truncated
    chunks = [(o, o + 9 + int.from_bytes(data[o + 1:o + 9], "little")) for o, i in whole.items
              if isinstance(i, ChunkData)]
    inside = np.zeros(len(data), dtype=bool)
    for a, b in chunks:
        inside[a + 40:b] = True                          # a chunk's data (its header is swept)
    offs = set(range(0, 64)) | set(range(len(data) - 64, len(data)))
    offs |= {o for o in range(0, len(data), STRIDE) if not inside[o]}
    pos = 8
    while pos + 9 <= len(data):                            # record heads and tails, data and summary
        n = int.from_bytes(data[pos + 1:pos + 9], "little")
        offs |= {pos, pos + 1, pos + 8, pos + 9, pos + 8 + n}       # opcode, length, body, last byte
        pos += 9 + n
        if data[pos - 9 - n] == 0x02:                      # the footer: then the closing magic
            break
    rng = np.random.default_rng(7)
    offs |= set(rng.choice(np.flatnonzero(inside), CHUNK_FLIPS, replace=False).tolist())
    return sorted(o for o in offs if o < len(data))


def test_a_flipped_byte_anywhere_is_found_and_named_where_it_is(short_log):
    data = short_log.read_bytes()
    offsets = _offsets(data)
    assert len(offsets) > 1500
    missed, misplaced = [], []
    for o in offsets:
        bad = bytearray(data)
        bad[o] ^= 0x10
        found = scan(bytes(bad))
        if not found.damage or found.truncated:
            missed.append(o)
        elif not any(d.start <= o < max(d.end, d.start + 1) for d in found.damage):
            misplaced.append((o, [d.describe() for d in found.damage]))
    assert missed == [] and misplaced == []


def test_a_damaged_chunk_is_skipped_and_the_rest_read_exactly(square_log, tmp_path):
    data = square_log.read_bytes()
    full = FlightLog(square_log).table("/truth")
    chunks = [i for _, i in scan(data).items if isinstance(i, ChunkData)]
    hit = chunks[len(chunks) // 2]
    bad = bytearray(data)
    bad[hit.offset + 200] ^= 0x01
    path = tmp_path / "flipped.mcap"
    path.write_bytes(bytes(bad))
    log = FlightLog(path)
    assert log.damaged and not log.truncated
    truth = log.table("/truth")
    lost = (full["t_us"] * 1000 >= hit.start_ns) & (full["t_us"] * 1000 <= hit.end_ns)
    assert 0 < lost.sum() <= 51 and np.array_equal(truth, full[~lost])         # nothing invented
    info = run_cli("info", str(path))
    assert info.returncode == 1, info.stderr
    out = info.stdout
    assert "DAMAGED (1 damaged record)" in out and "TRUNCATED" not in out and "no summary" not in out
    assert f"bytes {hit.offset:,}-" in out and "CRC mismatch" in out
    spans = re.search(r"read around the damage: log time 0.00-([\d.]+) s, ([\d.]+)-([\d.]+) s", out)
    assert spans and float(spans[1]) < hit.start_ns * 1e-9 and float(spans[2]) > hit.end_ns * 1e-9
    for args in (["analyze"], ["replay", "--resim"], ["plot", "--out", str(tmp_path / "p")],
                 ["export", "--csv", str(tmp_path / "csv")]):
        refused = run_cli(args[0], str(path), *args[1:])
        assert refused.returncode == 2 and "is damaged" in refused.stderr and "--allow-partial" in refused.stderr
        assert "Traceback" not in refused.stderr
        partial = run_cli(args[0], str(path), *args[1:], "--allow-partial")
        assert partial.returncode == 0, (args, partial.stderr)
        assert "DAMAGED" in partial.stderr
    resim = run_cli("replay", str(path), "--resim", "--allow-partial")
    assert "matches the recording exactly" in resim.stdout and "damaged" in resim.stdout


def test_not_a_skyloop_recording_says_what_is_missing(tmp_path):
    path = tmp_path / "truth-only.mcap"
    with open(path, "wb") as fh:
        w = Writer(fh)
        w.start()
        ch = w.register_channel("/truth", "json", w.register_schema("t", "jsonschema", b"{}"))
        w.add_message(ch, 1000, b"{}", 1000)
        w.finish()
    proc = run_cli("analyze", str(path))
    assert proc.returncode == 2
    assert "no 'skyloop' metadata record" in proc.stderr and "/truth channel" not in proc.stderr
