"""ArduCopter's checks on the navigation filter (ekf_check.cpp, events.cpp), at 10 Hz:

* the EKF variance check: the filter's normalised innovations (the square roots of its
  test ratios, what EKF_STATUS_REPORT carries) against FS_EKF_THRESH -- velocity and
  position low-passed at FS_EKF_FILT -- over threshold when the position and one other,
  or two of compass and velocity (velocity counting twice at twice the threshold), are;
  together with the loss of an absolute position it counts up ten failing checks (1 s)
  before the EKF failsafe acts, and down again before it clears;
* the GPS glitch report: "GPS Glitch or Compass error" when the filter flags its GPS as
  glitching, "Glitch cleared" when it stops.
"""
from __future__ import annotations

import math

from autopilot.copter.api import CopterApi
from autopilot.ekf.layout import FLAG_GPS_GLITCHING
from autopilot.io import Severity

CHECK_PERIOD_S = 0.1                 # ekf_check runs at 10 Hz
FAIL_COUNT_MAX = 10                  # EKF_CHECK_ITERATIONS_MAX: a second of failing checks
WARNING_PERIOD_S = 30.0              # EKF_CHECK_WARNING_TIME: "EKF variance" at most this often


class EkfCheck:
    def __init__(self, ap: CopterApi) -> None:
        self.ap = ap
        self.fail_count = 0
        self.bad_variance = False
        self.has_ever_passed = False
        self.glitching = False
        self._pos_f = 0.0
        self._vel_f = 0.0
        self._last_t: float | None = None
        self._last_warning_t = -math.inf

    @property
    def failing(self) -> bool:
        """The EKF failsafe condition (variance over threshold or no position, held 1 s)."""
        return self.bad_variance

    def over_threshold(self) -> bool:
        ap = self.ap
        thresh = ap.params["FS_EKF_THRESH"]
        if thresh <= 0.0:
            return False
        vel, pos, _, mag, _ = ap.nav.variances()
        count = 1 if mag >= thresh else 0
        if self._vel_f >= 2.0 * thresh:
            count += 2
        elif self._vel_f >= thresh:
            count += 1
        return (self._pos_f >= thresh and count >= 1) or count >= 2

    def update(self) -> None:
        """Call at the slow rate; runs every CHECK_PERIOD_S of simulation time."""
        ap = self.ap
        t = ap.time_s
        if self._last_t is not None and t - self._last_t < CHECK_PERIOD_S - 1e-9:
            return
        dt = CHECK_PERIOD_S if self._last_t is None else t - self._last_t
        self._last_t = t
        self._glitch_report()
        if ap.origin is None or not ap.ekf_in_use:
            return
        vel, pos, _, _, _ = ap.nav.variances()
        fc = ap.params["FS_EKF_FILT"]
        k = 1.0 if fc <= 0.0 else dt / (dt + 1.0 / (2.0 * math.pi * fc))
        self._vel_f += k * (vel - self._vel_f)
        self._pos_f += k * (pos - self._pos_f)
        if ap.params["FS_EKF_THRESH"] <= 0.0:
            self.fail_count = 0
            self.bad_variance = False
            return
        passed = not self.over_threshold() and ap.position_ok
        if passed:
            self.has_ever_passed = True
        if not self.has_ever_passed:
            return
        if not passed:
            self.fail_count = min(self.fail_count + 1, FAIL_COUNT_MAX)
            if self.fail_count >= FAIL_COUNT_MAX and not self.bad_variance:
                self.bad_variance = True
                if self.over_threshold() and t - self._last_warning_t >= WARNING_PERIOD_S:
                    self._last_warning_t = t
                    ap.text("EKF variance", Severity.CRITICAL)
        elif self.fail_count > 0:
            self.fail_count -= 1
            if self.fail_count == 0:
                self.bad_variance = False

    def _glitch_report(self) -> None:
        ap = self.ap
        glitching = bool(ap.nav.flags & FLAG_GPS_GLITCHING) if ap.ekf_in_use else False
        if glitching and not self.glitching:
            ap.text("GPS Glitch or Compass error", Severity.CRITICAL)
        elif self.glitching and not glitching:
            ap.text("Glitch cleared", Severity.CRITICAL)
        self.glitching = glitching
