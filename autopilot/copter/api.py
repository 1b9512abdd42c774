"""What a multirotor's modes use of their autopilot beyond the shared
:class:`autopilot.api.AutopilotApi`: the setpoint array and its writer, the hover thrust
estimate and the spool commands."""
from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from autopilot.api import AutopilotApi
from autopilot.copter.targets import Targets


class CopterApi(AutopilotApi, Protocol):
    sp: np.ndarray                      # setpoints the fast loop reads (autopilot.layout SP_*)
    targets: Targets

    nav: Any                            # autopilot.ekf.status.NavFilter
    land_maybe: bool                    # the land detector's land_complete_maybe
    ekf_check: Any                      # autopilot.copter.ekf_check.EkfCheck

    @property
    def hover_thrust(self) -> float: ...
    @property
    def ekf_in_use(self) -> bool: ...
    @property
    def accel_ef_filtered(self) -> np.ndarray: ...

    def start_flying(self, ramp: bool = False) -> None: ...
    def lifted_off(self) -> None: ...
    def ground_idle(self) -> None: ...
