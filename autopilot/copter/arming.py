"""Pre-arm checks (ArduPilot AP_Arming / Copter): each failure is a reason a ground
station can show ("PreArm: ...")."""
from __future__ import annotations

from autopilot.copter.api import CopterApi
from autopilot.ekf.layout import FLAG_GPS_GLITCHING

EKF_VARIANCE_NAMES = ("velocity", "position", "height", "compass")


def prearm_failures(ap: CopterApi) -> list[str]:
    """Reasons the vehicle may not arm now (empty: it may)."""
    if ap.params["ARMING_CHECK"] == 0:
        return []
    out: list[str] = ekf_failures(ap)
    if ap.gps is None or ap.gps.fix_type < 3:
        out.append("GPS: no 3D fix")
    elif not ap.position_ok:
        out.append("Need Position Estimate")
    v_arm = ap.params["BATT_ARM_VOLT"] or ap.params["BATT_LOW_VOLT"]
    if ap.battery.voltage_v <= 0.0:
        out.append("Battery: no reading")
    elif v_arm > 0 and ap.battery.voltage_v < v_arm:
        out.append(f"Battery: {ap.battery.voltage_v:.2f} V below minimum {v_arm:.2f} V")
    if ap.failsafe.battery_stage > 0:
        out.append("Battery failsafe active")
    if not ap.mode_obj.allows_arming():
        out.append(f"Mode {ap.mode.name} not armable")
    if ap.mode_obj.manual_throttle and ap.pilot.throttle > 0.05:
        out.append("Throttle too high")
    if ap.params["FS_THR_ENABLE"] and not ap.failsafe.rc_ok():
        out.append("RC not found / radio failsafe on")
    breach = ap.failsafe.fence_breach()
    if breach:
        out.append(f"Fence: {breach}")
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
