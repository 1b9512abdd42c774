"""MAVLink 2 message signing on raw frames: verify what arrives, sign what leaves.

A signed MAVLink 2 frame has the incompatibility flag ``MAVLINK_IFLAG_SIGNED`` set and
13 bytes after its CRC: the link id (1 byte), a timestamp (6 bytes little-endian, in
10 us units since 2015-01-01 00:00 UTC) and the signature, the first 6 bytes of
SHA-256(secret key + every byte of the frame before the signature).

Verification follows the MAVLink C library's ``mavlink_signature_check`` (what ArduPilot
runs): the signature is checked first, then the timestamp against one table of streams
shared by every link, a stream being (link id, system id, component id) -- a packet
whose timestamp is not after its stream's last one is a replay; a stream not seen yet
is accepted only if its timestamp is at most one minute behind ours.  Our timestamp
moves forward with the wall clock, with every packet we sign (strictly increasing, so
each link's stream is strictly increasing too) and with every valid packet received.

The frame work is byte slicing, one CRC (pymavlink's, ``fastcrc`` when installed) and
one SHA-256 of a precomputed key state per packet: a few microseconds.  Nothing here
runs while no key is set -- the links then have no signer and the loop skips the gate.
"""
from __future__ import annotations

import enum
import hashlib
import hmac
import threading
import time

from sitl.mavlink.codec import mavlink

STX_V1, STX_V2 = mavlink.PROTOCOL_MARKER_V1, mavlink.PROTOCOL_MARKER_V2
SIGNED_FLAG = mavlink.MAVLINK_IFLAG_SIGNED
SIGNATURE_LEN = mavlink.MAVLINK_SIGNATURE_BLOCK_LEN        # link id + timestamp + signature
V1_OVERHEAD = 6 + 2                                         # header + CRC
V2_OVERHEAD = 10 + 2
KEY_LEN = 32
EPOCH_2015_S = 1420070400                                   # 2015-01-01 00:00 UTC, Unix time
TICKS_PER_S = 100_000                                       # timestamp unit: 10 us
NEW_STREAM_WINDOW = 60 * TICKS_PER_S                        # mavlink_signature_check: 6000*1000
MAX_TIMESTAMP = (1 << 48) - 1                               # six bytes
# The C library keeps 16 streams and refuses a 17th; a stream more than the new-stream
# window behind our clock can be forgotten safely (its packets would be refused as stale
# anyway), so the table only fills with streams active within the last minute.
MAX_STREAMS = 64
SETUP_SIGNING_ID = mavlink.MAVLINK_MSG_ID_SETUP_SIGNING
# What ArduPilot's accept_unsigned_callback lets through unsigned: radio status reports
# (a SiK radio injects them into the stream and cannot sign); RADIO_RC_CHANNELS is 420
# in MAVLink's development dialect (not in this pymavlink's ardupilotmega)
UNSIGNED_ALLOWED = frozenset({mavlink.MAVLINK_MSG_ID_RADIO_STATUS, mavlink.MAVLINK_MSG_ID_RADIO,
                              getattr(mavlink, "MAVLINK_MSG_ID_RADIO_RC_CHANNELS", 420)})


class Verdict(enum.Enum):
    """What signature checking made of one frame."""

    SIGNED = "signed"                    # a valid signature, a fresh timestamp: accepted
    UNSIGNED = "unsigned"                # a MAVLink 2 frame without a signature
    MAVLINK1 = "mavlink1"                # MAVLink 1 cannot be signed
    BAD_SIGNATURE = "bad signature"      # another key, or altered bytes
    REPLAYED = "replayed"                # timestamp not after the last of its stream
    STALE = "stale"                      # a new stream more than a minute behind our clock
    STREAMS_FULL = "streams full"        # too many streams active within the last minute
    MALFORMED = "malformed"              # not one whole frame


def timestamp_at(unix_s: float) -> int:
    """The MAVLink signing timestamp (10 us units since 2015-01-01 UTC) of a Unix time."""
    return min(MAX_TIMESTAMP, max(0, int((unix_s - EPOCH_2015_S) * TICKS_PER_S)))


def frame_msgid(frame) -> int:
    """Message id of a raw MAVLink 1 or 2 frame (-1 if it is neither)."""
    if len(frame) >= 10 and frame[0] == STX_V2:
        return frame[7] | frame[8] << 8 | frame[9] << 16
    if len(frame) >= 6 and frame[0] == STX_V1:
        return frame[5]
    return -1


