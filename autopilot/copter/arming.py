"""Pre-arm checks (ArduPilot AP_Arming / Copter): each failure is a reason a ground
station can show ("PreArm: ...")."""
from __future__ import annotations

from autopilot.copter.api import CopterApi
from autopilot.layout import S_TILT_ERR

TILT_ERR_MAX = 0.1          # normalised accelerometer residual of a converged attitude


def prearm_failures(ap: CopterApi) -> list[str]:
    """Reasons the vehicle may not arm now (empty: it may)."""
    if ap.params["ARMING_CHECK"] == 0:
        return []
    out: list[str] = []
    if not ap.attitude_ok:
        out.append("AHRS not aligned yet")
    elif ap.st[S_TILT_ERR] > TILT_ERR_MAX:
        out.append("AHRS attitude inconsistent with accelerometers")
    if ap.gps is None or ap.gps.fix_type < 3:
        out.append("GPS: no 3D fix")
    elif not ap.position_ok:
        out.append("EKF: waiting for position estimate")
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
