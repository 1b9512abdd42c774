"""The battery failsafe levels every vehicle shares (AP_BattMonitor::check_failsafes), and
the hold timer the failsafes time their conditions with.

Low when the voltage stays below BATT_LOW_VOLT for BATT_LOW_TIMER or the remaining
capacity is below BATT_LOW_MAH, critical likewise with BATT_CRT_*, evaluated while armed;
each new level says "Battery 1 is low 16.50V used 1234 mAh" and is acted on only if its
action (BATT_FS_LOW_ACT / BATT_FS_CRT_ACT, in the vehicle's meaning) ranks at least as
high in the vehicle's failsafe priorities as any taken before.  Times are simulation s.
"""
from __future__ import annotations

from dataclasses import dataclass

from autopilot.api import AutopilotApi
from autopilot.io import Severity

BATTERY_LEVELS = ("", "low", "critical")


@dataclass
class HoldTimer:
    """How long a condition has held (simulation s), reset when it stops."""

    since: float | None = None

    def held(self, cond: bool, t: float) -> float:
        """Seconds ``cond`` has held at ``t`` (-1 when it does not hold)."""
        if not cond:
            self.since = None
            return -1.0
        if self.since is None:
            self.since = t
        return t - self.since


class BatteryMonitor:
    """The battery failsafe stage (0 ok, 1 low, 2 critical) and the rank of the last
    action taken; ``priorities`` lists the vehicle's actions, highest first."""

    def __init__(self, ap: AutopilotApi, priorities: tuple) -> None:
        self.ap = ap
        self.priorities = priorities
        self.stage = 0
        self._rank = len(priorities)
        self._low_volt, self._crit_volt = HoldTimer(), HoldTimer()

    def levels(self) -> tuple[bool, bool, bool, bool]:
        """(low voltage, low capacity, critical voltage, critical capacity) now."""
        prm = self.ap.params
        b = self.ap.battery
        remaining = prm["BATT_CAPACITY"] - b.consumed_mah
        below = lambda name: prm[name] > 0 and 0 < b.voltage_v < prm[name]
        short = lambda name: prm[name] > 0 and remaining < prm[name]
        return below("BATT_LOW_VOLT"), short("BATT_LOW_MAH"), below("BATT_CRT_VOLT"), short("BATT_CRT_MAH")

    def escalation(self, t: float) -> int:
        """The new stage when the battery has just become low or critical (announced), else
        0; disarmed the voltage timers restart."""
        if not self.ap.armed:
            self._low_volt.held(False, t)
            self._crit_volt.held(False, t)
            return 0
        low_v, low_c, crit_v, crit_c = self.levels()
        timer = self.ap.params["BATT_LOW_TIMER"]
        crit = self._crit_volt.held(crit_v, t) >= timer or crit_c
        low = self._low_volt.held(low_v, t) >= timer or low_c
        stage = 2 if crit else 1 if low else 0
        if stage <= self.stage:
            return 0
        self.stage = stage
        b = self.ap.battery
        self.ap.text(f"Battery 1 is {BATTERY_LEVELS[stage]} {b.voltage_v:.2f}V used {b.consumed_mah:.0f} mAh",
                     Severity.WARNING)
        return stage

    def action_param(self, stage: int) -> int:
        """BATT_FS_CRT_ACT for a critical battery, BATT_FS_LOW_ACT for a low one."""
        return int(self.ap.params["BATT_FS_CRT_ACT" if stage == 2 else "BATT_FS_LOW_ACT"])

    def outranks(self, action) -> bool:
        """True (and remembered) when ``action`` ranks at least as high as the last taken."""
        rank = self.priorities.index(action)
        if rank > self._rank:
            return False
        self._rank = rank
        return True

    @property
    def rank(self) -> int:
        """Index in ``priorities`` of the highest action taken (len: none yet)."""
        return self._rank
