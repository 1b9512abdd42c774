"""Simulated sensors: IMU, barometer, magnetometer, GPS, airspeed (pitot).

Each sensor reads the true state and adds its error model; each draws from its own
generator of the run (:func:`vehicles.noise.component_rng`), so a run is reproducible
from its seed.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from vehicles.geodesy import GeoPoint
from vehicles.noise import component_rng
from vehicles.sensors.airspeed import Airspeed, AirspeedSpec
from vehicles.sensors.baro import Baro, BaroSample, BaroSpec
from vehicles.sensors.gps import FIX_3D, FIX_NONE, Gps, GpsFix, GpsSpec
from vehicles.sensors.imu import Imu, ImuSpec
from vehicles.sensors.mag import Mag, MagSpec


@dataclass(frozen=True)
class SensorSpecs:
    imu: ImuSpec = field(default_factory=ImuSpec)
    baro: BaroSpec = field(default_factory=BaroSpec)
    mag: MagSpec = field(default_factory=MagSpec)
    gps: GpsSpec = field(default_factory=GpsSpec)
    airspeed: AirspeedSpec = field(default_factory=AirspeedSpec)


@dataclass
class SensorSuite:
    imu: Imu
    baro: Baro
    mag: Mag
    gps: Gps
    airspeed: Airspeed

    @staticmethod
    def create(specs: SensorSpecs, home: GeoPoint, seed: int) -> "SensorSuite":
        return SensorSuite(Imu(specs.imu, component_rng(seed, "imu")),
                           Baro(specs.baro, component_rng(seed, "baro")),
                           Mag(specs.mag, home, component_rng(seed, "mag")),
                           Gps(specs.gps, home, component_rng(seed, "gps")),
                           Airspeed(specs.airspeed, component_rng(seed, "airspeed")))


__all__ = ["Airspeed", "AirspeedSpec", "Baro", "BaroSample", "BaroSpec", "FIX_3D", "FIX_NONE", "Gps", "GpsFix", "GpsSpec",
           "Imu", "ImuSpec", "Mag", "MagSpec", "SensorSpecs", "SensorSuite"]
