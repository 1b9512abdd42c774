"""MAVLink FTP (FILE_TRANSFER_PROTOCOL): answered, but no file system is offered.

The vehicle does not advertise ``MAV_PROTOCOL_CAPABILITY_FTP``, yet MAVProxy (its
``param_ftp`` setting, on by default) and other clients try FTP first, e.g. to fetch
``@PARAM/param.pck``.  An autopilot that ignores the request makes them retry for
seconds before falling back to the parameter protocol; one that answers with a NAK lets
them fall back at once.  So every request gets the reply a server with an empty,
read-only file system gives: session resets are acknowledged, opening, listing or
checksumming a path is ``FileNotFound``, writing is ``FileProtected``, reads on a session
that does not exist are ``InvalidSession``, anything else ``UnknownCommand``.

Payload layout (MAVLink FTP spec): seq u16, session u8, opcode u8, size u8, req_opcode
u8, burst_complete u8, padding u8, offset u32, data[239]; the reply's seq is the
request's plus one.
"""
from __future__ import annotations

import struct

HEADER = struct.Struct("<HBBBBBBI")
PAYLOAD_LEN = 251

# opcodes
OP_NONE, OP_TERMINATE, OP_RESET, OP_LIST, OP_OPEN_RO, OP_READ, OP_CREATE, OP_WRITE = range(8)
OP_REMOVE_FILE, OP_CREATE_DIR, OP_REMOVE_DIR, OP_OPEN_WO, OP_TRUNCATE, OP_RENAME = range(8, 14)
OP_CRC32, OP_BURST_READ = 14, 15
OP_LIST_WITH_TIME = 16
OP_ACK, OP_NAK = 128, 129

# NAK error codes
ERR_FAIL, ERR_INVALID_SESSION, ERR_UNKNOWN_COMMAND = 1, 4, 7
ERR_FILE_PROTECTED, ERR_FILE_NOT_FOUND = 9, 10

NOT_FOUND = {OP_LIST, OP_LIST_WITH_TIME, OP_OPEN_RO, OP_CRC32, OP_REMOVE_FILE, OP_REMOVE_DIR,
             OP_RENAME, OP_TRUNCATE}
PROTECTED = {OP_CREATE, OP_OPEN_WO, OP_CREATE_DIR}
NO_SESSION = {OP_READ, OP_BURST_READ, OP_WRITE}


def reply_for(opcode: int) -> tuple[int, int | None]:
    """(reply opcode, NAK error or None) for a request opcode."""
    if opcode in (OP_TERMINATE, OP_RESET):
        return OP_ACK, None
    if opcode in NOT_FOUND:
        return OP_NAK, ERR_FILE_NOT_FOUND
    if opcode in PROTECTED:
        return OP_NAK, ERR_FILE_PROTECTED
    if opcode in NO_SESSION:
        return OP_NAK, ERR_INVALID_SESSION
    return OP_NAK, ERR_UNKNOWN_COMMAND


def reply_payload(request: bytes) -> bytes | None:
    """The reply payload (251 bytes) to a request payload, or None if it is not a request
    (too short, or itself an ACK/NAK)."""
    if len(request) < HEADER.size:
        return None
    seq, session, opcode, _size, _req, _burst, _pad, offset = HEADER.unpack_from(request)
    if opcode in (OP_ACK, OP_NAK):
        return None
    reply, error = reply_for(opcode)
    data = b"" if error is None else bytes([error])
    head = HEADER.pack((seq + 1) & 0xFFFF, session, reply, len(data), opcode, 0, 0, offset)
    return (head + data).ljust(PAYLOAD_LEN, b"\x00")


class FtpService:
    """Answers FILE_TRANSFER_PROTOCOL requests addressed to this vehicle (see module doc)."""

    def __init__(self, link) -> None:
        self.link = link

    def handle(self, peer, msg) -> bool:
        if msg.get_type() != "FILE_TRANSFER_PROTOCOL":
            return False
        if not self.link.for_us(msg) or msg.target_network != 0:
            return True
        payload = reply_payload(bytes(msg.payload))
        if payload is not None:
            peer.send(self.link.encoder.file_transfer_protocol(0, peer.sysid, peer.compid,
                                                               list(payload)))
        return True


__all__ = ["FtpService", "reply_for", "reply_payload"]
