"""Where a signing key comes from and where it is kept.

* ``--signing-passphrase TEXT``: the key is SHA-256 of the passphrase, exactly as
  MAVProxy's ``signing setup/key TEXT`` derives it (so both ends agree).
* ``--signing-key FILE``: a file holding the 32-byte key, either as 64 hexadecimal digits
  (surrounding whitespace and a trailing newline are fine) or as exactly 32 raw bytes.
* The key in use is kept across restarts in ``skyloop-I<N>.signing`` beside the
  parameter file (ArduPilot keeps it in its own storage area, not as a parameter:
  parameters are recorded in logs), created with mode 0600, together with the last
  signing timestamp so the timestamp keeps moving forward across restarts.

An unreadable key file stops the start-up (a vehicle must not come up unsigned because
its key file was damaged); ``--wipe`` deletes it with the parameter file.
"""
from __future__ import annotations

import hashlib
import logging
import os
import stat
import string
from pathlib import Path

from skyloop.errors import SkyloopError

log = logging.getLogger(__name__)
KEY_LEN = 32
FILE_MODE = 0o600
HEADER = "# skyloop MAVLink 2 signing key: keep this file private (mode 0600)"


class SigningKeyError(SkyloopError, ValueError):
    """A signing key (file, passphrase or stored key) is not usable."""


def is_disabling(key: bytes) -> bool:
    """An all-zero key: what SETUP_SIGNING sends to switch signing off."""
    return not any(key)


def passphrase_key(passphrase: str) -> bytes:
    """SHA-256 of the passphrase, as MAVProxy's signing module (and QGroundControl) do."""
    if not passphrase:
        raise SigningKeyError("--signing-passphrase: expected a non-empty passphrase")
    return hashlib.sha256(passphrase.encode("utf-8")).digest()


def _warn_if_shared(path: Path) -> None:
    try:
        mode = path.stat().st_mode
    except OSError:
        return
    if mode & (stat.S_IRWXG | stat.S_IRWXO):
        log.warning("%s can be read by other users (mode %o); chmod 600 it", path, stat.S_IMODE(mode))


def read_key_file(path: Path) -> bytes:
    """The key in a ``--signing-key`` file: 64 hex digits, or exactly 32 raw bytes."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise SigningKeyError(f"--signing-key {path}: cannot read: {exc.strerror or exc}") from None
    if len(raw) == KEY_LEN:
        key = raw
    else:
        text = raw.decode("ascii", "replace").strip()
        if len(text) != 2 * KEY_LEN or any(c not in string.hexdigits for c in text):
            raise SigningKeyError(f"--signing-key {path}: expected {2 * KEY_LEN} hexadecimal digits or "
                                  f"{KEY_LEN} raw bytes, got {len(raw)} bytes that are neither")
        key = bytes.fromhex(text)
    if is_disabling(key):
        raise SigningKeyError(f"--signing-key {path}: an all-zero key means 'no signing'; "
                              f"use a random key (e.g. openssl rand -hex 32)")
    _warn_if_shared(path)
    return key


class KeyFile:
    """The vehicle's stored key and last signing timestamp (one small text file)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)

    def load(self) -> tuple[bytes, int] | None:
        """(key, timestamp), or None when there is no file.  SigningKeyError when the
        file is there but unusable."""
        try:
            text = self.path.read_text(encoding="ascii")
        except FileNotFoundError:
            return None
        except (OSError, UnicodeDecodeError) as exc:
            raise self._error(f"cannot read: {getattr(exc, 'strerror', None) or exc}") from None
        fields = {}
        for line in text.splitlines():
            line = line.strip()
            if line and not line.startswith("#"):
                name, _, value = line.partition(" ")
                fields[name] = value.strip()
        try:
            key = bytes.fromhex(fields["key"])
            timestamp = int(fields.get("timestamp", "0"))
        except (KeyError, ValueError):
            raise self._error("expected lines 'key <64 hex digits>' and 'timestamp <integer>'") from None
        if len(key) != KEY_LEN or is_disabling(key) or timestamp < 0:
            raise self._error(f"expected a non-zero {KEY_LEN}-byte key and a timestamp >= 0")
        _warn_if_shared(self.path)
        return key, timestamp

    def _error(self, what: str) -> SigningKeyError:
        return SigningKeyError(f"{self.path}: signing key file unusable ({what}); fix it, or delete it "
                               f"(or run with --wipe) to start without signing")

    def save(self, key: bytes, timestamp: int) -> bool:
        """Write atomically with mode 0600; False (and a warning) when it cannot be written."""
        tmp = self.path.with_name(self.path.name + ".tmp")
        body = f"{HEADER}\nkey {bytes(key).hex()}\ntimestamp {int(timestamp)}\n".encode("ascii")
        flags = os.O_WRONLY | os.O_CREAT | os.O_TRUNC | getattr(os, "O_NOFOLLOW", 0)
        try:
            fd = os.open(tmp, flags, FILE_MODE)
            try:
                os.fchmod(fd, FILE_MODE)         # an older temporary file may have had another mode
                os.write(fd, body)
                os.fsync(fd)
            finally:
                os.close(fd)
            os.replace(tmp, self.path)
        except OSError as exc:
            log.warning("cannot save the signing key to %s: %s", self.path, exc.strerror or exc)
            return False
        return True

    def delete(self) -> None:
        for path in (self.path, self.path.with_name(self.path.name + ".tmp")):
            try:
                path.unlink(missing_ok=True)
            except OSError as exc:
                log.warning("cannot delete %s: %s", path, exc.strerror or exc)
