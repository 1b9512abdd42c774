"""The aircraft's failsafes with ArduPlane's rules and words (radio.cpp control_failsafe,
system.cpp check_short_failsafe / check_long_failsafe, events.cpp, fence.cpp and
AP_BattMonitor), run at 50 Hz on simulation time:

* RC: a throttle pulse at or below THR_FS_VALUE, or no RC frame for 1 s, counted ten
  times in a row (0.2 s) -> "Throttle failsafe on" (THR_FAILSAFE 1); the count falls
  back to three and down -> "Throttle failsafe off".  The throttle failsafe starts the
  short failsafe at once: per FS_SHORT_ACTN, CIRCLE (or FBWA / FBWB) from a pilot mode,
  nothing in AUTO, GUIDED and LOITER unless FS_SHORT_ACTN is set (then the same), nothing
  in CIRCLE, TAKEOFF and RTL -- "RC Short Failsafe: switched to CIRCLE" or "RC Short
  Failsafe On".  It ends with the signal ("Short Failsafe Cleared", and the mode the
  failsafe left restored if the failsafe's mode is still flying: "Flight mode FBWA
  restored").  FS_LONG_TIMEOUT after the short one the long failsafe: RTL from a pilot
  mode, CIRCLE, LOITER or TAKEOFF (after the takeoff's climb); in AUTO and GUIDED only with
  FS_LONG_ACTN 1 (RTL), 2 (glide: FBWA here, 4.5 has no GLIDE), 3 (parachute) or 4 (AUTO)
  -- "RC Long Failsafe On: RTL"; it ends "RC Long Failsafe Cleared", the mode kept.
* GCS: FS_GCS_ENABL 1 or 2 (3: only in AUTO), a GCS heard and then silent for
  FS_LONG_TIMEOUT -> the long failsafe, "GCS Failsafe On: RTL"; "GCS Failsafe Off" once
  heard again within FS_SHORT_TIMEOUT.
* Neither starts in a landing (the landing task, or a mission past DO_LAND_START).
* battery: the shared levels (:mod:`autopilot.battery_monitor`), then BATT_FS_*_ACT as
  Plane::handle_battery_failsafe: 1 RTL, 2 land -- the mission's landing sequence in AUTO
  from DO_LAND_START, else RTL -- 3 terminate (disarm), 5 parachute; never out of a landing.
* geofence: a newly breached fence (AC_Fence, shared with the copter) -> "Max Alt fence
  breached", FENCE_ACTION 1 RTL, 6/7 GUIDED to the return point (home at FENCE_RET_ALT,
  else RTL_ALTITUDE); none while landing or disarmed.
* GPS loss: no action, as ArduPlane in fixed-wing flight: the navigation filter
  dead-reckons on the airspeed and the wind estimate (its texts say so).

``state`` is ArduPlane's failsafe.state: NONE, SHORT, LONG or GCS.
"""
from __future__ import annotations

from autopilot.battery_monitor import BatteryMonitor
from autopilot.copter.fence import FenceRegion, breaches, fence_names
from autopilot.io import EventKind, Severity
from autopilot.location import Location
from autopilot.mission import DO_LAND_START
from autopilot.plane.modes.base import Mode, PlaneApi
from autopilot.plane.modes.nav import Land, Takeoff

