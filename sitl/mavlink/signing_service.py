"""MAVLink 2 signing in the server: SETUP_SIGNING, the gate in front of every service
once a key is set, the signer on every link, and what the operator is told.

As ArduPilot (``GCS_Signing.cpp``): SETUP_SIGNING addressed to the vehicle installs its
32-byte key and initial timestamp on every link at once (refused while armed); an
all-zero key switches signing off.  Once a key is set every outgoing frame is signed
(link id = the link's index, as ArduPilot uses the channel number) and every incoming
one must carry a valid, fresh signature -- a new key must itself come signed with the
current one.  Let through unsigned, as ArduPilot's ``accept_unsigned_callback``:
RADIO_STATUS, RADIO and RADIO_RC_CHANNELS (radios inject them and cannot sign).

ArduPilot also takes everything on its channel 0 unsigned -- the USB port of a flight
controller, physically local; in its SITL that is TCP 5760.  Here TCP 5760 is a network
socket (``--bind 0.0.0.0`` opens it to the network), so that exception is off by default;
``trust_local_tcp`` (``skyloop run --signing-trust-local-tcp``) turns it on for TCP clients
connecting from this machine only, and says so in the log and a STATUSTEXT.

Refused packets are counted by reason and reported at most once per ``REPORT_PERIOD_S``
of wall time -- a STATUSTEXT (NOTICE) to every ground station, a log warning and a
recorder event -- with the count since the last report.  ArduPilot says nothing; a keyless
ground station left open sends ~1 heartbeat a second, so one short line per 10 s tells
the operator without crowding a GCS's message list.
"""
from __future__ import annotations

import logging
import math
import time
from collections import Counter

from sitl.mavlink.codec import mavlink as M
from sitl.mavlink.links import LinkSet, TcpServerLink, is_loopback
from sitl.mavlink.signing import (KEY_LEN, MAX_TIMESTAMP, UNSIGNED_ALLOWED, Signing, Verdict,
                                  frame_msgid)
from sitl.mavlink.signing_key import KeyFile, SigningKeyError, is_disabling

log = logging.getLogger(__name__)
REPORT_PERIOD_S = 10.0          # wall time between reports of refused packets
SAVE_PERIOD_S = 30.0            # ArduPilot's save_signing_timestamp period


