"""What the autopilot knows about the airframe it flies (ArduPilot's FRAME_CLASS/TYPE and
motor table): motor count, the geometry-derived allocation, battery size.  The simulator
builds it from the vehicle definition; the autopilot never reads the physics model."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# ArduPilot FRAME_CLASS values
FRAME_CLASS = {"quad": 1, "hexa": 2, "octa": 3, "y6": 5}


@dataclass(frozen=True)
class Airframe:
    """Airframe description handed to the autopilot.

    ``allocation``: 4 x n, rows (Fz, L, M, N) per newton of each motor's thrust, body FRD.
    ``frame_class``/``frame_type``: ArduPilot's FRAME_CLASS / FRAME_TYPE numbers.
    ``mav_type``: MAVLink vehicle class name ("quadrotor", "hexarotor", ...).
    """

    name: str
    allocation: tuple[tuple[float, ...], ...]
    frame_class: int = 1
    frame_type: int = 1
    mav_type: str = "quadrotor"
    battery_cells: int = 4
    battery_capacity_mah: float = 5000.0
    motor_voltage_v: float = 14.8

    @property
    def n_motors(self) -> int:
        return len(self.allocation[0])

    @property
    def allocation_matrix(self) -> np.ndarray:
        return np.array(self.allocation, dtype=float)
