"""What every autopilot room shares at its host edge: events, sensor input, the estimate's
views and home -- the copter's :class:`autopilot.copter.autopilot.Autopilot` and the
aircraft's :class:`autopilot.plane.autopilot.PlaneAutopilot` derive from it, so one
simulator loop drives both.

A room's ``__init__`` provides ``params`` (its ParameterTable, listened to by its
``_param_changed``), ``ms`` (measurements), ``st`` (state), ``g`` (gains), ``nav``
(:class:`autopilot.ekf.status.NavFilter`), ``time_s``, ``armed``, ``origin``, ``home``,
``home_ned``, ``gps``, ``battery``, ``pilot``, ``last_gcs_heartbeat_s``, ``events``,
``_event_listeners`` and ``truth_state``.  Times are simulation seconds, positions NED
metres from the EKF origin.
"""
from __future__ import annotations

import logging

import numpy as np

from autopilot.ekf.filter import MAG_DELAY_S
from autopilot.ekf.layout import AID_NONE, FLAG_ATTITUDE, FLAG_CONST_POS_MODE, FLAG_POS_HORIZ_ABS, FLAG_PRED_POS_HORIZ_ABS
from autopilot.estimate import euler_of_nb
from autopilot.io import BatteryReading, Event, EventKind, GpsReading, PilotInput, Result, Severity
from autopilot.layout import (G_TRUTH, M_BARO_ALT, M_BATT_V, M_DECL, M_DT, M_FLAGS, M_GPS_HACC, M_GPS_LAG,
                              M_GPS_POS, M_GPS_SACC, M_GPS_VACC, M_GPS_VEL, M_IMU, M_MAG, M_MAG_LAG,
                              NEW_BARO, NEW_GPS, NEW_MAG, S_ALIGN_T, S_GPS_OK, S_INIT, S_POS, S_Q, S_TIME,
                              S_VEL)
from autopilot.location import Location


