"""The Python side of the navigation filter: the GPS quality checks that must pass before
the filter may use GPS (EKF3 ``calcGpsGoodToAlign``), the EKF origin, the STATUSTEXTs at
the moments ArduPilot sends them, and the health figures ground stations are told
(EKF_STATUS_REPORT: the square roots of the innovation test ratios, the status flags).

Runs at the autopilot's slow rate (and on each GPS fix); the kernels run every IMU sample
on the same workspace (:mod:`autopilot.ekf.filter`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autopilot.ekf.filter import ekf_reset_nb
from autopilot.ekf.layout import (AID_ABSOLUTE, EV_BAD_INPUT, EV_FILTER_RESET, EV_HGT_RESET,
                                  EV_INITIALISED, EV_MAG_3D, EV_POS_RESET, EV_STOPPED_AIDING,
                                  EV_TILT_ALIGNED, EV_USING_GPS, EV_WIND_START, EV_YAW_ALIGNED,
                                  EV_YAW_RESET, FLAG_HEALTHY, MAVLINK_FLAGS_MASK, new_workspace)
from autopilot.io import GpsReading, Severity

AHRS_SETTLE_S = 20.0         # AP_AHRS_NAVEKF_SETTLE_TIME_MS, counted from the AHRS's first run
GPS_ALIGN_S = 10.0           # gpsGoodToAlign: this long with no failing check
GPS_ALIGN_LOST_S = 5.0       # ... and lost after this long without a pass
HYSTERESIS = 1.3             # thresholds relaxed once the checks have passed
# EK3_GPS_CHECK bits (AP_NavEKF3_core.h MASK_GPS_*)
CHECK_NSATS, CHECK_HDOP, CHECK_SPD_ERR, CHECK_POS_ERR, CHECK_YAW_ERR = 1, 2, 4, 8, 16
CHECK_POS_DRIFT, CHECK_VERT_SPD, CHECK_HORIZ_SPD = 32, 64, 128
MIN_SATS, MAX_HDOP = 6, 2.5
MAX_HACC_M, MAX_VACC_M, MAX_SACC_M_S = 5.0, 7.5, 1.0


@dataclass
class GpsChecks:
    """EKF3's pre-flight GPS checks over the fixes as they arrive."""

    mask: int = CHECK_NSATS | CHECK_HDOP | CHECK_SPD_ERR | CHECK_POS_ERR | CHECK_YAW_ERR
    scale: float = 1.0
    good: bool = False
    failure: str = "EKF starting GPS checks"
    _last_fail_s: float | None = None
    _last_pass_s: float | None = None

    def update(self, fix: GpsReading, time_s: float, mag_test_ratio: float) -> bool:
        """Check one fix at ``time_s``; returns :attr:`good` (gpsGoodToAlign)."""
        k = self.scale * (HYSTERESIS if self.good else 1.0)
        fail = ""
        if fix.fix_type < 3:
            fail = "Waiting for 3D fix"
        elif self.mask & CHECK_POS_ERR and fix.h_acc_m > MAX_HACC_M * k:
            fail = f"GPS horiz error {fix.h_acc_m:.1f}m (needs {MAX_HACC_M * k:.1f})"
        elif self.mask & CHECK_POS_ERR and fix.v_acc_m > MAX_VACC_M * k:
            fail = f"GPS vert error {fix.v_acc_m:.1f}m (needs < {MAX_VACC_M * k:.1f})"
        elif self.mask & CHECK_SPD_ERR and fix.speed_acc_m_s > MAX_SACC_M_S * k:
            fail = f"GPS speed error {fix.speed_acc_m_s:.1f} (needs < {MAX_SACC_M_S * k:.1f})"
        elif self.mask & CHECK_HDOP and fix.hdop > MAX_HDOP * k:
            fail = f"GPS HDOP {fix.hdop:.1f} (needs 2.5)"
        elif self.mask & CHECK_NSATS and fix.satellites < MIN_SATS:
            fail = f"GPS numsats {fix.satellites} (needs 6)"
        elif self.mask & CHECK_YAW_ERR and mag_test_ratio > 1.0:
            fail = f"Mag yaw error x={mag_test_ratio:.1f} y={mag_test_ratio:.1f}"
        if self._last_fail_s is None:
            self._last_fail_s = time_s          # the 10 s start with the first fix
        if fail:
            self._last_fail_s = time_s
        else:
            self._last_pass_s = time_s
        if not self.good:
            self.good = not fail and time_s - self._last_fail_s >= GPS_ALIGN_S
        elif self._last_pass_s is None or time_s - self._last_pass_s > GPS_ALIGN_LOST_S:
            self.good = False
        self.failure = fail or ("" if self.good else "EKF starting GPS checks")
        return self.good


