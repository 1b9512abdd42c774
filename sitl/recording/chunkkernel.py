"""Numba kernel that lays out one MCAP chunk: Message records in log-time order and the
Message Index records of every channel (MCAP spec: Message op 0x05, Message Index op
0x07; integers little-endian).  One call per chunk instead of Python per message.
"""
from __future__ import annotations

import numpy as np
from numba import njit

OP_MESSAGE = 0x05
OP_MESSAGE_INDEX = 0x07
MESSAGE_RECORD_OVERHEAD = 1 + 8 + 2 + 4 + 8 + 8     # opcode, length, channel, sequence, 2 times
INDEX_HEADER = 1 + 8 + 2 + 4                        # opcode, length, channel, array byte length
VARIABLE = -1                                        # batch size marker: per-message lengths given


@njit(cache=True)
def _put(buf: np.ndarray, pos: int, value: int, nbytes: int) -> None:
    for k in range(nbytes):
        buf[pos + k] = (value >> (8 * k)) & 0xFF


@njit(cache=True)
def stable_order_nb(keys: np.ndarray) -> np.ndarray:
    """Indices that sort ``keys`` stably (equal keys keep their order): a bottom-up merge
    sort -- what ``np.argsort(kind="mergesort")`` gives, for a tenth of its compile time."""
    n = len(keys)
    order = np.arange(n)
    spare = np.empty(n, dtype=np.int64)
    width = 1
    while width < n:
        for lo in range(0, n, 2 * width):
            mid = min(lo + width, n)
            hi = min(lo + 2 * width, n)
            i, j, k = lo, mid, lo
            while i < mid and j < hi:
                if keys[order[j]] < keys[order[i]]:
                    spare[k] = order[j]
                    j += 1
                else:
                    spare[k] = order[i]
                    i += 1
                k += 1
            while i < mid:
                spare[k] = order[i]
                i += 1
                k += 1
            while j < hi:
                spare[k] = order[j]
                j += 1
                k += 1
        order, spare = spare, order
        width *= 2
    return order


@njit(cache=True)
def build_chunk_nb(payload: np.ndarray, t_ns: np.ndarray, counts: np.ndarray, sizes: np.ndarray,
                   channels: np.ndarray, seq0: np.ndarray, var_lengths: np.ndarray,
                   records: np.ndarray, index: np.ndarray, index_offset: np.ndarray) -> int:
    """Lay out a chunk of batches.

    Batch ``b`` holds ``counts[b]`` messages of channel ``channels[b]`` (one batch per
    channel), numbered from ``seq0[b]``, each ``sizes[b]`` bytes long, or -1: lengths
    taken in turn from ``var_lengths``.  ``payload`` is the payloads back to back and
    ``t_ns`` their log times, in batch order.  Writes the Message records sorted by time
    (stable) into ``records`` and each channel's Message Index into ``index`` (its offset
    there into ``index_offset[b]``).  ``records`` must hold exactly
    ``len(payload) + n * MESSAGE_RECORD_OVERHEAD`` bytes and ``index``
    ``nb * INDEX_HEADER + 16 * n``; returns the bytes written to ``records``."""
    n = len(t_ns)
    nb = len(counts)
    length = np.empty(n, dtype=np.int64)
    offset = np.empty(n, dtype=np.int64)
    batch = np.empty(n, dtype=np.int64)
    seq = np.empty(n, dtype=np.int64)
    i = 0
    v = 0
    pos = 0
    for b in range(nb):
        for k in range(counts[b]):
            size = sizes[b]
            if size < 0:
                size = var_lengths[v]
                v += 1
            length[i] = size
            offset[i] = pos
            batch[i] = b
            seq[i] = (seq0[b] + k) & 0xFFFFFFFF
            pos += size
            i += 1
    order = stable_order_nb(t_ns)
    rec_pos = np.empty(n, dtype=np.int64)
    pos = 0
    for k in range(n):
        i = order[k]
        rec_pos[i] = pos
        records[pos] = OP_MESSAGE
        _put(records, pos + 1, MESSAGE_RECORD_OVERHEAD - 9 + length[i], np.int64(8))
        _put(records, pos + 9, channels[batch[i]], np.int64(2))
        _put(records, pos + 11, seq[i], np.int64(4))
        _put(records, pos + 15, t_ns[i], np.int64(8))
        _put(records, pos + 23, t_ns[i], np.int64(8))
        dst = pos + MESSAGE_RECORD_OVERHEAD
        src = offset[i]                   # a loop, not a slice copy: its shape check and
        for j in range(length[i]):        # error message cost ~5 s of compiling on a first run
            records[dst + j] = payload[src + j]
        pos = dst + length[i]
    written = pos
    # message indexes: entries in log-time order per channel
    start = np.zeros(nb + 1, dtype=np.int64)
    for b in range(nb):
        start[b + 1] = start[b] + counts[b]
    ipos = 0
    fill = np.empty(nb, dtype=np.int64)
    for b in range(nb):
        index_offset[b] = ipos
        index[ipos] = OP_MESSAGE_INDEX
        _put(index, ipos + 1, 2 + 4 + 16 * counts[b], np.int64(8))
        _put(index, ipos + 9, channels[b], np.int64(2))
        _put(index, ipos + 11, 16 * counts[b], np.int64(4))
        fill[b] = ipos + INDEX_HEADER
        ipos += INDEX_HEADER + 16 * counts[b]
    for k in range(n):
        i = order[k]
        b = batch[i]
        _put(index, fill[b], t_ns[i], np.int64(8))
        _put(index, fill[b] + 8, rec_pos[i], np.int64(8))
        fill[b] += 16
    return written


@njit(cache=True)
def _get(buf: np.ndarray, pos: int, nbytes: int) -> int:
    value = 0
    for k in range(nbytes):
        value |= int(buf[pos + k]) << (8 * k)
    return value


@njit(cache=True)
def scan_chunk_nb(records: np.ndarray, opcode: np.ndarray, channel: np.ndarray, log_time: np.ndarray,
                  start: np.ndarray, length: np.ndarray) -> int:
    """Index the records of a decompressed chunk: for record ``i`` its opcode, and for
    Message records the channel id, log time and payload ``records[start:start+length]``
    (other records: ``start``/``length`` span the record body).  The output arrays need
    one slot per record (len(records) // 9 is always enough).  Returns the record count,
    or -1 when a record runs past the end (a corrupt chunk)."""
    pos = 0
    n = 0
    size = len(records)
    while pos < size:
        if pos + 9 > size:
            return -1
        op = records[pos]
        body = _get(records, pos + 1, np.int64(8))
        if body < 0 or pos + 9 + body > size:
            return -1
        opcode[n] = op
        if op == OP_MESSAGE:
            if body < MESSAGE_RECORD_OVERHEAD - 9:
                return -1
            channel[n] = _get(records, pos + 9, np.int64(2))
            log_time[n] = _get(records, pos + 15, np.int64(8))
            start[n] = pos + MESSAGE_RECORD_OVERHEAD
            length[n] = body - (MESSAGE_RECORD_OVERHEAD - 9)
        else:
            channel[n] = -1
            log_time[n] = 0
            start[n] = pos + 9
            length[n] = body
        pos += 9 + body
        n += 1
    return n
