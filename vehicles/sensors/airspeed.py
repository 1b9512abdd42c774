"""Airspeed sensor: a pitot-static differential-pressure transducer (ArduPilot SITL's).

The pitot tube faces along the body x axis, so it senses the air-relative velocity
component along x (never negative: a tube facing away reads no pressure), as ArduPilot's
``airspeed_pitot``.  The sensor reports a differential pressure, Pa::

    dp = EAS^2 / ratio + offset + noise N(0, noise_pa)      EAS = V_x sqrt(rho / rho0)

which is SITL's ``airspeed^2 / SIM_ARSPD_RATIO + noise + offset``: an autopilot with
``ARSPD_RATIO`` equal to the sensor's ``ratio`` (ArduPilot's default 1.9936) and its
offset calibrated reads the equivalent airspeed back as ``sqrt(ratio (dp - offset))``.
The zero offset is drawn once per run (the thermal offset a calibration at boot takes
out); the noise per sample.  Units: Pa, m/s.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vehicles.atmosphere import RHO0_KG_M3

ARSPD_RATIO_DEFAULT = 1.9936        # ArduPilot AP_Airspeed ARSPD_RATIO default


@dataclass(frozen=True)
class AirspeedSpec:
    """Differential-pressure airspeed sensor: ``noise_pa`` per sample (SIM_ARSPD_RND 2 Pa),
    a zero offset drawn from N(0, ``offset_sigma_pa``) per run, the calibration ``ratio``
    (dp = EAS^2 / ratio) and the sample rate (ArduPlane reads its airspeed at 10 Hz)."""

    noise_pa: float = 2.0
    offset_sigma_pa: float = 3.0
    ratio: float = ARSPD_RATIO_DEFAULT
    rate_hz: float = 10.0


class Airspeed:
    def __init__(self, spec: AirspeedSpec, rng: np.random.Generator) -> None:
        if not (spec.ratio > 0.0 and spec.noise_pa >= 0.0 and spec.rate_hz > 0.0):
            raise ValueError(f"airspeed sensor: expected ratio > 0, noise >= 0, rate > 0, got {spec}")
        self.spec = spec
        self.rng = rng
        self.offset_pa = float(rng.normal(0.0, spec.offset_sigma_pa))
        self.blocked = False             # a blocked pitot reads its offset only (SIM_ARSPD_FAIL)

    def pressure_pa(self, airspeed_x_m_s: float, rho_kg_m3: float) -> float:
        """One differential-pressure sample for the air-relative velocity along body x."""
        vx = 0.0 if self.blocked else max(0.0, float(airspeed_x_m_s))
        eas = vx * math.sqrt(rho_kg_m3 / RHO0_KG_M3)
        return eas * eas / self.spec.ratio + self.offset_pa + self.spec.noise_pa * float(self.rng.standard_normal())
