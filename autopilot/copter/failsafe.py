"""Failsafes, timed on simulation time, with ArduCopter 4.5's rules and words (events.cpp,
ekf_check.cpp, fence.cpp, AP_BattMonitor):

* battery (evaluated while armed, AP_BattMonitor::check_failsafes): low when the voltage
  stays below BATT_LOW_VOLT for BATT_LOW_TIMER or the remaining capacity is below
  BATT_LOW_MAH, critical likewise with BATT_CRT_*; "Battery 1 is low 16.50V used 1234 mAh",
  then -- if the action outranks any taken before -- "Battery Failsafe" and BATT_FS_*_ACT;
* GCS: a GCS was heard and then nothing for FS_GCS_TIMEOUT -> "GCS Failsafe" and
  FS_GCS_ENABLE's action ("GCS Failsafe Cleared" when it returns);
* radio: no RC frame for RC_FS_TIMEOUT, or the throttle pulse below FS_THR_VALUE for three
  frames -> "Radio Failsafe" and FS_THR_ENABLE's action;
* geofence: a newly breached fence -> "Max Alt fence breached" (...) and FENCE_ACTION;
* estimator: position lost for EKF_LOSS_S in a mode that needs it -> LAND,
  "EKF Failsafe: changed to LAND Mode".

As ArduCopter: a vehicle armed on the ground is disarmed instead ("... Failsafe -
Disarming"); FS_OPTIONS may let a landing, AUTO, GUIDED or a pilot-flown mode continue; a
landing forced by a battery failsafe continues through a later GCS or radio failsafe.
"""
from __future__ import annotations

from autopilot.battery_monitor import BatteryMonitor, HoldTimer
from autopilot.copter.api import CopterApi
from autopilot.copter.fence import GIVE_UP_DISTANCE_M, FenceRegion, breaches, fence_names
from autopilot.copter.modes.base import Mode
from autopilot.io import EventKind, Severity

__all__ = ["FailsafeMonitor", "FenceRegion"]
EKF_LOSS_S = 1.0
RC_LOW_FRAMES = 3                     # ArduCopter FS_COUNTER: throttle frames below FS_THR_VALUE
NONE, LAND, RTL, BRAKE, TERMINATE = "NONE", "LAND", "RTL", "BRAKE", "TERMINATE"
# parameter value -> action (ArduCopter FailsafeAction; no SmartRTL or DO_LAND_START here:
# "SmartRTL or RTL" flies RTL, "SmartRTL or Land" lands)
BATT_ACTIONS = {0: NONE, 1: LAND, 2: RTL, 3: RTL, 4: LAND, 5: TERMINATE}
GCS_ACTIONS = {0: NONE, 1: RTL, 2: RTL, 3: RTL, 4: LAND, 5: LAND}
RC_ACTIONS = {0: NONE, 1: RTL, 2: RTL, 3: LAND, 4: RTL, 5: LAND}
FENCE_ACTIONS = {0: NONE, 1: RTL, 2: LAND, 3: RTL, 4: BRAKE, 5: LAND}
# Copter's failsafe_priorities: earlier outranks later (a battery action is taken only if
# it ranks at least as high as the one taken before)
PRIORITY = (TERMINATE, LAND, RTL, NONE)
# FS_OPTIONS bits (ArduCopter FailsafeOption)
RC_CONTINUE_IF_AUTO, GCS_CONTINUE_IF_AUTO, RC_CONTINUE_IF_GUIDED = 1, 2, 4
CONTINUE_IF_LANDING, GCS_CONTINUE_IF_PILOT_CONTROL = 8, 16
AUTOPILOT_MODES = {Mode.AUTO, Mode.GUIDED, Mode.RTL, Mode.LAND}      # Mode::is_autopilot()


