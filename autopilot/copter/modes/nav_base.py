"""The base of AUTO's navigation-command handlers (:mod:`.auto_nav`, :mod:`.payload_place`)
and what one hands the next: :class:`Carry`."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from autopilot.mission import MissionItem


@dataclass
class Carry:
    """Where the previous command left the target: position (NED), speed and direction."""

    pos: np.ndarray
    speed: float = 0.0
    direction: np.ndarray | None = None


class Nav:
    yaw_free = True             # AUTO's yaw (AutoYaw) applies while it flies
    from_ground = False         # it may start on the ground (takeoff)

    def __init__(self, mode: Any, item: MissionItem) -> None:
        """``mode``: the AUTO mode flying it (autopilot.copter.modes.auto.Auto)."""
        self.mode = mode
        self.ap = mode.ap
        self.item = item
        self.seg = None
        self.track_dir: np.ndarray | None = None

    def start(self) -> None:
        pass

    def update(self, dt: float) -> bool:
        return True

    def on_landed(self) -> bool:
        return False

    def destination(self) -> np.ndarray | None:
        return None if self.seg is None else self.seg.dest

    def carry(self) -> Carry | None:
        return Carry(self.seg.target()[0]) if self.seg is not None else None
