"""The small interface of an autopilot that its parts depend on.

Modes, the mission runner, the failsafe monitor and the arming checks are handed the
autopilot that owns them, but they depend on this Protocol -- what they read and call --
not on the class that holds them, so imports run one way: the autopilot class imports
its parts, never the reverse.  A vehicle family's room extends it (e.g.
:class:`autopilot.copter.api.CopterApi`).
"""
from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from autopilot.io import (
    BatteryReading,
    EventKind,
    GpsReading,
    PilotInput,
    Result,
    Severity,
)
from autopilot.location import Location
from autopilot.params import ParameterTable


class AutopilotApi(Protocol):
    """What every part of an autopilot may use of it.  Positions are NED metres from the
    EKF origin, velocities NED m/s, angles rad, times simulation seconds."""

    params: ParameterTable
    st: np.ndarray                      # the fast loop's state (autopilot.layout S_*)
    time_s: float
    armed: bool
    landed: bool
    origin: Location | None
    home: Location | None
    home_ned: np.ndarray
    battery: BatteryReading
    pilot: PilotInput
    gps: GpsReading | None
    last_gcs_heartbeat_s: float | None
    mission: Any                        # autopilot.mission.Mission
    runner: Any                         # autopilot.mission.MissionRunner
    mode_obj: Any                       # the active flight mode object
    failsafe: Any                       # the vehicle's failsafe monitor
    camera: Any                         # autopilot.devices.Camera
    mount: Any                          # autopilot.devices.Mount
    servos: Any                         # autopilot.devices.ServoOutputs (outputs, relays, gripper, parachute)

    @property
    def mode(self) -> Any: ...          # the vehicle family's mode enum
    @property
    def position_ned(self) -> np.ndarray: ...
    @property
    def velocity_ned(self) -> np.ndarray: ...
    @property
    def euler(self) -> tuple[float, float, float]: ...
    @property
    def attitude_ok(self) -> bool: ...
    @property
    def position_ok(self) -> bool: ...
    @property
    def ekf_flags(self) -> int: ...                 # MAVLink EKF_STATUS_FLAGS
    @property
    def ekf_variances(self) -> tuple[float, float, float, float, float]: ...
    @property
    def ahrs_initialised(self) -> bool: ...
    @property
    def ahrs_healthy(self) -> bool: ...
    @property
    def altitude_above_home_m(self) -> float: ...
    @property
    def location(self) -> Location | None: ...

    def param_m(self, name: str) -> float: ...
    def emit(self, kind: EventKind, text: str = "", severity: Severity = Severity.INFO,
             data: dict | None = None) -> None: ...
    def text(self, text: str, severity: Severity = Severity.INFO) -> None: ...
    def set_mode(self, mode: Any, reason: str = "") -> Result: ...
    def disarm(self, reason: str = "", force: bool = False) -> Result: ...
    def set_home(self, loc: Location) -> Result: ...
    def set_home_here(self) -> None: ...
    def ned_of(self, loc: Location, relative_alt: bool) -> np.ndarray: ...
