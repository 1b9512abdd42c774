"""Boot and reboot as ArduPilot SITL shows them over MAVLink.

MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN (param1 1 or 3, disarmed) is acknowledged ACCEPTED and
then, as ``GCS_MAVLINK::handle_preflight_reboot`` and a SITL re-exec do: the parameters
are flushed to storage, the link goes silent (nothing sent, everything received dropped)
for ``BOOT_DELAY_S`` of simulation time, and the flight controller comes back -- a new
autopilot built from the saved parameters with the stored mission and fence, STAT_BOOTCNT
one higher, default stream rates, no GCS heard yet, ``time_boot_ms`` from zero -- with the
boot texts ("Initialising ArduPilot", the version banner, the frame, "ArduPilot Ready")
and its heartbeat.  The simulated vehicle goes on where it is.  The recorder notes the
reboot as a ``reboot`` event in the same log.  Refused while armed: MAV_RESULT_FAILED,
with no text, as ArduPilot.
"""
from __future__ import annotations

import logging

from autopilot.copter.airframe import FRAME_CLASS
from sitl.mavlink.codec import mavlink as M
from sitl.mavlink.mission import fence_regions

log = logging.getLogger(__name__)
FIRMWARE = "ArduCopter V4.5.7 (skyloop)"    # THISFIRMWARE + git hash, as AP_FWVersion::fw_string
PLANE_FIRMWARE = "ArduPlane V4.5.7 (skyloop)"
BOOT_DELAY_S = 2.0                          # link silent while the flight controller restarts
FRAME_NAMES = {v: k.upper() for k, v in FRAME_CLASS.items()}   # AP_MotorsMatrix::_get_frame_string
TYPE_NAMES = {0: "PLUS", 1: "X", 2: "V", 3: "H", 4: "VTAIL", 5: "ATAIL", 10: "Y6B", 11: "Y6F"}


def banner(link) -> list[str]:
    """GCS_MAVLINK_Copter::send_banner: the firmware string and "Frame: QUAD/X"; a plane
    says its firmware only (ArduPlane adds no frame line)."""
    if link.sim.is_plane:
        return [PLANE_FIRMWARE]
    af = link.sim.airframe
    frame = FRAME_NAMES.get(af.frame_class, "UNKNOWN")
    return [FIRMWARE, f"Frame: {frame}/{TYPE_NAMES.get(af.frame_type, 'UNKNOWN')}"]


class RebootSequence:
    """The reboot of one :class:`sitl.server.SitlServer` (``request`` from the command
    handler, ``step`` at the top of every service tick)."""

    def __init__(self, server) -> None:
        self.server = server
        self.pending = False
        self.until_us: int | None = None
        self._fence_pending = False

    @property
    def booting(self) -> bool:
        return self.pending or self.until_us is not None

    def request(self) -> None:
        """Reboot after this service tick (the ACK goes out first)."""
        self.pending = True

    def count_boot(self) -> None:
        """AP_Stats at boot: one more boot, saved at once."""
        srv = self.server
        table = srv.store.table
        table.set("STAT_BOOTCNT", min(table["STAT_BOOTCNT"] + 1, table.defs["STAT_BOOTCNT"].max))
        srv.store.save()

    def step(self, poll_timeout_s: float = 0.0) -> bool:
        """Run the reboot; True while the flight controller is down (the caller serves nothing)."""
        srv = self.server
        if self.pending:
            self.pending = False
            self._restart()
        if self.until_us is None:
            self._restore_fence()
            return False
        for peer, data in srv.links.poll(poll_timeout_s):     # recorded, then dropped
            srv.receive(peer, data)
        if srv.sim.time_us < self.until_us:
            return True
        self.until_us = None
        self._announce()
        return False

    def _restart(self) -> None:
        srv = self.server
        sim = srv.sim
        if sim.autopilot.armed:                     # armed in the same tick as the request
            log.warning("reboot cancelled: the vehicle armed")
            return
        log.info("reboot at %.2f s", sim.time_s)
        srv.store.save()                            # AP_Param::flush
        self.count_boot()
        sim.reboot_autopilot()
        sim.rc_released()                           # RC overrides do not survive a reboot
        srv.inputs.override_time = -1e9
        srv.inputs.presence.forget()
        srv.streams.schedules.clear()               # SET_MESSAGE_INTERVAL rates are forgotten
        srv.params.pending.clear()
        srv.link.boot_us = sim.time_us              # time_boot_ms starts again
        self._fence_pending = bool(srv.missions.fence)
        self.until_us = sim.time_us + int(BOOT_DELAY_S * 1e6)

    def _restore_fence(self) -> None:
        """The stored fence back in force once the new autopilot has a home (its regions
        are NE metres from home)."""
        srv = self.server
        ap = srv.sim.autopilot
        if self._fence_pending and ap.home is not None:
            self._fence_pending = False
            ap.failsafe.regions = fence_regions(srv.missions.fence, ap.home)

    def _announce(self) -> None:
        srv = self.server
        for text in ["Initialising ArduPilot", *banner(srv.link), "ArduPilot Ready"]:
            srv.text(None, M.MAV_SEVERITY_INFO, text)
        srv.broadcast(srv.heartbeat())
