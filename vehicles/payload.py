"""A payload a multirotor carries and can drop (a gripper or a release hook): part of the
vehicle's data (the ``[payload]`` table of its TOML file) and of its state -- attached,
resting on the ground while still held, or released.

While attached it adds its mass, and its inertia about the combined centre of mass, to
the airframe's; once released (or while the ground carries it) the airframe flies with
its own.  The payload hangs on the vertical axis through the airframe's centre of mass, so
its weight adds no moment; the combined centre of mass lies on that axis too (the rotor
arms' lever arms about it change by the shift, a few millimetres, which is neglected).
The release is worked by the vehicle's output ``release_output``: a PWM below
``release_below_pwm`` (a servo gripper's release position) opens it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PayloadSpec:
    mass_kg: float
    below_cg_m: float = 0.15                 # its centre of mass below the airframe's, m
    inertia_kg_m2: tuple[float, float, float] = (0.0, 0.0, 0.0)   # about its own CG (x, y, z)
    drop_m: float = 0.0                      # its bottom below the landing gear, m
    release_output: int = 9                  # the output (SERVOn) that works the release
    release_below_pwm: float = 1500.0        # PWM below which the release is open

    def __post_init__(self) -> None:
        if not self.mass_kg > 0.0:
            raise ValueError(f"payload mass: expected > 0 kg, got {self.mass_kg}")
        if self.below_cg_m < 0.0 or self.drop_m < 0.0 or min(self.inertia_kg_m2) < 0.0:
            raise ValueError("payload: below_cg_m, drop_m and inertia must be >= 0")
        if not 1 <= self.release_output <= 16:
            raise ValueError(f"payload release output: expected 1-16, got {self.release_output}")


def combined_mass_properties(mass_kg: float, inertia_kg_m2, payload: PayloadSpec) -> tuple[float, np.ndarray]:
    """Mass (kg) and inertia tensor (kg m^2, body axes, about the combined centre of mass)
    of an airframe carrying ``payload``: parallel-axis terms with the reduced mass
    m M / (m + M) over the payload's distance below the airframe's centre of mass."""
    m, mp = float(mass_kg), payload.mass_kg
    reduced = m * mp / (m + mp)
    inertia = np.array(inertia_kg_m2, dtype=float) + np.diag(payload.inertia_kg_m2)
    d2 = payload.below_cg_m ** 2
    inertia[0, 0] += reduced * d2
    inertia[1, 1] += reduced * d2
    return m + mp, inertia
