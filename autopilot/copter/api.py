"""What a multirotor's modes use of their autopilot beyond the shared
:class:`autopilot.api.AutopilotApi`: the setpoint array and its writer, the hover thrust
estimate and the spool commands."""
from __future__ import annotations

from typing import Protocol

import numpy as np

from autopilot.api import AutopilotApi
from autopilot.copter.targets import Targets


class CopterApi(AutopilotApi, Protocol):
    sp: np.ndarray                      # setpoints the fast loop reads (autopilot.layout SP_*)
    targets: Targets

    @property
    def hover_thrust(self) -> float: ...

    def start_flying(self) -> None: ...
    def ground_idle(self) -> None: ...