class FailsafeMonitor:
    def __init__(self, ap: CopterApi) -> None:
        self.ap = ap
        self.battery = BatteryMonitor(ap, PRIORITY)
        self.gcs_active = False
        self.rc_active = False
        self._rc_frame_s: float | None = None
        self._rc_low_frames = 0
        self.fence_active = 0           # bits of the fences breached (and acted on)
        self.ekf_active = False
        self._ekf_bad = HoldTimer()
        self.regions: list[FenceRegion] = []

    # ------------------------------------------------------------------ checks
    def rc_ok(self) -> bool:
        """RC frames arriving (within RC_FS_TIMEOUT) and no radio failsafe."""
        p = self.ap.pilot
        return not self.rc_active and self.ap.time_s - p.time_s <= self.ap.params["RC_FS_TIMEOUT"]

    def fence_breach(self) -> str:
        """The fences the vehicle is outside of ('Max Alt fence', ...; '' when inside or off)."""
        return fence_names(sum(breaches(self.ap, self.regions)))

    @property
    def battery_stage(self) -> int:
        """0 ok, 1 low, 2 critical (AP_BattMonitor::Failsafe)."""
        return self.battery.stage

    # ------------------------------------------------------------------ update
    def update(self) -> None:
        ap = self.ap
        t = ap.time_s
        self._check_battery(t)
        self._check_rc()
        self._check_gcs(t)
        if self.ekf_active and ap.position_ok and not ap.ekf_check.failing:   # failsafe_ekf_off_event
            self.ekf_active = False
            ap.text("EKF Failsafe Cleared", Severity.CRITICAL)
        if ap.armed:
            self._check_fence()
            self._check_ekf(t)
        else:
            self.fence_active = 0
            self._ekf_bad.held(False, t)

    def _check_battery(self, t: float) -> None:
        ap = self.ap
        stage = self.battery.escalation(t)
        if not stage:
            return
        action = BATT_ACTIONS.get(self.battery.action_param(stage), RTL)
        if not self.battery.outranks(action):
            return
        if self._should_disarm():
            self._announce("Battery", "Disarming")
            ap.disarm("battery failsafe", force=True)
        elif self._landing() and self._option(CONTINUE_IF_LANDING) and action != NONE:
            self._announce("Battery", "Continuing Landing")
            self._act("Battery", LAND)
        else:
            self._announce("Battery")
            self._act("Battery", action)

    def _check_gcs(self, t: float) -> None:
        ap = self.ap
        prm = ap.params
        hb = ap.last_gcs_heartbeat_s
        if not prm["FS_GCS_ENABLE"] or hb is None:
            self.gcs_active = False
            return
        if not self._onset("gcs_active", t - hb > prm["FS_GCS_TIMEOUT"], "GCS Failsafe Cleared"):
            return
        action = GCS_ACTIONS.get(int(prm["FS_GCS_ENABLE"]), RTL)
        if not ap.armed:
            self._announce("GCS")
        elif self._should_disarm():
            self._announce("GCS", "Disarming")
            ap.disarm("GCS failsafe", force=True)
        elif not self._continues("GCS", GCS_CONTINUE_IF_AUTO, pilot_control=True):
            self._announce("GCS")
            self._act("GCS", action)

    def _check_rc(self) -> None:
        ap = self.ap
        prm = ap.params
        p = ap.pilot
        if p.time_s != self._rc_frame_s:                     # a new frame: count low throttle
            self._rc_frame_s = p.time_s
            low = p.throttle_pwm_us < prm["FS_THR_VALUE"]
            self._rc_low_frames = min(RC_LOW_FRAMES, self._rc_low_frames + 1) if low \
                else max(0, self._rc_low_frames - 1)
        if not prm["FS_THR_ENABLE"]:
            self.rc_active = False
            return
        lost = ap.time_s - p.time_s > prm["RC_FS_TIMEOUT"] or self._rc_low_frames >= RC_LOW_FRAMES
        if not self._onset("rc_active", lost, "Radio Failsafe Cleared", may_clear=self._rc_low_frames == 0):
            return
        if self._should_disarm():
            self._announce("Radio", "Disarming")
            ap.disarm("radio failsafe", force=True)
        elif not self._continues("Radio", RC_CONTINUE_IF_AUTO, guided_option=RC_CONTINUE_IF_GUIDED):
            self._announce("Radio")
            self._act("Radio", RC_ACTIONS.get(int(prm["FS_THR_ENABLE"]), LAND))

    def _check_fence(self) -> None:
        ap = self.ap
        out = breaches(ap, self.regions) if not ap.landed else {}
        new = sum(out) & ~self.fence_active
        self.fence_active = sum(out)
        if not new:
            return
        ap.text(f"{fence_names(new)} breached", Severity.NOTICE)
        action = FENCE_ACTIONS.get(int(ap.params["FENCE_ACTION"]), RTL)
        if action == NONE:
            return
        if max(d for bit, d in out.items() if bit & new) > GIVE_UP_DISTANCE_M:
            action = LAND                                     # far outside: just land
        self._act("Fence", action)

    def _check_ekf(self, t: float) -> None:
        ap = self.ap
        needs = ap.mode_obj.requires_position and not ap.landed
        bad = self._ekf_bad.held(needs and (not ap.position_ok or ap.ekf_check.failing), t)
        if bad >= EKF_LOSS_S and not self.ekf_active and ap.params["FS_EKF_ACTION"]:
            self.ekf_active = True
            self._act("EKF", LAND)
            ap.text(f"EKF Failsafe: changed to {ap.mode.name} Mode", Severity.CRITICAL)

    def _onset(self, flag: str, lost: bool, cleared: str, may_clear: bool = True) -> bool:
        """Keep a failsafe's flag: True only the moment it starts; its end announced."""
        if not lost:
            if getattr(self, flag) and may_clear:
                setattr(self, flag, False)
                self.ap.text(cleared, Severity.WARNING)
            return False
        if getattr(self, flag):
            return False
        setattr(self, flag, True)
        return True

    # ------------------------------------------------------------------ decisions
    def _option(self, bit: int) -> bool:
        return int(self.ap.params["FS_OPTIONS"]) & bit != 0

    def _landing(self) -> bool:
        return getattr(self.ap.mode_obj, "lander", None) is not None

    def _should_disarm(self) -> bool:
        """Copter::should_disarm_on_failsafe: landed (or a manual-throttle mode at zero)."""
        ap = self.ap
        return ap.landed or (ap.mode_obj.manual_throttle and ap.pilot.throttle <= 0.0)

    def _continues(self, source: str, auto_option: int, guided_option: int = 0,
                   pilot_control: bool = False) -> bool:
        """The exceptions events.cpp makes before acting (each announced as it does)."""
        ap = self.ap
        if self._landing() and self.battery_stage and self.battery.rank <= PRIORITY.index(LAND):
            self._announce(f"{source} + Battery", "Continuing Landing")
        elif self._landing() and self._option(CONTINUE_IF_LANDING):
            self._announce(source, "Continuing Landing")
        elif ap.mode == Mode.AUTO and self._option(auto_option):
            self._announce(source, "Continuing Auto Mode")
        elif guided_option and ap.mode == Mode.GUIDED and self._option(guided_option):
            self._announce(source, "Continuing Guided Mode")
        elif pilot_control and self._option(GCS_CONTINUE_IF_PILOT_CONTROL) and ap.mode not in AUTOPILOT_MODES:
            self._announce(source, "Continuing Pilot Control")
        else:
            return False
        return True

    # ------------------------------------------------------------------ actions
    def _announce(self, what: str, action: str = "") -> None:
        """Copter::announce_failsafe."""
        self.ap.text(f"{what} Failsafe - {action}" if action else f"{what} Failsafe", Severity.WARNING)

    def _act(self, source: str, action: str) -> None:
        """Copter::do_failsafe_action: RTL (or LAND when RTL is refused), BRAKE (or LAND),
        LAND, or TERMINATE (motors off)."""
        ap = self.ap
        ap.emit(EventKind.FAILSAFE, f"{source} failsafe: {action}", Severity.DEBUG,
                {"source": source, "action": action})
        if action == NONE or not ap.armed:
            return
        if action == TERMINATE:
            ap.disarm(f"{source} failsafe: terminate", force=True)
            return
        reason = f"{source} failsafe"
        if action == RTL and ap.set_mode(Mode.RTL, reason).ok:
            return
        if action == BRAKE and ap.set_mode(Mode.BRAKE, reason).ok:
            return
        ap.set_mode(Mode.LAND, reason)