class AutopilotHost:
    """The host interface an autopilot room shares (see the module docstring)."""

    # ------------------------------------------------------------------ parameters
    def param_m(self, name: str) -> float:
        """A centimetre parameter in metres (cm/s in m/s, cm/s/s in m/s/s)."""
        return self.params[name] * 0.01

    # ------------------------------------------------------------------ events
    def emit(self, kind: EventKind, text: str = "", severity: Severity = Severity.INFO,
             data: dict | None = None) -> None:
        event = Event(self.time_s, kind, text, severity, data or {})
        self.events.append(event)
        for fn in self._event_listeners:
            fn(event)
        if severity <= Severity.WARNING:
            logging.getLogger(type(self).__module__).info("%.2f %s", self.time_s, text)

    def text(self, text: str, severity: Severity = Severity.INFO) -> None:
        self.emit(EventKind.TEXT, text, severity)

    def on_event(self, fn) -> None:
        """Call ``fn(event)`` for every event as it is emitted (recorders, links)."""
        self._event_listeners.append(fn)

    @property
    def event_listeners(self) -> tuple:
        """Who hears the events (handed on to the autopilot that replaces this one)."""
        return tuple(self._event_listeners)

    def detach(self) -> None:
        """Stop hearing parameter changes: this autopilot has been replaced (a reboot)."""
        self.params.remove_listener(self._param_changed)

    def pop_events(self) -> list[Event]:
        out, self.events = self.events, []
        return out

    # ------------------------------------------------------------------ sensor input
    def set_imu(self, gyro_rad_s, accel_m_s2, dt_s: float) -> None:
        ms = self.ms
        ms[M_IMU:M_IMU + 3] = gyro_rad_s
        ms[M_IMU + 3:M_IMU + 6] = accel_m_s2
        ms[M_DT] = dt_s

    def set_baro(self, pressure_altitude_m: float) -> None:
        self.ms[M_BARO_ALT] = pressure_altitude_m
        self.ms[M_FLAGS] = int(self.ms[M_FLAGS]) | NEW_BARO

    def set_mag(self, field_body, declination_rad: float, lag_s: float = MAG_DELAY_S) -> None:
        """A compass sample (tesla, body FRD) measured ``lag_s`` ago (default: EKF3's 60 ms
        assumption for a compass it knows nothing about)."""
        self.ms[M_MAG:M_MAG + 3] = field_body
        self.ms[M_MAG_LAG] = lag_s
        self.ms[M_DECL] = declination_rad
        self.ms[M_FLAGS] = int(self.ms[M_FLAGS]) | NEW_MAG

    def set_gps(self, fix: GpsReading) -> None:
        """A GPS fix: the filter's GPS checks; once they pass the EKF origin is set here
        and every fix is handed to the filter in NED from it."""
        self.gps = fix
        if fix.fix_type < 3:
            return
        if not self.nav.gps_fix(fix, self.time_s) and self.origin is None:
            return
        here = Location(fix.lat_deg, fix.lon_deg, fix.alt_m)
        if self.origin is None:
            self.origin = here
            self.nav.set_origin()
        n, e, d = self.origin.offset_ned(here)
        ms = self.ms
        ms[M_GPS_POS:M_GPS_POS + 3] = (n, e, d)
        ms[M_GPS_VEL:M_GPS_VEL + 3] = fix.vel_ned_m_s
        ms[M_GPS_LAG] = fix.lag_s
        ms[M_GPS_HACC] = fix.h_acc_m
        ms[M_GPS_VACC] = fix.v_acc_m
        ms[M_GPS_SACC] = fix.speed_acc_m_s
        ms[M_FLAGS] = int(ms[M_FLAGS]) | NEW_GPS

    def set_battery(self, reading: BatteryReading) -> None:
        self.battery = reading
        self.ms[M_BATT_V] = reading.voltage_v

    def set_pilot(self, pilot: PilotInput) -> None:
        self.pilot = pilot

    def set_truth(self, q, pos_ned, vel_ned) -> None:
        """Truth for AHRS_EKF_TYPE = 10, written into the estimate before each tick.

        ``pos_ned`` must be relative to this autopilot's EKF origin (:attr:`origin`)."""
        self.truth_state = np.concatenate([q, pos_ned, vel_ned])

    def gcs_heartbeat(self, time_s: float | None = None) -> None:
        """The GCS was last heard at ``time_s`` (simulation s, default now; the host may date
        it back, :mod:`sitl.mavlink.presence`); it never moves backwards."""
        t = self.time_s if time_s is None else min(float(time_s), self.time_s)
        if self.last_gcs_heartbeat_s is None or t > self.last_gcs_heartbeat_s:
            self.last_gcs_heartbeat_s = t

    # ------------------------------------------------------------------ truth
    def _write_truth(self) -> None:
        t = self.truth_state
        st = self.st
        st[S_Q:S_Q + 4] = t[0:4]
        st[S_POS:S_POS + 3] = t[4:7]
        st[S_VEL:S_VEL + 3] = t[7:10]
        st[S_TIME] += self.ms[M_DT]
        st[S_INIT] = 1.0
        st[S_ALIGN_T] += self.ms[M_DT]
        st[S_GPS_OK] = 1.0 if (self.gps is not None and self.gps.fix_type >= 3) else 0.0

    # ------------------------------------------------------------------ estimate
    @property
    def position_ned(self) -> np.ndarray:
        """Estimated position, NED m from the EKF origin."""
        return self.st[S_POS:S_POS + 3].copy()

    @property
    def velocity_ned(self) -> np.ndarray:
        return self.st[S_VEL:S_VEL + 3].copy()

    @property
    def euler(self) -> tuple[float, float, float]:
        return euler_of_nb(self.st)

    @property
    def quaternion(self) -> np.ndarray:
        return self.st[S_Q:S_Q + 4].copy()

    @property
    def ekf_in_use(self) -> bool:
        """The navigation filter estimates the state (AHRS_EKF_TYPE 3, not the truth)."""
        return not self.g[G_TRUTH]

    @property
    def ekf_flags(self) -> int:
        """MAVLink EKF_STATUS_FLAGS of the estimate (truth mode: all good)."""
        if self.g[G_TRUTH]:
            ok = self.st[S_INIT] > 0.0
            return (0x33F if self.st[S_GPS_OK] > 0.0 else 0x027) if ok else 0x400
        return self.nav.flags

    @property
    def ekf_variances(self) -> tuple[float, float, float, float, float]:
        """(velocity, horizontal position, height, compass, airspeed): the square roots of
        the filter's innovation test ratios (1 = at the gate), as EKF_STATUS_REPORT
        carries them; zeros for the truth."""
        return (0.0, 0.0, 0.0, 0.0, 0.0) if self.g[G_TRUTH] else self.nav.variances()

    @property
    def ahrs_initialised(self) -> bool:
        """AP_AHRS::initialised: the filter started and AP_AHRS_NAVEKF_SETTLE_TIME_MS (20 s)
        has passed since (SYS_STATUS then reports the AHRS enabled)."""
        return self.attitude_ok if self.g[G_TRUTH] else self.nav.settled

    @property
    def ahrs_healthy(self) -> bool:
        """AP_AHRS::healthy: the EKF's healthy() (truth: aligned)."""
        return self.attitude_ok if self.g[G_TRUTH] else self.nav.healthy

    @property
    def attitude_ok(self) -> bool:
        if self.g[G_TRUTH]:
            return self.st[S_INIT] > 0.0 and self.st[S_ALIGN_T] > 1.0
        return bool(self.nav.flags & FLAG_ATTITUDE)

    @property
    def relative_position_ok(self) -> bool:
        """AP_AHRS::get_relative_position_NED_origin with EKF3 (getPosNE): an EKF origin and
        the filter aiding (not in constant-position mode); truth: an origin."""
        if self.origin is None:
            return False
        return bool(self.g[G_TRUTH]) or self.nav.e["aiding"] != AID_NONE

    @property
    def position_ok(self) -> bool:
        """ArduCopter's ekf_has_absolute_position: disarmed, the EKF has (or predicts)
        an absolute position; armed, it has one and is not in constant-position mode."""
        if self.origin is None:
            return False
        if self.g[G_TRUTH]:
            return self.attitude_ok and self.st[S_GPS_OK] > 0.0
        f = self.nav.flags
        if not self.armed:
            return bool(f & (FLAG_POS_HORIZ_ABS | FLAG_PRED_POS_HORIZ_ABS))
        return bool(f & FLAG_POS_HORIZ_ABS) and not f & FLAG_CONST_POS_MODE

    @property
    def altitude_above_home_m(self) -> float:
        return float(self.home_ned[2] - self.st[S_POS + 2])

    @property
    def location(self) -> Location | None:
        if self.origin is None:
            return None
        n, e, d = self.st[S_POS:S_POS + 3]
        return self.origin.moved(n, e, d)

    def ned_of(self, loc: Location, relative_alt: bool) -> np.ndarray:
        """NED (from the EKF origin) of a location; ``relative_alt``: loc.alt_m is above home."""
        n, e, _ = self.origin.offset_ned(loc)
        down = self.home_ned[2] - loc.alt_m if relative_alt else -(loc.alt_m - self.origin.alt_m)
        return np.array([n, e, down])

    # ------------------------------------------------------------------ home
    def set_home_here(self) -> None:
        loc = self.location
        if loc is None:
            return
        self.home = loc
        self.home_ned = self.position_ned
        self.emit(EventKind.HOME, "home set", Severity.DEBUG,
                  {"lat": loc.lat_deg, "lon": loc.lon_deg, "alt": loc.alt_m})

    def set_home(self, loc: Location) -> Result:
        if self.origin is None:
            return Result.deny("no position estimate yet", temporary=True)
        self.home = loc
        n, e, _ = self.origin.offset_ned(loc)
        self.home_ned = np.array([n, e, -(loc.alt_m - self.origin.alt_m)])
        self.emit(EventKind.HOME, "home set", Severity.INFO,
                  {"lat": loc.lat_deg, "lon": loc.lon_deg, "alt": loc.alt_m})
        return Result.accept()
