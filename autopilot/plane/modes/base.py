"""Plane flight-mode interface and the setpoint writers the modes share.

A mode is one class behind :class:`FlightMode` (``refusal``, ``enter``/``exit``,
``update(dt)`` at 50 Hz while armed), chosen by ArduPlane's mode number.  Modes write the
fast loop's setpoints (``ap.psp``, :mod:`autopilot.plane.layout`) through :class:`Setpoints`.
"""
from __future__ import annotations

import math
from enum import IntEnum
from typing import Any, Protocol

import numpy as np

from autopilot.api import AutopilotApi
from autopilot.io import Severity
from autopilot.plane.layout import (NAV_HEADING, NAV_LOITER, NAV_NONE, NAV_WAYPOINT, PP_BRAKE,
                                    PP_FLARE, PP_GROUND, PP_HEADING, PP_HGT_DEM, PP_LAND_FRAC,
                                    PP_LANDING, PP_LEVEL, PP_LOITER_DIR, PP_MANUAL, PP_NAV, PP_NEXT, PP_PITCH,
                                    PP_PITCH_MIN_DEM, PP_PREV, PP_RADIUS, PP_RESET, PP_ROLL,
                                    PP_ROLL_LIM, PP_SINK_DEM, PP_SPD, PP_SPD_DEM, PP_THR_MAX_DEM,
                                    PP_THR_MIN_DEM, PP_THROTTLE, PP_YAW, SPD_NONE, SPD_TECS)


class Mode(IntEnum):
    """ArduPlane flight-mode numbers (ArduPlane/mode.h, HEARTBEAT custom_mode)."""

    MANUAL = 0
    CIRCLE = 1
    STABILIZE = 2
    FBWA = 5
    FBWB = 6
    CRUISE = 7
    AUTO = 10
    RTL = 11
    LOITER = 12
    TAKEOFF = 13
    GUIDED = 15


class PlaneApi(AutopilotApi, Protocol):
    psp: np.ndarray
    pst: np.ndarray
    pg: np.ndarray
    ms: np.ndarray
    airspeed_m_s: float
    airframe: Any

    @property
    def height_m(self) -> float: ...
    def set_flying(self, flying: bool) -> None: ...


class Setpoints:
    """Writers of the plane setpoints; every write names its units (m up from the EKF
    origin, m/s, rad)."""

    def __init__(self, psp: np.ndarray) -> None:
        self.psp = psp

    def clear_phase(self) -> None:
        p = self.psp
        for k in (PP_LEVEL, PP_GROUND, PP_FLARE, PP_MANUAL, PP_ROLL_LIM, PP_PITCH_MIN_DEM,
                  PP_THR_MAX_DEM, PP_THR_MIN_DEM, PP_YAW, PP_BRAKE, PP_LANDING, PP_LAND_FRAC):
            p[k] = 0.0

    def reset(self) -> None:
        self.psp[PP_RESET] = 1.0

    def angles(self, roll: float, pitch: float, throttle: float) -> None:
        p = self.psp
        p[PP_NAV], p[PP_SPD] = NAV_NONE, SPD_NONE
        p[PP_ROLL], p[PP_PITCH], p[PP_THROTTLE] = roll, pitch, throttle

    def leg(self, prev_ne, next_ne) -> None:
        p = self.psp
        p[PP_NAV] = NAV_WAYPOINT
        p[PP_PREV], p[PP_PREV + 1] = prev_ne[0], prev_ne[1]
        p[PP_NEXT], p[PP_NEXT + 1] = next_ne[0], next_ne[1]

    def loiter(self, centre_ne, radius_m: float, direction: int) -> None:
        p = self.psp
        p[PP_NAV] = NAV_LOITER
        p[PP_NEXT], p[PP_NEXT + 1] = centre_ne[0], centre_ne[1]
        p[PP_RADIUS], p[PP_LOITER_DIR] = max(1.0, abs(radius_m)), 1.0 if direction >= 0 else -1.0

    def heading(self, heading_rad: float) -> None:
        self.psp[PP_NAV] = NAV_HEADING
        self.psp[PP_HEADING] = heading_rad

    def tecs(self, height_m: float, airspeed_m_s: float, kind: int = SPD_TECS) -> None:
        p = self.psp
        p[PP_SPD], p[PP_HGT_DEM], p[PP_SPD_DEM] = kind, height_m, airspeed_m_s

    def set(self, slot: int, value: float) -> None:
        self.psp[slot] = value

    def get(self, slot: int) -> float:
        return float(self.psp[slot])

    @property
    def sink_slot(self) -> int:
        return PP_SINK_DEM


class FlightMode:
    number: Mode = Mode.MANUAL
    requires_position = False

    def __init__(self, ap: PlaneApi) -> None:
        self.ap = ap
        self.params = ap.params
        self.sp = Setpoints(ap.psp)
        self.speed_override_m_s: float | None = None

    def change_speed(self, kind: float, speed_m_s: float) -> bool:
        """DO_CHANGE_SPEED: an airspeed (kind 0 or 1) within AIRSPEED_MIN..MAX; anything
        else is refused with a STATUSTEXT and the previous speed kept."""
        lo, hi = self.params["AIRSPEED_MIN"], self.params["AIRSPEED_MAX"]
        if int(kind) not in (0, 1):
            self.ap.text(f"Speed change: only airspeed is supported (type {kind:g})", Severity.WARNING)
            return False
        if not (math.isfinite(speed_m_s) and lo <= speed_m_s <= hi):
            self.ap.text(f"Airspeed {speed_m_s:g} m/s refused: outside AIRSPEED_MIN..MAX "
                         f"({lo:g}-{hi:g})", Severity.WARNING)
            return False
        self.speed_override_m_s = float(speed_m_s)
        return True

    def speed_m_s(self) -> float:
        return self.speed_override_m_s if self.speed_override_m_s is not None else self.cruise_m_s

    def refusal(self) -> str:
        if self.requires_position and not self.ap.position_ok:
            return "requires position"
        return ""

    def arming_refusal(self) -> str:
        return ""

    def enter(self) -> None:
        self.sp.clear_phase()
        self.sp.reset()

    def exit(self) -> None:
        pass

    def update(self, dt: float) -> None:
        raise NotImplementedError

    def update_disarmed(self, dt: float) -> None:
        self.sp.clear_phase()
        self.sp.angles(0.0, 0.0, 0.0)

    # helpers
    @property
    def cruise_m_s(self) -> float:
        return float(self.params["AIRSPEED_CRUISE"])

    def loiter_radius_m(self) -> float:
        return float(self.params["WP_LOITER_RAD"])

    def here_ne(self) -> np.ndarray:
        return self.ap.position_ned[0:2]

    def ground_speed(self) -> float:
        v = self.ap.velocity_ned
        return float(math.hypot(v[0], v[1]))