def frame_spans(data) -> list[tuple[int, int]] | None:
    """(start, end) of each frame when ``data`` is whole MAVLink frames back to back,
    else None."""
    spans, i, n = [], 0, len(data)
    while i < n:
        if data[i] == STX_V2 and i + 3 <= n:
            end = i + V2_OVERHEAD + data[i + 1] + (SIGNATURE_LEN if data[i + 2] & SIGNED_FLAG else 0)
        elif data[i] == STX_V1 and i + 2 <= n:
            end = i + V1_OVERHEAD + data[i + 1]
        else:
            return None
        if end > n:
            return None
        spans.append((i, end))
        i = end
    return spans


def _crc(head, msgid: int) -> int | None:
    """MAVLink CRC of ``head`` (a frame's header and payload: everything before its CRC;
    the STX is not covered), None for a message this dialect does not know."""
    extra = _CRC_EXTRA.get(msgid)
    if extra is None:
        return None
    if _mcrf4xx is not None:                    # fastcrc: one call
        return _mcrf4xx(bytes(head[1:]) + extra, 0xFFFF)
    crc = mavlink.x25crc(bytes(head[1:]))
    crc.accumulate(extra)
    return crc.crc


_CRC_EXTRA = {mid: bytes((cls.crc_extra,)) for mid, cls in mavlink.mavlink_map.items()}
_mcrf4xx = getattr(mavlink, "mcrf4xx", None)


class Signing:
    """The signing state of one vehicle: secret key, our timestamp, the stream table.

    Used from the loop and (``sign`` only) the boot beacon's thread: the timestamp is
    advanced under a lock.  The key itself is never logged, printed or recorded."""

    def __init__(self, clock=time.time) -> None:
        self.clock = clock                      # Unix time, s
        self.timestamp = 0
        self.streams: dict[tuple[int, int, int], int] = {}
        self._key: bytes | None = None
        self._keyed = None                      # SHA-256 state after the key
        self._lock = threading.Lock()

    def __repr__(self) -> str:
        return f"Signing(active={self.active}, timestamp={self.timestamp})"

    @property
    def active(self) -> bool:
        return self._keyed is not None

    def now(self) -> int:
        return timestamp_at(self.clock())

    def install(self, key: bytes, timestamp: int = 0) -> None:
        """Sign and verify with ``key`` (32 bytes) from now on.  The timestamp never goes
        back: max(ours, ``timestamp``, the wall clock).  A new key starts a new stream
        table (the old streams were signed with another key)."""
        key = bytes(key)
        if len(key) != KEY_LEN:
            raise ValueError(f"signing key: expected {KEY_LEN} bytes, got {len(key)}")
        with self._lock:
            if not self.matches(key):
                self.streams.clear()
            self._key = key
            self._keyed = hashlib.sha256(key)
            self.timestamp = min(MAX_TIMESTAMP, max(self.timestamp, int(timestamp), self.now()))

    def disable(self) -> None:
        with self._lock:
            self._key = None
            self._keyed = None
            self.streams.clear()

    def for_storage(self) -> tuple[bytes, int] | None:
        """(key, timestamp) for the key file; None while signing is off."""
        with self._lock:
            return None if self._key is None else (self._key, self.timestamp)

    def matches(self, key: bytes) -> bool:
        """Whether ``key`` is the key in use (constant time)."""
        return self._key is not None and hmac.compare_digest(self._key, bytes(key))

    # -- inbound -----------------------------------------------------------------------
    def check(self, frame) -> Verdict:
        """Verify one whole raw frame (a parsed message's ``get_msgbuf()``)."""
        keyed = self._keyed
        n = len(frame)
        if n < V1_OVERHEAD or keyed is None:
            return Verdict.MALFORMED
        if frame[0] == STX_V1:
            return Verdict.MAVLINK1
        if frame[0] != STX_V2 or n < V2_OVERHEAD:
            return Verdict.MALFORMED
        if not frame[2] & SIGNED_FLAG:
            return Verdict.UNSIGNED
        if n != V2_OVERHEAD + frame[1] + SIGNATURE_LEN:
            return Verdict.MALFORMED
        h = keyed.copy()
        h.update(frame[:-6])
        if not hmac.compare_digest(h.digest()[:6], bytes(frame[-6:])):
            return Verdict.BAD_SIGNATURE
        stamp = int.from_bytes(frame[-12:-6], "little")
        stream = (frame[-13], frame[5], frame[6])
        with self._lock:
            last = self.streams.get(stream)
            if last is None:
                if stamp + NEW_STREAM_WINDOW < self.timestamp:
                    return Verdict.STALE
                if len(self.streams) >= MAX_STREAMS and not self._forget_stale_streams():
                    return Verdict.STREAMS_FULL
            elif stamp <= last:
                return Verdict.REPLAYED
            self.streams[stream] = stamp
            if stamp > self.timestamp:
                self.timestamp = stamp          # our next timestamp is at least this one
        return Verdict.SIGNED

    def _forget_stale_streams(self) -> bool:
        horizon = self.timestamp - NEW_STREAM_WINDOW
        for stream in [s for s, t in self.streams.items() if t < horizon]:
            del self.streams[stream]
        return len(self.streams) < MAX_STREAMS

    # -- outbound ----------------------------------------------------------------------
    def sign(self, link_id: int, data: bytes) -> bytes:
        """``data`` (MAVLink frames, normally one) with each unsigned MAVLink 2 frame
        signed for ``link_id``; anything else goes as it is."""
        keyed = self._keyed
        if keyed is None:
            return data
        n = len(data)
        if n >= V2_OVERHEAD and data[0] == STX_V2 and not data[2] & SIGNED_FLAG \
                and n == V2_OVERHEAD + data[1]:
            return self._sign_one(keyed, link_id, data)
        spans = frame_spans(data)
        if spans is None:
            return data
        return b"".join(self._sign_one(keyed, link_id, data[a:b]) if data[a] == STX_V2
                        and not data[a + 2] & SIGNED_FLAG else data[a:b] for a, b in spans)

    def _sign_one(self, keyed, link_id: int, frame: bytes) -> bytes:
        head = bytearray(frame[:-2])
        head[2] |= SIGNED_FLAG                  # the flag is under the CRC: recompute it
        crc = _crc(head, frame_msgid(frame))
        if crc is None:
            return frame
        wall = int((self.clock() - EPOCH_2015_S) * TICKS_PER_S)
        with self._lock:
            stamp = self.timestamp = min(MAX_TIMESTAMP, max(self.timestamp + 1, wall))
        head += crc.to_bytes(2, "little")
        head.append(link_id & 0xFF)
        head += stamp.to_bytes(6, "little")
        h = keyed.copy()
        h.update(head)
        return bytes(head + h.digest()[:6])


