"""GCS presence for the GCS failsafe, on the two clocks a speed-up creates.

ArduCopter declares the GCS lost when no HEARTBEAT from SYSID_MYGCS arrived for
FS_GCS_TIMEOUT of *its* time (``Copter::failsafe_gcs_check``).  In a simulation running X
times real time two kinds of ground station talk to the vehicle:

* one paced on simulation time (an autotest-style script that sends a heartbeat per
  simulated second, or any client at speed-up 1): its heartbeats arrive at least once per
  FS_GCS_TIMEOUT of simulation time, and its silence is counted in simulation time --
  lost FS_GCS_TIMEOUT of simulation time after its last heartbeat, as ArduPilot SITL does;
* one paced on the wall clock (QGroundControl, MAVProxy, MAVSDK: 1 Hz of wall time), whose
  heartbeats at ``--speedup 10`` come 10 simulated seconds apart and at ``max`` hundreds:
  counted in simulation time it would be "lost" between any two of its heartbeats.  Its
  silence is counted on the wall clock instead: lost FS_GCS_TIMEOUT of wall time after its
  last heartbeat (the smaller of the two silences, so it is never later than in sim time).

Which kind a peer is follows from its own cadence: paced on simulation time when each of
its last ``RECENT_INTERVALS`` heartbeat intervals was at most FS_GCS_TIMEOUT of simulation
time; a peer with no interval yet counts as wall-paced.  Heartbeats that queued up while
the loop stalled (a busy machine) and are read in one poll are one interval of ~0: it
says nothing of the pace and is not counted -- counted, the first two heartbeats of a
wall-clock GCS read together made it look sim-paced, and at ``max`` its next second of
wall time was a failsafe.  The
silence goes to the autopilot as the simulation time its GCS was last heard
(:meth:`Autopilot.gcs_heartbeat`), so the failsafe itself stays ArduPilot's rule on one
clock and nothing is counted twice.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

RECENT_INTERVALS = 4
SAME_POLL_S = 0.05                # shorter intervals: read in the same (or the next) poll


@dataclass
class _Heard:
    sim_s: float                      # autopilot time of the peer's last heartbeat, s
    wall_s: float                     # wall clock (link.wall) then, s
    intervals_s: deque = field(default_factory=lambda: deque(maxlen=RECENT_INTERVALS))


class GcsPresence:
    """Heartbeats from SYSID_MYGCS per peer -> the autopilot's last-heard GCS time."""

    def __init__(self, link) -> None:
        self.link = link                  # sitl.mavlink.state.VehicleLink (ap, wall())
        self.peers: dict[object, _Heard] = {}

    def heartbeat(self, peer) -> None:
        """A heartbeat from the GCS system id arrived from ``peer``."""
        ap = self.link.ap
        now_sim, now_wall = ap.time_s, self.link.wall()
        heard = self.peers.get(peer)
        if heard is None:
            self.peers[peer] = _Heard(now_sim, now_wall)
        else:
            interval = now_sim - heard.sim_s
            if interval >= SAME_POLL_S:       # heartbeats queued over a stall, read at once, say nothing of the pace
                heard.intervals_s.append(interval)
            heard.sim_s, heard.wall_s = now_sim, now_wall
        ap.gcs_heartbeat()

    def sim_paced(self, heard: _Heard, timeout_s: float) -> bool:
        return bool(heard.intervals_s) and max(heard.intervals_s) <= timeout_s

    def silence_s(self, lookahead_s: float = 0.0) -> float | None:
        """How long the GCS has been silent on the clock each peer is paced on (s; the
        least over peers), None if no GCS heartbeat was ever heard.  A wall-clock silence
        is told ``lookahead_s`` short: the autopilot counts it on in simulation time until
        the next update, so it is never declared lost early."""
        ap = self.link.ap
        # ArduPlane has no FS_GCS_TIMEOUT: its GCS failsafe is the long one (FS_LONG_TIMEOUT)
        timeout = ap.params["FS_GCS_TIMEOUT" if "FS_GCS_TIMEOUT" in ap.params else "FS_LONG_TIMEOUT"]
        now_sim, now_wall = ap.time_s, self.link.wall()
        best = None
        for heard in self.peers.values():
            silent = now_sim - heard.sim_s
            if not self.sim_paced(heard, timeout):
                silent = min(silent, now_wall - heard.wall_s - lookahead_s)
            best = silent if best is None else min(best, silent)
        return best

    def update(self, lookahead_s: float = 0.0) -> None:
        """Tell the autopilot when, in its time, the GCS was last heard; called every
        ``lookahead_s`` of simulation time at most (the service period)."""
        silent = self.silence_s(lookahead_s)
        if silent is not None:
            ap = self.link.ap
            ap.gcs_heartbeat(ap.time_s - max(0.0, silent))

    def forget(self) -> None:
        """A reboot: the new autopilot has heard no GCS yet."""
        self.peers.clear()