__all__ = ["PlaneFailsafe", "FenceRegion"]
NONE, SHORT, LONG, GCS = "NONE", "SHORT", "LONG", "GCS"
RC_COUNT = 10                     # control_failsafe calls (50 Hz) to declare the throttle failsafe
RC_RECOVER_COUNT = 3              # ... and to clear it
RC_NO_FRAME_S = 1.0               # rc_failsafe_active: no valid frame for 1 s
THR_FS_ENABLED = 1
SHORT_BESTGUESS, SHORT_CIRCLE, SHORT_FBWA, SHORT_DISABLED, SHORT_FBWB = 0, 1, 2, 3, 4
LONG_CONTINUE, LONG_RTL, LONG_GLIDE, LONG_PARACHUTE, LONG_AUTO = 0, 1, 2, 3, 4
GCS_HEARTBEAT, GCS_HB_RSSI, GCS_HB_AUTO = 1, 2, 3
# BATT_FS_*_ACT (Plane Failsafe_Action) and Plane::_failsafe_priorities, highest first
B_NONE, B_RTL, B_LAND, B_TERMINATE, B_QLAND, B_PARACHUTE, B_LOITER_QLAND = 0, 1, 2, 3, 4, 5, 6
PRIORITY = (B_TERMINATE, B_PARACHUTE, B_LAND, B_RTL, B_NONE)
# FENCE_ACTION for planes (AC_Fence::Action)
FENCE_REPORT, FENCE_RTL, FENCE_GUIDED, FENCE_GUIDED_THR = 0, 1, 6, 7
PILOT_MODES = {Mode.MANUAL, Mode.STABILIZE, Mode.FBWA, Mode.FBWB, Mode.CRUISE}
SHORT_MODES = {SHORT_FBWA: Mode.FBWA, SHORT_FBWB: Mode.FBWB}