EVENT_TEXTS = (
    (EV_INITIALISED, "EKF3 IMU0 initialised", Severity.INFO),
    (EV_TILT_ALIGNED, "EKF3 IMU0 tilt alignment complete", Severity.INFO),
    (EV_YAW_ALIGNED, "EKF3 IMU0 MAG0 initial yaw alignment complete", Severity.INFO),
    (EV_USING_GPS, "EKF3 IMU0 is using GPS", Severity.INFO),
    (EV_MAG_3D, "EKF3 IMU0 MAG0 in-flight yaw alignment complete", Severity.INFO),
    (EV_STOPPED_AIDING, "EKF3 IMU0 stopped aiding", Severity.WARNING),
    # ArduPilot's EKF3 sends nothing on these; a simulator user wants to see them
    (EV_POS_RESET, "EKF3 IMU0 position reset to GPS", Severity.WARNING),
    (EV_HGT_RESET, "EKF3 IMU0 height reset to baro", Severity.WARNING),
    (EV_FILTER_RESET, "EKF3 IMU0 forced reset", Severity.WARNING),
    (EV_WIND_START, "EKF3 IMU0 wind estimation started", Severity.DEBUG),
)


class NavFilter:
    """The filter workspace with its Python bookkeeping.  ``text(msg, severity)`` is
    called for every STATUSTEXT."""

    def __init__(self, text, fly_forward: bool = False) -> None:
        self.w = new_workspace()
        ekf_reset_nb(self.w)
        self.e["fly_forward"] = 1 if fly_forward else 0
        self._text = text
        self.gps_checks = GpsChecks()
        self.bad_input_count = 0
        self._yaw_resets = 0

    @property
    def e(self) -> np.void:
        return self.w[0]

    # ------------------------------------------------------------------ inputs
    def configure(self, gps_check_mask: int, check_scale_pct: float) -> None:
        self.gps_checks.mask = int(gps_check_mask)
        self.gps_checks.scale = float(check_scale_pct) / 100.0

    def gps_fix(self, fix: GpsReading, time_s: float) -> bool:
        """Run the GPS checks on a fix; True once GPS may be used (gpsGoodToAlign)."""
        e = self.e
        good = self.gps_checks.update(fix, time_s, float(max(e["mag_tr"].max(), e["yaw_tr"])))
        e["gps_good"] = 1 if good else 0
        return good

    def set_origin(self) -> None:
        self.e["gps_origin"] = 1
        self._text("EKF3 IMU0 origin set", Severity.INFO)

    def set_vehicle_state(self, armed: bool, landed: bool, time_s: float) -> None:
        """What the vehicle code tells the EKF (EKF3's onGround/inFlight inputs)."""
        e = self.e
        on_ground = (not armed) or landed
        if on_ground:
            e["pos_d_takeoff"] = e["pos"][2]
            e["t_took_off"] = time_s
            e["in_flight"] = 0
        elif not e["in_flight"]:
            climbed = e["pos"][2] - e["pos_d_takeoff"] < -1.5
            if climbed or time_s - e["t_took_off"] > 5.0:
                e["in_flight"] = 1
        e["armed"] = 1 if armed else 0
        e["on_ground"] = 1 if on_ground else 0

    def drain_events(self) -> None:
        """STATUSTEXTs for what the kernels raised since the last call."""
        e = self.e
        ev = int(e["events"])
        if not ev:
            return
        e["events"] = 0
        for bit, text, severity in EVENT_TEXTS:
            if ev & bit:
                self._text(text, severity)
        if ev & EV_YAW_RESET:
            self._yaw_resets += 1
        if ev & EV_BAD_INPUT:
            self.bad_input_count += 1

    # ------------------------------------------------------------------ health
    @property
    def flags(self) -> int:
        """MAVLink EKF_STATUS_FLAGS."""
        return int(self.e["flags"]) & MAVLINK_FLAGS_MASK

    @property
    def healthy(self) -> bool:
        return bool(int(self.e["flags"]) & FLAG_HEALTHY)

    @property
    def settled(self) -> bool:
        """AP_AHRS::initialised for EKF3: AHRS_SETTLE_S after the AHRS first ran (the
        filter itself starts a second in)."""
        return float(self.e["t_now"]) >= AHRS_SETTLE_S

    @property
    def using_gps(self) -> bool:
        return int(self.e["aiding"]) == AID_ABSOLUTE

    def variances(self) -> tuple[float, float, float, float, float]:
        """(velocity, horizontal position, height, compass, airspeed): the square roots
        of the innovation test ratios, as EKF3 reports them (1 = at the gate)."""
        e = self.e
        mag = max(float(e["mag_tr"].max()), float(e["yaw_tr"]), 0.0)
        return (math.sqrt(max(float(e["vel_tr"]), 0.0)), math.sqrt(max(float(e["pos_tr"]), 0.0)),
                math.sqrt(max(float(e["hgt_tr"]), 0.0)), math.sqrt(mag),
                math.sqrt(max(float(e["tas_tr"]), 0.0)))

    def reset_counters(self) -> tuple[int, int, int]:
        """(horizontal position, height, yaw) reset counts: the controllers compare them."""
        e = self.e
        return int(e["n_reset_pos"]), int(e["n_reset_hgt"]), int(e["n_reset_yaw"])
