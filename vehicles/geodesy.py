"""WGS84 geodetic <-> local NED around a home point (exact, via ECEF).

``lat``/``lon`` in degrees, altitudes in metres above the WGS84 ellipsoid (used as AMSL:
the simulator has no geoid).  The NED frame is the local tangent plane at home.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

A_M = 6378137.0                       # WGS84 semi-major axis
F = 1.0 / 298.257223563               # WGS84 flattening
E2 = F * (2.0 - F)                    # first eccentricity squared
B_M = A_M * (1.0 - F)


@dataclass(frozen=True)
class GeoPoint:
    """A geodetic position: degrees, degrees, metres."""

    lat_deg: float
    lon_deg: float
    alt_m: float

    @staticmethod
    def parse(text: str) -> "GeoPoint":
        """From 'LAT,LON,ALT' (degrees, degrees, metres), as ``--home`` takes it."""
        parts = text.split(",")
        if len(parts) not in (3, 4):
            raise ValueError(f"home: expected LAT,LON,ALT, got {text!r}")
        try:
            lat, lon, alt = (float(v) for v in parts[:3])
        except ValueError:
            raise ValueError(f"home: expected numbers LAT,LON,ALT, got {text!r}") from None
        if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0 and math.isfinite(alt)):
            raise ValueError(f"home: latitude must be in [-90, 90] and longitude in "
                             f"[-180, 180], got {text!r}")
        return GeoPoint(lat, lon, alt)


# ArduPilot SITL's default location (CMAC, Canberra Model Aircraft Club)
DEFAULT_HOME = GeoPoint(-35.363261, 149.165230, 584.0)


@njit(cache=True)
def geodetic_to_ecef(lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    s, c = math.sin(lat), math.cos(lat)
    n = A_M / math.sqrt(1.0 - E2 * s * s)
    return ((n + alt_m) * c * math.cos(lon), (n + alt_m) * c * math.sin(lon),
            (n * (1.0 - E2) + alt_m) * s)


@njit(cache=True)
def ecef_to_geodetic(x: float, y: float, z: float) -> tuple[float, float, float]:
    """Bowring's method with two refinements: sub-millimetre on and near the Earth."""
    lon = math.atan2(y, x)
    p = math.hypot(x, y)
    lat = math.atan2(z, p * (1.0 - E2))
    for _ in range(5):
        s = math.sin(lat)
        n = A_M / math.sqrt(1.0 - E2 * s * s)
        alt = p / math.cos(lat) - n if abs(lat) < math.radians(89.0) else z / s - n * (1.0 - E2)
        lat = math.atan2(z, p * (1.0 - E2 * n / (n + alt)))
    s = math.sin(lat)
    n = A_M / math.sqrt(1.0 - E2 * s * s)
    alt = p / math.cos(lat) - n if abs(lat) < math.radians(89.0) else z / s - n * (1.0 - E2)
    return math.degrees(lat), math.degrees(lon), alt


@njit(cache=True)
def ned_to_ecef(lat0_deg: float, lon0_deg: float, alt0_m: float, north_m: float,
                east_m: float, down_m: float) -> tuple[float, float, float]:
    """ECEF metres of a point given in NED metres from the home (lat0, lon0, alt0)."""
    lat, lon = math.radians(lat0_deg), math.radians(lon0_deg)
    sl, cl, so, co = math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon)
    x0, y0, z0 = geodetic_to_ecef(lat0_deg, lon0_deg, alt0_m)
    return (x0 - sl * co * north_m - so * east_m - cl * co * down_m,
            y0 - sl * so * north_m + co * east_m - cl * so * down_m,
            z0 + cl * north_m - sl * down_m)


def ned_to_geodetic(home: GeoPoint, north_m: float, east_m: float, down_m: float) -> GeoPoint:
    """Geodetic position of a point given in NED metres from ``home``."""
    x, y, z = ned_to_ecef(home.lat_deg, home.lon_deg, home.alt_m, north_m, east_m, down_m)
    return GeoPoint(*ecef_to_geodetic(x, y, z))


def geodetic_to_ned(home: GeoPoint, point: GeoPoint) -> tuple[float, float, float]:
    """NED metres of ``point`` relative to ``home``."""
    lat, lon = math.radians(home.lat_deg), math.radians(home.lon_deg)
    sl, cl, so, co = math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon)
    x0, y0, z0 = geodetic_to_ecef(home.lat_deg, home.lon_deg, home.alt_m)
    x, y, z = geodetic_to_ecef(point.lat_deg, point.lon_deg, point.alt_m)
    dx, dy, dz = x - x0, y - y0, z - z0
    north = -sl * co * dx - sl * so * dy + cl * dz
    east = -so * dx + co * dy
    down = -cl * co * dx - cl * so * dy - sl * dz
    return north, east, down
