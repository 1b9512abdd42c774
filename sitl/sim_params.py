"""SIM_* parameters: the simulator's own knobs, named like ArduPilot SITL's, acting on
the running simulation (wind, failures, battery, RC)."""
from __future__ import annotations

import math

import numpy as np

from autopilot.params import ParamDef
from vehicles import WindSpec

M_PER_DEG_LAT = 111_319.49

LINK_PARAMS = (
    ParamDef("SYSID_THISMAV", 1, 1, 255, "", "MAVLink system id of this vehicle (set by --instance)", integer=True),
    ParamDef("SYSID_MYGCS", 255, 1, 255, "", "system id whose heartbeats count for the GCS failsafe", integer=True),
)
SIM_PARAMS = (
    ParamDef("SIM_WIND_SPD", 0.0, 0.0, 50.0, "m/s", "steady wind speed"),
    ParamDef("SIM_WIND_DIR", 180.0, 0.0, 360.0, "deg", "direction the wind blows from"),
    ParamDef("SIM_WIND_TURB", 0.0, 0.0, 30.0, "m/s", "Dryden turbulence intensity W20 (wind at 20 ft)"),
    ParamDef("SIM_ENGINE_FAIL", 0, 0, 255, "", "bitmask of failed motors (bit 0 = motor 1)", integer=True),
    ParamDef("SIM_ENGINE_MUL", 0.0, 0.0, 1.0, "", "thrust multiplier of the failed motors"),
    ParamDef("SIM_GPS_DISABLE", 0, 0, 1, "", "1: the GPS reports no fix", integer=True),
    ParamDef("SIM_GPS_GLITCH_X", 0.0, -1.0, 1.0, "deg", "GPS glitch: latitude offset"),
    ParamDef("SIM_GPS_GLITCH_Y", 0.0, -1.0, 1.0, "deg", "GPS glitch: longitude offset"),
    ParamDef("SIM_GPS_GLITCH_Z", 0.0, -1000.0, 1000.0, "m", "GPS glitch: altitude offset"),
    ParamDef("SIM_BATT_CAP_AH", 0.0, 0.0, 1000.0, "Ah", "battery capacity (0: the vehicle's)"),
    ParamDef("SIM_BATT_SOC", 100.0, 0.0, 100.0, "%", "set the battery's state of charge now"),
    ParamDef("SIM_RC_FAIL", 0, 0, 2, "", "RC failure (ArduPilot's): 1 no pulses, 2 all channels neutral but the throttle at 950 us", integer=True),
)


def apply_sim_param(sim, name: str, value: float) -> None:
    """Act on the running simulation for a changed SIM_* parameter."""
    ac = sim.aircraft
    prm = sim.autopilot.params
    if name in ("SIM_WIND_SPD", "SIM_WIND_DIR", "SIM_WIND_TURB"):
        ac.set_wind(WindSpec(prm["SIM_WIND_SPD"], prm["SIM_WIND_DIR"],
                             turbulence_w20_m_s=prm["SIM_WIND_TURB"]))
    elif name in ("SIM_ENGINE_FAIL", "SIM_ENGINE_MUL"):
        ac.set_motor_failure(int(prm["SIM_ENGINE_FAIL"]), prm["SIM_ENGINE_MUL"])
    elif name == "SIM_GPS_DISABLE":
        ac.sensors.gps.enabled = value == 0
    elif name.startswith("SIM_GPS_GLITCH"):
        lat = math.radians(sim.config.home.lat_deg)
        ac.sensors.gps.glitch_ned_m = np.array([
            prm["SIM_GPS_GLITCH_X"] * M_PER_DEG_LAT,
            prm["SIM_GPS_GLITCH_Y"] * M_PER_DEG_LAT * math.cos(lat),
            -prm["SIM_GPS_GLITCH_Z"]])
    elif name == "SIM_BATT_CAP_AH":
        cap = value if value > 0 else sim.spec.battery.capacity_ah
        ac.batt[1] = cap
    elif name == "SIM_BATT_SOC":
        ac.aux[7] = value / 100.0
    elif name == "SIM_RC_FAIL":
        sim.set_rc_failed(int(value))