class SigningService:
    """Signing state, persistence and protocol of one vehicle.  Built before the sockets
    open (a bad key file stops the start), then :meth:`wire` to the links and
    :meth:`attach` to the vehicle."""

    def __init__(self, keyfile: KeyFile | None, key: bytes | None = None,
                 trust_local_tcp: bool = False, clock=time.time) -> None:
        self.signing = Signing(clock)
        self.keyfile = keyfile
        self.trust_local_tcp = trust_local_tcp
        self.source = ""                            # where the key in use came from
        self.rejected: Counter[str] = Counter()     # by Verdict value, since start
        self.allowed_unsigned = 0
        self.links: LinkSet | None = None
        self.vehicle = None
        self.text = None
        self.on_event = None
        self._pending: Counter[str] = Counter()     # refused since the last report
        self._last_peer = ""
        self._last_report = -math.inf
        self._last_save: float | None = None
        stored = keyfile.load() if keyfile is not None else None
        if key is not None:
            key = bytes(key)
            if len(key) != KEY_LEN or is_disabling(key):
                raise SigningKeyError(f"signing key: expected {KEY_LEN} bytes, not all zero")
            self.signing.install(key, stored[1] if stored else 0)
            self.source = "the command line"
            self._save()
        elif stored is not None:
            self.signing.install(*stored)
            self.source = str(keyfile.path)
        if self.active and trust_local_tcp:
            log.warning("MAVLink signing: unsigned packets accepted from TCP clients on this machine "
                        "(--signing-trust-local-tcp)")

    @property
    def active(self) -> bool:
        return self.signing.active

    def wire(self, links: LinkSet) -> None:
        """Give every link its signing link id (its index) and, while signing is on, the signer."""
        self.links = links
        for i, link in enumerate(links.links):
            link.link_id = i & 0xFF
        self._set_signers()

    def attach(self, vehicle, text, on_event=None) -> None:
        """``vehicle``: the VehicleLink (identity, armed state, wall clock); ``text(peer,
        severity, message)`` sends STATUSTEXT; ``on_event(text, data)`` records."""
        self.vehicle, self.text, self.on_event = vehicle, text, on_event

    def _set_signers(self) -> None:
        signer = self.signing.sign if self.active else None
        for link in self.links.links if self.links is not None else ():
            link.signer = signer

    # -- inbound gate ------------------------------------------------------------------
    def admit(self, peer, msg) -> bool:
        """Whether a parsed message may reach the services (call only while active)."""
        frame = msg.get_msgbuf()
        try:
            verdict = self.signing.check(frame)
        except Exception:                   # noqa: BLE001 -- outside the handler guard: fail closed
            log.warning("MAVLink signing: frame check failed (packet refused)", exc_info=True)
            verdict = Verdict.MALFORMED
        if verdict is Verdict.SIGNED:
            return True
        if frame_msgid(frame) in UNSIGNED_ALLOWED or self._trusted(peer):
            self.allowed_unsigned += 1
            return True
        self.rejected[verdict.value] += 1
        self._pending[verdict.value] += 1
        self._last_peer = peer.name
        return False

    def _trusted(self, peer) -> bool:
        return (self.trust_local_tcp and isinstance(peer.link, TcpServerLink)
                and peer.host is not None and is_loopback(peer.host))

    # -- SETUP_SIGNING -----------------------------------------------------------------
    def handle(self, peer, msg) -> bool:
        if msg.get_type() != "SETUP_SIGNING":
            return False
        if not self.vehicle.for_us(msg):
            return True
        if self.vehicle.ap.armed:           # ArduPilot: "not useful / possibly not a good idea"
            self.text(peer, M.MAV_SEVERITY_WARNING, "ERROR: Won't setup signing when armed")
            return True
        try:
            key, stamp = bytes(msg.secret_key), int(msg.initial_timestamp)
        except (TypeError, ValueError):
            key, stamp = b"", -1
        if len(key) != KEY_LEN or not 0 <= stamp <= MAX_TIMESTAMP:
            self.text(peer, M.MAV_SEVERITY_WARNING, "Signing: malformed SETUP_SIGNING ignored")
            return True
        if is_disabling(key):
            self._disable(peer)
        else:
            self._enable(peer, key, stamp)
        return True

    def _enable(self, peer, key: bytes, stamp: int) -> None:
        self.signing.install(key, stamp)
        self.source = f"SETUP_SIGNING from {peer.name}"
        self._set_signers()
        saved = self._save()
        log.info("MAVLink signing on: key set by SETUP_SIGNING from %s", peer.name)
        self.text(None, M.MAV_SEVERITY_INFO, "Signing on: unsigned packets are refused")
        if self.trust_local_tcp:
            self.text(None, M.MAV_SEVERITY_NOTICE, "Signing: local TCP clients may send unsigned")
        if not saved and self.keyfile is not None:
            self.text(peer, M.MAV_SEVERITY_WARNING, "Signing: key not saved, lost at restart")
        self._event("signing on", {"by": peer.name, "saved": saved})

    def _disable(self, peer) -> None:
        if self.active:                     # said while still signed: a keyed GCS hears it
            self.text(None, M.MAV_SEVERITY_INFO, "Signing off: unsigned packets accepted")
            self._event("signing off", {"by": peer.name})
        self.signing.disable()
        self.source = ""
        self._set_signers()
        if self.keyfile is not None:
            self.keyfile.delete()
        log.info("MAVLink signing off: all-zero key from %s", peer.name)

    # -- timers ------------------------------------------------------------------------
    def service(self) -> None:
        """Report refused packets (rate-limited) and save the timestamp now and then."""
        if not self._pending and not self.active:
            return
        now = self.vehicle.wall()
        if self._pending and now - self._last_report >= REPORT_PERIOD_S:
            self._report(now)
        if self.active and self.keyfile is not None:
            if self._last_save is None:
                self._last_save = now
            elif now - self._last_save >= SAVE_PERIOD_S:
                self._save()
                self._last_save = now

    def _report(self, now: float) -> None:
        n = sum(self._pending.values())
        reasons = ", ".join(f"{k} {v}" for k, v in sorted(self._pending.items()))
        self.text(None, M.MAV_SEVERITY_NOTICE,
                  f"Signing: refused {n} packet{'s' if n != 1 else ''}: no valid signature")
        log.warning("MAVLink signing: refused %d packet(s) since the last report (%s); last from %s",
                    n, reasons, self._last_peer)
        self._event(f"refused {n} packets without a valid signature",
                    {"refused": n, "reasons": dict(self._pending), "last_peer": self._last_peer})
        self._pending.clear()
        self._last_report = now

    def _event(self, text: str, data: dict) -> None:
        if self.on_event is not None:
            self.on_event(f"MAVLink signing: {text}", data)

    def _save(self) -> bool:
        stored = self.signing.for_storage()
        if self.keyfile is None or stored is None:
            return False
        return self.keyfile.save(*stored)

    def close(self) -> None:
        """Keep the timestamp reached (the next start begins after it)."""
        if self.active:
            self._save()

    def summary(self) -> dict[str, str]:
        """What a recording's metadata says about signing (never the key)."""
        return {"signing": "on" if self.active else "off",
                "signing_rejected": str(sum(self.rejected.values())),
                "signing_allowed_unsigned": str(self.allowed_unsigned)}
