"""Plain data exchanged between the autopilot and its host (the simulator loop).

No MAVLink, no physics types: sensor readings in, pilot input in, events out.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum, IntEnum


@dataclass(frozen=True)
class GpsReading:
    """A GPS fix as delivered (``time_s`` is when it was measured)."""

    time_s: float
    fix_type: int                      # 0-1 no fix, 2 2D, 3 3D (MAVLink GPS_FIX_TYPE)
    lat_deg: float
    lon_deg: float
    alt_m: float
    vel_ned_m_s: tuple[float, float, float]
    satellites: int = 0
    h_acc_m: float = 99.0
    lag_s: float = 0.0
    v_acc_m: float = 99.0
    speed_acc_m_s: float = 99.0
    hdop: float = 99.99


@dataclass(frozen=True)
class BatteryReading:
    voltage_v: float
    current_a: float
    consumed_mah: float


@dataclass
class PilotInput:
    """Normalised sticks: roll/pitch/yaw in [-1, 1], throttle in [0, 1] (0.5 = centre).

    ``time_s`` is when the receiver last delivered a frame (no new frames: the RC failsafe
    follows RC_FS_TIMEOUT later); ``present`` is False when the receiver reports no signal.
    ``raw_throttle_us`` is the throttle channel's pulse when it lies below the stick range
    (ArduPilot SIM_RC_FAIL=2's 950 us, an RC override under 1000 us): the RC failsafe
    compares the pulse with FS_THR_VALUE."""

    roll: float = 0.0
    pitch: float = 0.0
    throttle: float = 0.0
    yaw: float = 0.0
    time_s: float = 0.0
    present: bool = True
    raw_throttle_us: float | None = None

    @property
    def throttle_pwm_us(self) -> float:
        """The throttle channel's pulse, us (1000 + 1000 throttle unless given raw)."""
        return self.raw_throttle_us if self.raw_throttle_us is not None else 1000.0 + 1000.0 * self.throttle


class Severity(IntEnum):
    """Text severities (the MAV_SEVERITY scale)."""

    EMERGENCY = 0
    ALERT = 1
    CRITICAL = 2
    ERROR = 3
    WARNING = 4
    NOTICE = 5
    INFO = 6
    DEBUG = 7


class EventKind(Enum):
    ARMED = "armed"
    DISARMED = "disarmed"
    MODE = "mode"
    TAKEOFF = "takeoff"
    LANDED = "landed"
    ITEM_REACHED = "item_reached"
    MISSION_CURRENT = "mission_current"
    MISSION_DONE = "mission_done"
    FAILSAFE = "failsafe"
    HOME = "home"
    TEXT = "text"
    PARAM = "param"
    CAMERA = "camera"              # a photo: data = image index and the estimate at the shutter
    REBOOT = "reboot"


@dataclass(frozen=True)
class Event:
    time_s: float
    kind: EventKind
    text: str = ""
    severity: Severity = Severity.INFO
    data: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Result:
    """Outcome of a command: accepted, or refused with a reason (``temporary`` when a
    retry later may succeed, e.g. 'waiting for GPS')."""

    ok: bool
    reason: str = ""
    temporary: bool = False

    @staticmethod
    def accept() -> "Result":
        return Result(True)

    @staticmethod
    def deny(reason: str, temporary: bool = False) -> "Result":
        return Result(False, reason, temporary)