# -- keeping the key out of recordings ---------------------------------------------------------
def redacted_setup_signing(frame) -> bytes:
    """A SETUP_SIGNING frame with its secret key and initial timestamp zeroed (and its
    signature dropped): same sender, sequence number and target, valid CRC."""
    sysid, compid, seq = frame[5], frame[6], frame[4]
    # wire order: initial_timestamp (uint64), target_system, target_component, secret_key[32]
    payload = bytes(frame[10:10 + frame[1]]).ljust(10, b"\0")
    mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    mav.seq = seq
    return bytes(mav.setup_signing_encode(payload[8], payload[9], [0] * KEY_LEN, 0).pack(mav))


def redact_secrets(data) -> bytes:
    """``data`` with every SETUP_SIGNING frame's key removed.  Whole frames are rewritten
    (:func:`redacted_setup_signing`); in bytes that do not split into whole frames, the
    payload of anything that looks like a SETUP_SIGNING header is zeroed."""
    data = bytes(data)
    if frame_msgid(data) != SETUP_SIGNING_ID and SETUP_SIGNING_ID.to_bytes(3, "little") not in data:
        return data                             # the usual case: one frame of another message
    spans = frame_spans(data)
    if spans is not None:
        return b"".join(redacted_setup_signing(data[a:b]) if frame_msgid(data[a:b]) == SETUP_SIGNING_ID
                        else data[a:b] for a, b in spans)
    out = bytearray(data)
    i = out.find(STX_V2)
    while 0 <= i:
        if frame_msgid(out[i:i + 10]) == SETUP_SIGNING_ID:
            end = min(len(out), i + 10 + out[i + 1]) if i + 1 < len(out) else len(out)
            out[i + 10:end] = bytes(max(0, end - i - 10))
        i = out.find(STX_V2, i + 1)
    return bytes(out)


def unsigned(data) -> bytes:
    """``data`` with the signature of every signed MAVLink 2 frame removed (flag cleared,
    CRC recomputed): what a replay sends, since recorded signatures are stale."""
    data = bytes(data)
    spans = frame_spans(data)
    if spans is None:
        return data
    out = []
    for a, b in spans:
        frame = data[a:b]
        if frame[0] == STX_V2 and frame[2] & SIGNED_FLAG:
            head = bytearray(frame[:-SIGNATURE_LEN - 2])
            head[2] &= ~SIGNED_FLAG & 0xFF
            crc = _crc(head, frame_msgid(frame))
            frame = frame if crc is None else bytes(head) + crc.to_bytes(2, "little")
        out.append(frame)
    return b"".join(out)
