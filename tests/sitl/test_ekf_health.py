"""The navigation filter's health as a ground station reads it (real sockets, pymavlink):
EKF_STATUS_REPORT carries the filter's flags and the square roots of its innovation test
ratios, SYS_STATUS its AHRS bits -- measured, not constants -- as ArduCopter 4.5 with
EKF3 sends them."""
from __future__ import annotations

import time

from pymavlink import mavutil

from sitl.testing import sitl_instance

M = mavutil.mavlink
SPEEDUP = 10.0
ABS = M.EKF_POS_HORIZ_ABS | M.EKF_POS_VERT_ABS | M.EKF_PRED_POS_HORIZ_ABS


class Reports:
    """EKF_STATUS_REPORT and SYS_STATUS as they arrive, with the vehicle's time."""

    def __init__(self, sitl) -> None:
        self.sitl = sitl
        self.t_ms = 0
        self.ekf: list[tuple[int, object]] = []
        self.sys: list[tuple[int, object]] = []

    def read(self, wall_s: float, until=None):
        end = time.monotonic() + wall_s
        while time.monotonic() < end:
            m = self.sitl.mav.recv_match(blocking=True, timeout=0.2)
            if m is None or m.get_srcComponent() != 1:
                continue
            if hasattr(m, "time_boot_ms"):
                self.t_ms = max(self.t_ms, m.time_boot_ms)
            if m.get_type() == "EKF_STATUS_REPORT":
                self.ekf.append((self.t_ms, m))
            elif m.get_type() == "SYS_STATUS":
                self.sys.append((self.t_ms, m))
            if until is not None and until(m):
                return m
        if until is not None:
            raise AssertionError(f"not seen within {wall_s} s of wall time")
        return None


def test_boot_reports_uninitialised_then_aligned_and_the_ahrs_enabled_after_20_s():
    with sitl_instance(speedup=SPEEDUP) as sitl:
        sitl.wait_heartbeat()
        r = Reports(sitl)
        r.read(60.0, until=lambda m: m.get_type() == "EKF_STATUS_REPORT" and m.flags & ABS == ABS
               and r.t_ms > 25_000)
        first_t, first = r.ekf[0]
        assert first.flags & M.EKF_UNINITIALIZED or not first.flags & M.EKF_ATTITUDE
        assert not first.flags & M.EKF_POS_HORIZ_ABS
        t_abs = next(t for t, m in r.ekf if m.flags & M.EKF_POS_HORIZ_ABS)
        assert 20_000 < t_abs < 40_000                       # "is using GPS" ~29.7 s
        # the AHRS is enabled 20 s after boot and healthy once the filter is
        enabled = [(t, bool(m.onboard_control_sensors_enabled & M.MAV_SYS_STATUS_AHRS)) for t, m in r.sys]
        assert not any(on for t, on in enabled if t < 19_000) and enabled[-1][1]
        assert r.sys[-1][1].onboard_control_sensors_health & M.MAV_SYS_STATUS_AHRS
        # the variances are the filter's: small and not the old constants
        _, last = r.ekf[-1]
        values = (last.velocity_variance, last.pos_horiz_variance, last.pos_vert_variance,
                  last.compass_variance)
        assert all(0.0 <= v < 0.8 for v in values), values
        assert values != (0.1, 0.1, 0.1, 0.05)
        assert len({round(m.pos_vert_variance, 6) for _, m in r.ekf[-20:]}) > 1     # it moves


def test_variances_rise_with_a_gps_glitch_and_fall_after_it():
    """SIM_GPS_GLITCH_X of 0.0005 deg (~55 m) for 20 s of vehicle time in LOITER: the
    horizontal position test ratio goes past 1 (the fix is rejected) and EKF_STATUS_REPORT
    says so; the glitch removed, the ratio falls back under 0.5."""
    with sitl_instance(speedup=SPEEDUP, seed=3) as sitl:
        sitl.wait_heartbeat()
        sitl.set_mode("GUIDED", timeout=60.0)
        sitl.arm(timeout=60.0)
        sitl.takeoff(10.0)
        sitl.wait_altitude(10.0, tolerance=0.5)
        sitl.set_mode("LOITER")
        r = Reports(sitl)
        r.read(3.0)
        before = max(m.pos_horiz_variance for _, m in r.ekf)
        sitl.set_param("SIM_GPS_GLITCH_X", 0.0005)
        t0 = r.t_ms
        r.read(30.0, until=lambda m: r.t_ms > t0 + 20_000)
        during = [m.pos_horiz_variance for t, m in r.ekf if t > t0]
        sitl.set_param("SIM_GPS_GLITCH_X", 0.0)
        t1 = r.t_ms
        r.read(60.0, until=lambda m: r.t_ms > t1 + 35_000)
        after = [m.pos_horiz_variance for t, m in r.ekf if t > t1 + 30_000]
        assert before < 0.5
        assert max(during) > 1.0
        assert after and max(after) < 0.5
