"""The vehicle while it boots: building the simulation and loading (on a first run,
compiling) its kernels takes from one to some twenty seconds, and a ground station that
connects meanwhile must see a vehicle that talks, not silence.

:class:`BootBeacon` runs in a thread from the moment the sockets are open until the loop
takes over: a HEARTBEAT with ``MAV_STATE_BOOT`` once a second on every link, the
parameter protocol served from the parameter table (it exists before the simulation),
and every command (COMMAND_LONG, COMMAND_INT, SET_MODE) answered at once with
COMMAND_ACK ``MAV_RESULT_TEMPORARILY_REJECTED`` and a STATUSTEXT in ArduPilot's words
("PreArm: System not initialised" for arming) -- so a client retries instead of
timing out.  A PARAM_SET is refused (the unchanged value goes back, as for any refused
value) because the simulation that applies parameters is being built.
"""
from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass, field

from sitl.mavlink.codec import Encoder, mavlink as M
from sitl.mavlink.links import LinkSet, Peer
from sitl.mavlink.params import ParamService, ParamStore, _name
from sitl.mavlink.reboot import FIRMWARE

log = logging.getLogger(__name__)
HEARTBEAT_PERIOD_S = 1.0
POLL_S = 0.05                             # longest wait for a packet between chores
BOOT_TEXT = "System not initialised"      # ArduPilot's pre-arm words before the scheduler runs
COMMAND_MESSAGES = ("COMMAND_LONG", "COMMAND_INT", "SET_MODE")


@dataclass
class BootIdentity:
    """What the protocol services need of the vehicle while it has no simulation yet."""

    sysid: int
    compid: int = 1
    encoder: Encoder = field(init=False)

    def __post_init__(self) -> None:
        self.encoder = Encoder(self.sysid, self.compid)

    def for_us(self, msg) -> bool:
        ts = getattr(msg, "target_system", 0)
        tc = getattr(msg, "target_component", 0)
        return ts in (0, self.sysid) and tc in (0, self.compid, M.MAV_COMP_ID_ALL)


class BootBeacon:
    """The booting vehicle on ``links`` (see the module docstring).  ``store``: the
    parameters to serve (None: parameter requests are not answered); ``mav_type`` a
    MAV_TYPE number.  :meth:`stop` ends the thread; :attr:`params` then holds parameter
    lists still being streamed, for the loop's own service to finish."""

    def __init__(self, links: LinkSet, sysid: int, mav_type: int, store: ParamStore | None = None) -> None:
        self.links = links
        self.identity = BootIdentity(sysid)
        self.encoder = self.identity.encoder
        self.mav_type = mav_type
        self.params = (ParamService(self.identity, store, self._text, self.links.broadcast,
                                    banner_texts=lambda: [FIRMWARE]) if store else None)
        self.answered = 0                  # commands answered with TEMPORARILY_REJECTED
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._serve, name="skyloop-boot", daemon=True)

    def start(self) -> "BootBeacon":
        if not self._thread.is_alive() and not self._done.is_set():
            self._thread.start()
        return self

    def stop(self) -> None:
        self._done.set()
        if self._thread.is_alive():
            self._thread.join()

    # -- the thread ----------------------------------------------------------------------
    def _serve(self) -> None:
        next_beat = 0.0
        while not self._done.is_set():
            now = time.monotonic()
            if now >= next_beat:
                self._heartbeat()
                next_beat = now + HEARTBEAT_PERIOD_S
            try:
                for peer, data in self.links.poll(min(POLL_S, max(0.0, next_beat - now))):
                    for msg in peer.parser.feed(data):
                        self._handle(peer, msg)
                if self.params is not None:
                    self.params.service()
            except Exception:                # noqa: BLE001 -- a bad packet must not end the boot
                log.warning("boot: MAVLink input dropped", exc_info=True)

    def _heartbeat(self) -> None:
        self.links.broadcast(self.encoder.heartbeat(
            self.mav_type, M.MAV_AUTOPILOT_ARDUPILOTMEGA, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            0, M.MAV_STATE_BOOT, 3))

    def _text(self, peer: Peer | None, severity: int, text: str) -> None:
        for data in self.encoder.statustexts(severity, text):
            if peer is None:
                self.links.broadcast(data)
            else:
                peer.send(data)

    def _handle(self, peer: Peer, msg) -> None:
        peer.sysid, peer.compid = msg.get_srcSystem(), msg.get_srcComponent()
        if (peer.sysid, peer.compid) == (self.identity.sysid, self.identity.compid):
            return                           # our own packets echoed back
        kind = msg.get_type()
        if kind in COMMAND_MESSAGES:
            self._reject(peer, msg)
        elif kind == "PARAM_SET" and self.params is not None:
            if self.identity.for_us(msg):
                name = _name(msg.param_id)
                self._text(peer, M.MAV_SEVERITY_WARNING, f"Param set failed: {BOOT_TEXT}")
                if name in self.params.store.index:
                    peer.send(self.params.value_msg(name))
        elif self.params is not None:
            self.params.handle(peer, msg)

    def _reject(self, peer: Peer, msg) -> None:
        if msg.get_type() == "SET_MODE":
            if msg.target_system not in (0, self.identity.sysid):
                return
            command = M.MAVLINK_MSG_ID_SET_MODE     # ArduPilot acks SET_MODE with its message id
        else:
            if not self.identity.for_us(msg):
                return
            command = msg.command
        arming = command == M.MAV_CMD_COMPONENT_ARM_DISARM and msg.param1 == 1
        self.answered += 1
        self._text(peer, M.MAV_SEVERITY_CRITICAL if arming else M.MAV_SEVERITY_WARNING,
                   f"PreArm: {BOOT_TEXT}" if arming else BOOT_TEXT)
        peer.send(self.encoder.command_ack(command, M.MAV_RESULT_TEMPORARILY_REJECTED, 0, 0,
                                           peer.sysid, peer.compid))
