"""Magnetometer: a fixed earth field for the home location, rotated into the body.

The field defaults to the IGRF-13 dipole (2020 coefficients g10, g11, h11), evaluated
at home: a dipole gets the field direction right to roughly 5-10 deg (declination at
ArduPilot's default home comes out 8.5 deg E against ~12 deg E from the full model) and
is here to give a realistic, location-dependent field.  A ``MagSpec.field_ned_t``
overrides it with exact values.  Units: tesla.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vehicles.geodesy import GeoPoint

IGRF2020_G10_NT, IGRF2020_G11_NT, IGRF2020_H11_NT = -29404.8, -1450.9, 4652.5


def dipole_field_ned_t(home: GeoPoint) -> np.ndarray:
    """Earth's field at ``home`` from the IGRF dipole terms, NED, tesla."""
    colat = math.radians(90.0 - home.lat_deg)
    lon = math.radians(home.lon_deg)
    ct, st = math.cos(colat), math.sin(colat)
    gh = IGRF2020_G11_NT * math.cos(lon) + IGRF2020_H11_NT * math.sin(lon)
    b_r = 2.0 * (IGRF2020_G10_NT * ct + gh * st)
    b_theta = IGRF2020_G10_NT * st - gh * ct
    b_phi = IGRF2020_G11_NT * math.sin(lon) - IGRF2020_H11_NT * math.cos(lon)
    return np.array([-b_theta, b_phi, -b_r]) * 1e-9


@dataclass(frozen=True)
class MagSpec:
    """Magnetometer: the field in body axes plus white noise, sampled from the state of
    the moment it is read (no latency, as ArduPilot SITL's SIM_MAG_DELAY 0).  ``lag_s``
    is the latency it reports to the autopilot, whose navigation filter time-aligns the
    sample with it (ArduPilot's EKF3 assumes 60 ms for any compass; against an
    undelayed one that turns the heading of a vehicle spinning at 5 rad/s by 17 deg)."""

    noise_t: float = 0.3e-6          # 3 mGauss RMS
    field_ned_t: tuple[float, float, float] | None = None
    lag_s: float = 0.0


class Mag:
    def __init__(self, spec: MagSpec, home: GeoPoint, rng: np.random.Generator) -> None:
        self.spec = spec
        self.rng = rng
        self.field_ned_t = (np.array(spec.field_ned_t) if spec.field_ned_t is not None
                            else dipole_field_ned_t(home))

    @property
    def declination_rad(self) -> float:
        return math.atan2(self.field_ned_t[1], self.field_ned_t[0])

    def sample(self, r_ned_from_frd: np.ndarray) -> np.ndarray:
        """Field in body FRD axes, tesla."""
        return r_ned_from_frd.T @ self.field_ned_t + self.spec.noise_t * self.rng.standard_normal(3)
