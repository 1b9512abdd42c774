"""What the plane autopilot is told about its aircraft (no physics types)."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PlaneAirframe:
    """``launch``: '' for a runway aircraft, else 'hand' / 'bungee' / 'catapult'."""

    name: str
    mav_type: int = 1                   # MAV_TYPE_FIXED_WING
    battery_cells: int = 3
    battery_capacity_mah: float = 2200.0
    launch: str = ""
    n_motors: int = 4                   # servo outputs the devices leave alone (1-4)
