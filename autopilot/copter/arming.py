"""Pre-arm checks (ArduPilot AP_Arming / AP_Arming_Copter): each failure is ArduPilot's
text for the same check, which the autopilot sends as "Arm: <text>" when an arming
request fails and as "PreArm: <text>" when it reports the checks on its own (every 30 s
while they fail, or when asked with MAV_CMD_RUN_PREARM_CHECKS)."""
from __future__ import annotations

from autopilot.copter.api import CopterApi
from autopilot.copter.fence import FENCE_CIRCLE, FENCE_POLYGON, enabled_fences
from autopilot.ekf.layout import FLAG_GPS_GLITCHING
from autopilot.io import Severity

EKF_VARIANCE_NAMES = ("velocity", "position", "height", "compass")
PREARM_DISPLAY_S = 30.0     # AP_Arming PREARM_DISPLAY_PERIOD: failing checks reported this often
PREARM_SOON_S = 4.0         # AP_Arming::update: ... and this soon after passing checks start failing


def _battery_failures(ap: CopterApi) -> list[str]:
    """AP_BattMonitor_Backend::arming_checks ("Battery 1 ...") and Copter's board check."""
    prm = ap.params
    v = ap.battery.voltage_v
    remaining = prm["BATT_CAPACITY"] - ap.battery.consumed_mah
    out = []
    if v <= 0.0:
        out.append("Battery 1 unhealthy")
    elif prm["BATT_ARM_VOLT"] > 0 and v < prm["BATT_ARM_VOLT"]:
        out.append("Battery 1 below minimum arming voltage")
    elif not prm["BATT_ARM_VOLT"] and prm["BATT_LOW_VOLT"] > 0 and v < prm["BATT_LOW_VOLT"]:
        out.append("Battery 1 low voltage failsafe")      # BATT_ARM_VOLT set: it rules instead
    if prm["BATT_LOW_MAH"] > 0 and remaining < prm["BATT_LOW_MAH"]:
        out.append("Battery 1 low capacity failsafe")
    elif prm["BATT_CRT_MAH"] > 0 and remaining < prm["BATT_CRT_MAH"]:
        out.append("Battery 1 critical capacity failsafe")
    if ap.failsafe.battery_stage > 0:
        out.append("Battery failsafe")
    return out


def _rc_failures(ap: CopterApi) -> list[str]:
    """AP_Arming::manual_transmitter_checks and Copter's rc_throttle_failsafe_checks."""
    if not ap.params["FS_THR_ENABLE"]:
        return []
    fs = ap.failsafe
    if fs.rc_active:
        return ["Radio failsafe on"]
    if not fs.rc_ok():
        return ["RC not found"]
    if ap.pilot.throttle_pwm_us < ap.params["FS_THR_VALUE"]:
        return ["Throttle below failsafe"]
    return []


def prearm_failures(ap: CopterApi) -> list[str]:
    """Reasons the vehicle may not arm now (empty: it may)."""
    if ap.params["ARMING_CHECK"] == 0:
        return []
    out: list[str] = ekf_failures(ap)
    if ap.gps is None or ap.gps.fix_type < 3:
        out.append("GPS 1: Bad fix")
    elif not ap.position_ok:
        out.append("Need Position Estimate")
    out += _battery_failures(ap)
    if not ap.mode_obj.allows_arming():
        out.append(f"{ap.mode.name} mode not armable")
    if ap.mode_obj.manual_throttle and ap.pilot.throttle > 0.05:
        out.append("Throttle too high")
    out += _rc_failures(ap)
    if ap.failsafe.gcs_active:
        out.append("GCS failsafe on")
    fs = ap.failsafe
    if enabled_fences(ap, fs.regions) & (FENCE_CIRCLE | FENCE_POLYGON) and not ap.position_ok:
        out.append("Fence requires position")
    else:
        breached = fs.fence_breach()
        if breached:
            out.append(f"Vehicle breaching {breached}")
    return out


def ekf_failures(ap: CopterApi) -> list[str]:
    """The navigation filter's pre-arm failures, worded as ArduCopter words them
    (AP_AHRS / NavEKF3 pre_arm_check behind "AHRS: ", AP_Arming_Copter's EKF checks)."""
    if not ap.ekf_in_use:
        return [] if ap.attitude_ok else ["EKF attitude is bad"]
    nav = ap.nav
    out: list[str] = []
    if not nav.e["initialised"]:
        out.append("AHRS: EKF3 still initialising")
    elif not nav.gps_checks.good:
        out.append(f"AHRS: {nav.gps_checks.failure}")
    elif not nav.healthy:
        out.append("AHRS: EKF3 core 0 unhealthy")
    if not ap.attitude_ok:
        out.append("EKF attitude is bad")
    thresh = ap.params["FS_EKF_THRESH"]
    if thresh > 0.0:
        for name, value in zip(EKF_VARIANCE_NAMES, nav.variances()):
            if value >= thresh:
                out.append(f"EKF {name} variance")
    if nav.flags & FLAG_GPS_GLITCHING:
        out.append("GPS glitching")
    return out


class PrearmReporter:
    """AP_Arming::update while disarmed (once a second of simulation time): the failing
    checks as "PreArm: ..." every PREARM_DISPLAY_S, and PREARM_SOON_S after checks that
    passed start failing."""

    def __init__(self, ap: CopterApi) -> None:
        self.ap = ap
        self._checked_s = self._reported_s = ap.time_s
        self._failing = True                 # failing from boot: the first report at 30 s
        self._soon = False

    def report(self) -> list[str]:
        ap = self.ap
        failures = prearm_failures(ap)
        for why in failures:
            ap.text(f"PreArm: {why}", Severity.CRITICAL)
        self._reported_s = ap.time_s
        return failures

    def update(self) -> None:
        t = self.ap.time_s
        if t - self._checked_s < 1.0:
            return
        self._checked_s = t
        failing = bool(prearm_failures(self.ap))
        self._soon = self._soon or (failing and not self._failing)
        self._failing = failing
        since = t - self._reported_s
        if failing and (since > PREARM_DISPLAY_S or (self._soon and since > PREARM_SOON_S)):
            self._soon = False
            self.report()