class PlaneFailsafe:
    def __init__(self, ap: PlaneApi) -> None:
        self.ap = ap
        self.state = NONE
        self.rc_failsafe = False
        self._rc_counter = 0
        self._last_valid_rc_s = ap.time_s
        self._short_timer_s = ap.time_s
        self._saved_mode: Mode | None = None
        self._short_mode_obj = None       # the mode the short failsafe switched to
        self.long_pending = False         # a long failsafe held over a takeoff's climb
        self.battery = BatteryMonitor(ap, PRIORITY)
        self.regions: list[FenceRegion] = []
        self.fence_active = 0             # bits of the fences breached (and acted on)

    # ------------------------------------------------------------------ state
    @property
    def battery_stage(self) -> int:
        return self.battery.stage

    @property
    def gcs_active(self) -> bool:
        return self.state == GCS

    @property
    def rc_active(self) -> bool:
        return self.rc_failsafe

    ekf_active = False                # ArduPlane's EKF failsafe acts only in VTOL modes

    @property
    def any_triggered(self) -> bool:
        """Plane::any_failsafe_triggered: a short/long/GCS failsafe or a battery one."""
        return self.state != NONE or self.battery.stage > 0

    def rc_ok(self) -> bool:
        """RC frames arriving with the throttle above THR_FS_VALUE, no throttle failsafe."""
        return not self.rc_failsafe and not self._rc_bad()

    def fence_breach(self) -> str:
        """The fences the aircraft is outside of ('Max Alt fence', ...; '' inside or off)."""
        return fence_names(sum(breaches(self.ap, self.regions)))

    # ------------------------------------------------------------------ update
    def update(self) -> None:
        self._control_failsafe()
        self._check_short()
        self._check_long()
        self._check_battery()
        self._check_fence()

    def _rc_bad(self) -> bool:
        """Plane::rc_failsafe_active: throttle at/below THR_FS_VALUE or no frame for 1 s."""
        ap = self.ap
        p = ap.pilot
        if p.throttle_pwm_us > ap.params["THR_FS_VALUE"]:
            self._last_valid_rc_s = max(self._last_valid_rc_s, p.time_s)
            return ap.time_s - self._last_valid_rc_s > RC_NO_FRAME_S
        return True

    def _control_failsafe(self) -> None:
        bad = self._rc_bad()
        if self.ap.params["THR_FAILSAFE"] != THR_FS_ENABLED and not self.rc_failsafe:
            self._rc_counter = 0
            return
        if bad:
            self._rc_counter = min(RC_COUNT, self._rc_counter + 1)
            if self._rc_counter == RC_COUNT and not self.rc_failsafe:
                self.ap.text("Throttle failsafe on", Severity.WARNING)
                self.rc_failsafe = True
        elif self._rc_counter > 0:
            self._rc_counter = min(RC_RECOVER_COUNT, self._rc_counter - 1)
            if self._rc_counter == 1:
                self.ap.text("Throttle failsafe off", Severity.WARNING)
            elif self._rc_counter == 0:
                self.rc_failsafe = False

    def _landing(self) -> bool:
        """Plane::failsafe_in_landing_sequence: the landing task flying, or AUTO past the
        mission's DO_LAND_START."""
        ap = self.ap
        if isinstance(getattr(ap.mode_obj, "task", None), Land):
            return True
        if ap.mode != Mode.AUTO or not ap.mission.items:
            return False
        starts = [it.seq for it in ap.mission.items if it.command == DO_LAND_START]
        return bool(starts) and ap.runner.nav_seq > starts[0]

    def _in_takeoff_climb(self) -> bool:
        return isinstance(getattr(self.ap.mode_obj, "task", None), Takeoff)

    # ------------------------------------------------------------------ short / long
    def _check_short(self) -> None:
        action = int(self.ap.params["FS_SHORT_ACTN"])
        if action != SHORT_DISABLED and self.state == NONE and not self._landing() and self.rc_failsafe:
            self._short_on(action)
        if self.state == SHORT and (not self.rc_failsafe or action == SHORT_DISABLED):
            self._short_off()

    def _short_on(self, action: int) -> None:
        ap = self.ap
        self.state = SHORT
        self._short_timer_s = ap.time_s
        self._saved_mode = ap.mode
        m = ap.mode
        act = m in PILOT_MODES or (m in (Mode.AUTO, Mode.GUIDED, Mode.LOITER) and action != SHORT_BESTGUESS)
        if act and ap.set_mode(SHORT_MODES.get(action, Mode.CIRCLE), "radio failsafe").ok:
            self._short_mode_obj = ap.mode_obj
        self._event("RC short", ap.mode)
        if ap.mode != self._saved_mode:
            ap.text(f"RC Short Failsafe: switched to {ap.mode.name}", Severity.WARNING)
        else:
            ap.text("RC Short Failsafe On", Severity.WARNING)

    def _short_off(self) -> None:
        ap = self.ap
        ap.text("Short Failsafe Cleared", Severity.WARNING)
        self.state = NONE
        if self._short_mode_obj is not None and ap.mode_obj is self._short_mode_obj:
            if ap.set_mode(self._saved_mode, "radio failsafe recovery").ok:
                ap.text(f"Flight mode {ap.mode.name} restored")
        self._short_mode_obj = None

    def _check_long(self) -> None:
        ap = self.ap
        prm = ap.params
        t = ap.time_s
        timeout = prm["FS_LONG_TIMEOUT"]
        heard = ap.last_gcs_heartbeat_s
        gcs = int(prm["FS_GCS_ENABL"])
        if self.long_pending and not self._in_takeoff_climb():
            self.long_pending = False
            if self.state in (LONG, GCS):
                self._long_on(self.state)
            return
        if self.state not in (LONG, GCS) and not self._landing():
            since = self._short_timer_s if self.state == SHORT else self._last_valid_rc_s
            gcs_lost = heard is not None and t - heard > timeout
            if self.rc_failsafe and t - since > timeout:
                self._long_on(LONG)
            elif gcs_lost and (gcs in (GCS_HEARTBEAT, GCS_HB_RSSI) or (gcs == GCS_HB_AUTO and ap.mode == Mode.AUTO)):
                self._long_on(GCS)
        elif self.state == GCS:
            back = prm["FS_SHORT_TIMEOUT"] if prm["FS_SHORT_ACTN"] != SHORT_DISABLED else timeout
            if heard is not None and t - heard < back:
                self._long_off(GCS)
        elif self.state == LONG and not self.rc_failsafe:
            self._long_off(LONG)

    def _long_on(self, fstype: str) -> None:
        """Plane::failsafe_long_on_event."""
        ap = self.ap
        action = int(ap.params["FS_LONG_ACTN"])
        self.state = fstype
        m = ap.mode
        reason = "GCS failsafe" if fstype == GCS else "radio failsafe"
        target = None
        if m in PILOT_MODES or m in (Mode.CIRCLE, Mode.LOITER, Mode.TAKEOFF):
            if self._in_takeoff_climb() and action not in (LONG_GLIDE, LONG_PARACHUTE):
                self.long_pending = True                  # acted on after the climb
            else:
                target = {LONG_GLIDE: Mode.FBWA, LONG_PARACHUTE: None, LONG_AUTO: Mode.AUTO}.get(action, Mode.RTL)
        elif m in (Mode.AUTO, Mode.GUIDED) and not (m == Mode.AUTO and self._landing()):
            target = {LONG_RTL: Mode.RTL, LONG_GLIDE: Mode.FBWA, LONG_AUTO: Mode.AUTO}.get(action)
        elif m == Mode.RTL and action == LONG_AUTO:
            target = Mode.AUTO
        if action == LONG_PARACHUTE and not self.long_pending and m != Mode.RTL:
            ap.servos.parachute.release()
        if target is not None:
            ap.set_mode(target, reason)
        self._event("GCS" if fstype == GCS else "RC long", ap.mode)
        ap.text(f"{'GCS' if fstype == GCS else 'RC Long'} Failsafe On: {ap.mode.name}", Severity.WARNING)

    def _long_off(self, fstype: str) -> None:
        self.long_pending = False
        self.ap.text("GCS Failsafe Off" if fstype == GCS else "RC Long Failsafe Cleared", Severity.WARNING)
        self.state = NONE

    # ------------------------------------------------------------------ battery, fence
    def _check_battery(self) -> None:
        ap = self.ap
        stage = self.battery.escalation(ap.time_s)
        if not stage:
            return
        action = self.battery.action_param(stage)
        action = {B_QLAND: B_LAND, B_LOITER_QLAND: B_LAND}.get(action, action)   # no VTOL: land
        if action not in PRIORITY or not self.battery.outranks(action):
            return
        self._event("battery", action)
        if action == B_TERMINATE:
            ap.disarm("battery failsafe: terminate", force=True)
        elif action == B_PARACHUTE:
            ap.servos.parachute.release()
        elif action in (B_LAND, B_RTL) and not self._landing():
            if action == B_LAND and ap.position_ok and self._land_by_mission():
                return
            ap.set_mode(Mode.RTL, "battery failsafe")

    def _land_by_mission(self) -> bool:
        """Continue (AUTO past DO_LAND_START) or jump to the mission's landing sequence."""
        ap = self.ap
        starts = [it.seq for it in ap.mission.items if it.command == DO_LAND_START]
        if not starts:
            return False
        if ap.mode == Mode.AUTO and ap.runner.nav_seq > starts[0]:
            return True
        return ap.runner.set_current(starts[0]) and ap.set_mode(Mode.AUTO, "battery failsafe").ok

    def _check_fence(self) -> None:
        ap = self.ap
        if not ap.armed:
            self.fence_active = 0
            return
        out = breaches(ap, self.regions) if not ap.landed else {}
        new = sum(out) & ~self.fence_active
        self.fence_active = sum(out)
        if not new or self._landing():
            return
        ap.text(f"{fence_names(new)} breached", Severity.NOTICE)
        action = int(ap.params["FENCE_ACTION"])
        self._event("fence", action)
        if action == FENCE_RTL:
            ap.set_mode(Mode.RTL, "fence breached")
        elif action in (FENCE_GUIDED, FENCE_GUIDED_THR) and ap.home is not None:
            ret = ap.params["FENCE_RET_ALT"]
            alt = ret if ret > 0 else ap.params["RTL_ALTITUDE"]
            if ap.set_mode(Mode.GUIDED, "fence breached").ok:
                ap.mode_obj.set_target(Location(ap.home.lat_deg, ap.home.lon_deg, alt), relative_alt=True)

    def _event(self, source: str, action) -> None:
        self.ap.emit(EventKind.FAILSAFE, f"{source} failsafe: {action}", Severity.DEBUG,
                     {"source": source, "action": str(action)})
