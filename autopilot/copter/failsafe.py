"""Failsafes, timed on simulation time (ArduPilot Copter semantics):

* battery: low (voltage below BATT_LOW_VOLT for BATT_LOW_TIMER, or remaining capacity below
  BATT_LOW_MAH) -> BATT_FS_LOW_ACT (RTL); critical (BATT_CRT_*) -> BATT_FS_CRT_ACT (land);
* GCS: armed, a GCS was seen, and no heartbeat for FS_GCS_TIMEOUT -> FS_GCS_ENABLE action;
* RC: the receiver reports no signal or no frame for RC_TIMEOUT_S -> FS_THR_ENABLE action;
* geofence: above FENCE_ALT_MAX, beyond FENCE_RADIUS of home, or outside an uploaded
  inclusion polygon/circle -> FENCE_ACTION (RTL, or land when RTL is impossible);
* estimator: position lost for EKF_LOSS_S in a mode that needs it -> FS_EKF_ACTION (land).

Actions never downgrade: a vehicle already landing is not sent back to RTL.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autopilot.copter.api import CopterApi
from autopilot.copter.modes.base import Mode
from autopilot.io import EventKind, Severity

RC_TIMEOUT_S = 1.0
EKF_LOSS_S = 1.0
ACTION_RTL, ACTION_LAND = "RTL", "LAND"


@dataclass(frozen=True)
class FenceRegion:
    """An inclusion polygon (vertices NE m from home) or circle (centre NE, radius m)."""

    polygon: tuple[tuple[float, float], ...] = ()
    center_ne: tuple[float, float] = (0.0, 0.0)
    radius_m: float = 0.0

    def contains(self, n: float, e: float) -> bool:
        if self.radius_m > 0.0:
            return math.hypot(n - self.center_ne[0], e - self.center_ne[1]) <= self.radius_m
        inside = False
        pts = self.polygon
        j = len(pts) - 1
        for i in range(len(pts)):
            (ni, ei), (nj, ej) = pts[i], pts[j]
            if (ei > e) != (ej > e) and n < (nj - ni) * (e - ei) / (ej - ei) + ni:
                inside = not inside
            j = i
        return inside


class FailsafeMonitor:
    def __init__(self, ap: CopterApi) -> None:
        self.ap = ap
        self.battery_stage = 0          # 0 ok, 1 low, 2 critical
        self._low_since: float | None = None
        self._crit_since: float | None = None
        self.gcs_active = False
        self.rc_active = False
        self.fence_active = False
        self.ekf_active = False
        self._ekf_bad_since: float | None = None
        self.regions: list[FenceRegion] = []

    # ------------------------------------------------------------------ checks
    def rc_ok(self) -> bool:
        p = self.ap.pilot
        return p.present and self.ap.time_s - p.time_s <= RC_TIMEOUT_S

    def fence_breach(self) -> str:
        """Why the vehicle is outside the fence ('' when inside or the fence is off)."""
        ap = self.ap
        prm = ap.params
        if not prm["FENCE_ENABLE"] or ap.home is None or not ap.position_ok:
            return ""
        ftype = int(prm["FENCE_TYPE"])
        rel = ap.position_ned - ap.home_ned
        if ftype & 1 and ap.altitude_above_home_m > prm["FENCE_ALT_MAX"]:
            return f"altitude {ap.altitude_above_home_m:.1f} m above FENCE_ALT_MAX {prm['FENCE_ALT_MAX']:g} m"
        if ftype & 2:
            dist = float(np.hypot(rel[0], rel[1]))
            if dist > prm["FENCE_RADIUS"]:
                return f"{dist:.0f} m from home, beyond FENCE_RADIUS {prm['FENCE_RADIUS']:g} m"
        if ftype & 4 and self.regions and not any(r.contains(rel[0], rel[1]) for r in self.regions):
            return "outside the inclusion fence"
        return ""

    def _battery_levels(self) -> tuple[bool, bool]:
        ap = self.ap
        prm = ap.params
        v = ap.battery.voltage_v
        remaining = prm["BATT_CAPACITY"] - ap.battery.consumed_mah
        low = (prm["BATT_LOW_VOLT"] > 0 and 0 < v < prm["BATT_LOW_VOLT"]) or \
            (prm["BATT_LOW_MAH"] > 0 and remaining < prm["BATT_LOW_MAH"])
        crit = (prm["BATT_CRT_VOLT"] > 0 and 0 < v < prm["BATT_CRT_VOLT"]) or \
            (prm["BATT_CRT_MAH"] > 0 and remaining < prm["BATT_CRT_MAH"])
        return low, crit

    # ------------------------------------------------------------------ update
    def update(self) -> None:
        ap = self.ap
        t = ap.time_s
        low, crit = self._battery_levels()
        timer = ap.params["BATT_LOW_TIMER"]
        self._low_since = (self._low_since if self._low_since is not None else t) if low else None
        self._crit_since = (self._crit_since if self._crit_since is not None else t) if crit else None
        if self._crit_since is not None and t - self._crit_since >= timer and self.battery_stage < 2:
            self.battery_stage = 2
            self._trigger("Battery critical", ap.params["BATT_FS_CRT_ACT"])
        elif self._low_since is not None and t - self._low_since >= timer and self.battery_stage < 1:
            self.battery_stage = 1
            self._trigger("Battery low", ap.params["BATT_FS_LOW_ACT"])
        if not ap.armed:
            self.gcs_active = self.rc_active = self.fence_active = self.ekf_active = False
            return
        self._check_gcs(t)
        self._check_rc()
        self._check_fence()
        self._check_ekf(t)

    def _check_gcs(self, t: float) -> None:
        ap = self.ap
        hb = ap.last_gcs_heartbeat_s
        lost = hb is not None and t - hb > ap.params["FS_GCS_TIMEOUT"]
        if lost and not self.gcs_active and ap.params["FS_GCS_ENABLE"]:
            self.gcs_active = True
            action = ACTION_LAND if ap.params["FS_GCS_ENABLE"] == 5 else ACTION_RTL
            self._act("GCS", action)
        elif not lost and self.gcs_active:
            self.gcs_active = False
            ap.text("GCS failsafe cleared", Severity.NOTICE)

    def _check_rc(self) -> None:
        ap = self.ap
        lost = not self.rc_ok()
        if lost and not self.rc_active and ap.params["FS_THR_ENABLE"]:
            self.rc_active = True
            self._act("Radio", ACTION_LAND if ap.params["FS_THR_ENABLE"] == 3 else ACTION_RTL)
        elif not lost and self.rc_active:
            self.rc_active = False
            ap.text("Radio failsafe cleared", Severity.NOTICE)

    def _check_fence(self) -> None:
        ap = self.ap
        breach = self.fence_breach() if not ap.landed else ""
        if breach and not self.fence_active:
            self.fence_active = True
            ap.text(f"Fence breach: {breach}", Severity.CRITICAL)
            action = ap.params["FENCE_ACTION"]
            if action:
                self._act("Fence", ACTION_LAND if action == 3 else ACTION_RTL, quiet=True)
        elif not breach and self.fence_active:
            self.fence_active = False

    def _check_ekf(self, t: float) -> None:
        ap = self.ap
        needs = ap.mode_obj.requires_position and not ap.landed
        if needs and (not ap.position_ok or ap.ekf_check.failing):
            if self._ekf_bad_since is None:
                self._ekf_bad_since = t
            if t - self._ekf_bad_since >= EKF_LOSS_S and not self.ekf_active and ap.params["FS_EKF_ACTION"]:
                self.ekf_active = True
                self._act("EKF", ACTION_LAND)
        else:
            self._ekf_bad_since = None
            self.ekf_active = False

    # ------------------------------------------------------------------ actions
    def _trigger(self, what: str, action_code: float) -> None:
        ap = self.ap
        ap.text(f"{what}! {ap.battery.voltage_v:.1f}V, {ap.battery.consumed_mah:.0f}mAh used",
                Severity.CRITICAL)
        if not ap.armed or ap.landed or not action_code:
            return
        self._act(what, ACTION_LAND if action_code == 1 else ACTION_RTL, quiet=True)

    def _act(self, source: str, action: str, quiet: bool = False) -> None:
        ap = self.ap
        if not quiet:
            ap.text(f"{source} failsafe", Severity.CRITICAL)
        ap.emit(EventKind.FAILSAFE, f"{source} failsafe: {action}", Severity.CRITICAL,
                {"source": source, "action": action})
        if not ap.armed:
            return
        if ap.landed:
            ap.disarm(f"{source} failsafe on the ground")
            return
        if ap.mode == Mode.LAND:
            return
        if action == ACTION_RTL and ap.set_mode(Mode.RTL, f"{source} failsafe").ok:
            return
        ap.set_mode(Mode.LAND, f"{source} failsafe")
