"""What the MAVLink services read and act on: the simulation, its autopilot, the clock.

``VehicleLink`` bundles the simulation with the identity (sysid/compid), the encoder and
the time helpers every service needs, so services stay small and testable: a test
builds one around a ``Simulation`` and calls the services with decoded messages.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from autopilot import Mode
from autopilot.plane.modes import Mode as PlaneMode
from sitl.mavlink.codec import Encoder, mavlink
from sitl.simulation import Simulation

MAV_TYPE_BY_NAME = {"quadrotor": mavlink.MAV_TYPE_QUADROTOR, "hexarotor": mavlink.MAV_TYPE_HEXAROTOR,
                    "octorotor": mavlink.MAV_TYPE_OCTOROTOR, "fixed_wing": mavlink.MAV_TYPE_FIXED_WING}
COMPONENT_ID = 1


@dataclass
class VehicleLink:
    """One vehicle as the MAVLink side sees it."""

    sim: Simulation
    sysid: int = 1
    compid: int = COMPONENT_ID
    speedup: float = 1.0                  # informational (0: as fast as possible)
    wall_start: float = field(default_factory=time.monotonic)
    boot_us: int = 0                      # simulation time of the last (re)boot

    def __post_init__(self) -> None:
        self.encoder = Encoder(self.sysid, self.compid)

    # -- time -------------------------------------------------------------------
    @property
    def time_us(self) -> int:
        return self.sim.time_us

    @property
    def time_boot_ms(self) -> int:
        """Milliseconds since the flight controller (re)booted, as ArduPilot's millis()."""
        return (self.sim.time_us - self.boot_us) // 1000

    @staticmethod
    def wall() -> float:
        return time.monotonic()

    # -- identity -------------------------------------------------------------------
    @property
    def ap(self):
        return self.sim.autopilot

    @property
    def mav_type(self) -> int:
        t = self.sim.airframe.mav_type
        return t if isinstance(t, int) else MAV_TYPE_BY_NAME.get(t, mavlink.MAV_TYPE_GENERIC)

    @property
    def modes(self):
        """The flight-mode numbers the vehicle speaks: ArduPlane's for an aircraft,
        ArduCopter's otherwise (an IntEnum class)."""
        return PlaneMode if self.sim.is_plane else Mode

    def for_us(self, msg) -> bool:
        """Whether a message with target fields is addressed to this vehicle."""
        ts = getattr(msg, "target_system", 0)
        tc = getattr(msg, "target_component", 0)
        return ts in (0, self.sysid) and tc in (0, self.compid, mavlink.MAV_COMP_ID_ALL)

    # -- mode numbers ---------------------------------------------------------------
    def mode_name(self, number: int) -> str:
        try:
            return self.modes(number).name
        except ValueError:
            return f"MODE{number}"


def deg_e7(value_deg: float) -> int:
    return int(round(value_deg * 1e7))


def clamp_int(value: float, lo: int, hi: int) -> int:
    if not math.isfinite(value):
        return lo
    return int(max(lo, min(hi, round(value))))
