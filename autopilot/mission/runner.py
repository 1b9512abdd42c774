"""The mission cursor (ArduPilot's AP_Mission execution rules).

One navigation command at a time; the do and condition commands after it run while it
flies, one after another, each verified before the next starts (a condition -- a delay,
a distance to the destination, a heading -- holds back the do commands behind it); when
the navigation command completes, unexecuted do commands are skipped and the next
navigation command starts.  DO_JUMP is followed while looking for the next navigation
command, with its repeat count (-1 = forever).

What a do/condition command does is a handler from a table (:data:`DO_HANDLERS` in
:mod:`autopilot.mission.do_commands`, one small class per command family); a stored
command without a handler is skipped with ArduCopter's "Skipping invalid cmd #N".
Navigation commands are the vehicle room's business (its AUTO mode asks :meth:`next_nav`).
"""
from __future__ import annotations

from dataclasses import dataclass

from autopilot.api import AutopilotApi
from autopilot.io import EventKind, Severity
from autopilot.mission.commands import DO_JUMP
from autopilot.mission.do_commands import DO_HANDLERS, SkipCommand
from autopilot.mission.items import MissionItem

MAX_JUMP_HOPS = 64            # AP_Mission::get_next_cmd gives up after this many jumps in a row


@dataclass
class GuidedLimits:
    """DO_GUIDED_LIMITS for the next NAV_GUIDED_ENABLE: 0 = no limit."""

    timeout_s: float = 0.0
    alt_min_m: float = 0.0
    alt_max_m: float = 0.0
    horiz_max_m: float = 0.0


class MissionRunner:
    """Cursor over the mission: which navigation command flies and what do-commands run."""

    def __init__(self, ap: AutopilotApi, do_handlers: dict | None = None) -> None:
        self.ap = ap
        self.do_handlers = DO_HANDLERS if do_handlers is None else do_handlers
        self.guided_limits = GuidedLimits()
        self.reset()

    def reset(self, start: int = 1) -> None:
        self.nav_seq = 0
        self.next_seq = max(1, start)
        self.do_seq = 0
        self.active = None                  # the do/condition command being verified
        self.jump_counts: dict[int, int] = {}
        self.finished = False

    @property
    def items(self) -> list[MissionItem]:
        return self.ap.mission.items

    @property
    def nav_item(self) -> MissionItem | None:
        """The navigation command flying now."""
        return self.items[self.nav_seq] if 0 < self.nav_seq < len(self.items) else None

    def set_current(self, seq: int) -> bool:
        if not 1 <= seq < len(self.items):
            return False
        self.reset(seq)
        return True

    def next_nav(self) -> MissionItem | None:
        """Advance to the next navigation command (following DO_JUMPs); None at the end."""
        seq = self._follow(self.next_seq, count=True)
        if seq is None:
            self.finished = True
            return None
        self.nav_seq = seq
        self.next_seq = seq + 1
        self.do_seq = seq + 1
        self.active = None
        return self.items[seq]

    def peek_next_nav(self) -> MissionItem | None:
        """The navigation command after the current one, without advancing (jumps are
        followed but not counted, as AP_Mission::get_next_nav_cmd)."""
        seq = self._follow(self.next_seq, count=False)
        return None if seq is None else self.items[seq]

    def _follow(self, seq: int, count: bool) -> int | None:
        """Index of the first navigation command at or after ``seq``, following jumps
        (``count``: record and announce the jumps taken, as advancing does)."""
        items = self.items
        counts = self.jump_counts if count else dict(self.jump_counts)
        hops = 0
        while seq < len(items):
            item = items[seq]
            if item.command == DO_JUMP:
                hops += 1
                if hops > MAX_JUMP_HOPS:
                    return None
                done, repeat = counts.get(seq, 0), int(item.param2)
                if repeat == -1 or done < repeat:
                    if repeat != -1:
                        counts[seq] = done + 1
                        if count:
                            self.ap.text(f"Mission: {seq} Jump {done + 1}/{repeat}")
                    seq = int(item.param1)
                    continue
            elif item.is_nav:
                return seq
            seq += 1
        return None

    def run_do_commands(self) -> None:
        """Start and verify the do/condition commands after the current navigation
        command, one at a time, until one is still waiting or a navigation command comes."""
        items = self.items
        while True:
            if self.active is None:
                if self.do_seq >= len(items):
                    return
                item = items[self.do_seq]
                if item.is_nav or item.command == DO_JUMP:
                    return
                self.ap.text(f"Mission: {item.seq} {item.name}")
                self.active = self.do_handlers.get(item.command, SkipCommand)(self, item)
                self.active.start()
            if not self.active.verify():
                return
            self.ap.emit(EventKind.ITEM_REACHED, "", Severity.INFO, {"seq": self.active.item.seq})
            self.active = None
            self.do_seq += 1
