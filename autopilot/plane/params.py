"""ArduPlane 4.5's parameters (names, units and defaults as in ArduPlane/Parameters.cpp,
libraries/APM_Control, AP_TECS and AP_L1_Control).  An aircraft's table is
:data:`autopilot.params.COMMON_PARAMS` (navigation filter, arming, battery, fence, devices)
and these -- none of ArduCopter's own (ATC_, PSC_, MOT_, WPNAV_ ...), as a ground station
connected to ArduPlane sees.  Per-aircraft defaults (the designed gains, speeds, trim throttle) come from
``autopilot/defaults/<aircraft>.parm`` as for the copters.

Where the units are ArduPlane's own odd ones they are kept (centimetres for a few, percent
for throttle): ``scale`` turns them to SI for the fast loop.  The rate controllers' gains
keep ArduPlane's meaning: output in degrees of a +-45 deg servo throw per deg/s of rate
error, at SCALING_SPEED (AP_RollController::_get_rate_out).
"""
from __future__ import annotations

from autopilot.params import COMMON_PARAMS, DEG, ParamDef, ParameterTable, _p

PCT = 0.01

PLANE_PARAMS: tuple[ParamDef, ...] = tuple([
    # --- roll, pitch, yaw (APM_Control) ---
    _p("RLL2SRV_TCONST", 0.5, 0.4, 1.0, "s", "roll angle error to rate demand time constant", gain="RLL_TCONST"),
    _p("RLL2SRV_RMAX", 0, 0, 180, "deg/s", "roll rate limit (0: none)", gain="RLL_RMAX", scale=DEG),
    _p("RLL_RATE_P", 0.08, 0.0, 0.35, "", "roll rate P", gain="RLL_P"),
    _p("RLL_RATE_I", 0.15, 0.0, 0.6, "", "roll rate I", gain="RLL_I"),
    _p("RLL_RATE_D", 0.0, 0.0, 0.2, "", "roll rate D", gain="RLL_D"),
    _p("RLL_RATE_FF", 0.345, 0.0, 3.0, "", "roll rate feed-forward", gain="RLL_FF"),
    _p("RLL_RATE_IMAX", 0.666, 0.0, 1.0, "", "roll rate integrator limit (fraction of servo throw)", gain="RLL_IMAX"),
    _p("PTCH2SRV_TCONST", 0.5, 0.4, 1.0, "s", "pitch angle error to rate demand time constant", gain="PTCH_TCONST"),
    _p("PTCH2SRV_RMAX_UP", 0, 0, 100, "deg/s", "pitch-up rate limit (0: none)", gain="PTCH_RMAX_UP", scale=DEG),
    _p("PTCH2SRV_RMAX_DN", 0, 0, 100, "deg/s", "pitch-down rate limit (0: none)", gain="PTCH_RMAX_DN", scale=DEG),
    _p("PTCH2SRV_RLL", 1.0, 0.7, 1.5, "", "turn coordination: pitch rate added in a bank", gain="PTCH_RLL"),
    _p("PTCH_RATE_P", 0.04, 0.0, 0.35, "", "pitch rate P", gain="PTCH_P"),
    _p("PTCH_RATE_I", 0.15, 0.0, 0.6, "", "pitch rate I", gain="PTCH_I"),
    _p("PTCH_RATE_D", 0.0, 0.0, 0.2, "", "pitch rate D", gain="PTCH_D"),
    _p("PTCH_RATE_FF", 0.345, 0.0, 3.0, "", "pitch rate feed-forward", gain="PTCH_FF"),
    _p("PTCH_RATE_IMAX", 0.666, 0.0, 1.0, "", "pitch rate integrator limit", gain="PTCH_IMAX"),
    _p("YAW2SRV_DAMP", 0.0, 0.0, 2.0, "", "yaw damper: rudder per yaw-rate error", gain="YAW_DAMP"),
    _p("YAW2SRV_RLL", 1.0, 0.8, 1.2, "", "yaw coordination: turn rate expected in a bank", gain="YAW_RLL"),
    _p("YAW2SRV_INT", 0.0, 0.0, 2.0, "", "sideslip hold: integrator of lateral acceleration", gain="YAW_INT"),
    _p("KFF_RDDRMIX", 0.5, 0.0, 1.0, "", "rudder mixed in with the aileron", gain="RDDRMIX"),
    _p("SCALING_SPEED", 15.0, 0.0, 50.0, "m/s", "airspeed the rate gains are tuned at", gain="SCALING_SPEED"),
    _p("ROLL_LIMIT_DEG", 45, 0, 90, "deg", "bank limit", gain="ROLL_LIMIT", scale=DEG),
    _p("PTCH_LIM_MAX_DEG", 20, 0, 90, "deg", "pitch-up limit", gain="PTCH_MAX", scale=DEG),
    _p("PTCH_LIM_MIN_DEG", -25, -90, 0, "deg", "pitch-down limit", gain="PTCH_MIN", scale=DEG),
    _p("PTCH_TRIM_DEG", 0.0, -45, 45, "deg", "pitch of level flight at cruise (added to the demand)", gain="PTCH_TRIM", scale=DEG),
    # --- TECS ---
    _p("TECS_CLMB_MAX", 5.0, 0.1, 20.0, "m/s", "maximum climb rate at THR_MAX", gain="CLMB_MAX"),
    _p("TECS_SINK_MIN", 2.0, 0.1, 10.0, "m/s", "sink rate at THR_MIN and cruise speed", gain="SINK_MIN"),
    _p("TECS_SINK_MAX", 5.0, 0.0, 20.0, "m/s", "maximum demanded sink rate", gain="SINK_MAX"),
    _p("TECS_TIME_CONST", 5.0, 3.0, 10.0, "s", "height and speed loop time constant", gain="TCONST"),
    _p("TECS_THR_DAMP", 0.5, 0.1, 1.0, "", "throttle damping on the total energy rate", gain="THR_DAMP"),
    _p("TECS_INTEG_GAIN", 0.3, 0.0, 0.5, "", "integrator gain (throttle and pitch)", gain="INTEG_GAIN"),
    _p("TECS_VERT_ACC", 7.0, 1.0, 10.0, "m/s/s", "vertical acceleration limit", gain="VERT_ACC"),
    _p("TECS_RLL2THR", 10.0, 5.0, 30.0, "", "throttle added in a bank, per (1/cos^2 - 1)", gain="RLL2THR"),
    _p("TECS_SPDWEIGHT", 1.0, 0.0, 2.0, "", "speed (2) versus height (0) priority of the pitch loop", gain="SPDWEIGHT"),
    _p("TECS_PTCH_DAMP", 0.3, 0.1, 1.0, "", "pitch damping on the energy balance rate", gain="PTCH_DAMP"),
    _p("TECS_PITCH_MAX", 15, 0, 45, "deg", "TECS pitch-up limit in auto modes (0: PTCH_LIM_MAX_DEG)", gain="TECS_PITCH_MAX", scale=DEG),
    _p("TECS_PITCH_MIN", 0, -45, 0, "deg", "TECS pitch-down limit (0: PTCH_LIM_MIN_DEG)", gain="TECS_PITCH_MIN", scale=DEG),
    _p("TECS_LAND_SINK", 0.25, 0.0, 2.0, "m/s", "sink rate after the flare", gain="LAND_SINK"),
    _p("TECS_LAND_TCONST", 2.0, 1.0, 5.0, "s", "time constant of the whole landing (approach and flare)", gain="LAND_TCONST"),
    _p("TECS_LAND_SPDWGT", -1.0, -1.0, 2.0, "", "speed weight in a landing (-1: SPDWEIGHT sliding to 0 at the land point)", gain="LAND_SPDWGT"),
    _p("TECS_HGT_OMEGA", 3.0, 1.0, 5.0, "rad/s", "height complementary filter frequency", gain="HGT_OMEGA"),
    _p("TECS_SPD_OMEGA", 2.0, 0.5, 2.0, "rad/s", "speed complementary filter frequency", gain="SPD_OMEGA"),
    _p("TECS_LAND_ARSPD", -1, -1, 127, "m/s", "approach airspeed (-1: midway AIRSPEED_MIN..CRUISE)"),
    _p("TECS_FLARE_HGT", 1.0, 0.0, 15.0, "m", "height at which the flare sink rate is LAND_SINK"),
    _p("THR_MIN", 0, -100, 100, "%", "minimum throttle in auto modes", gain="THR_MIN", scale=PCT),
    _p("THR_MAX", 100, 0, 100, "%", "maximum throttle", gain="THR_MAX", scale=PCT),
    _p("TRIM_THROTTLE", 45, 0, 100, "%", "throttle at cruise airspeed in level flight", gain="TRIM_THROTTLE", scale=PCT),
    _p("THR_SLEWRATE", 100, 0, 127, "%/s", "throttle slew rate limit (0: none)", gain="THR_SLEWRATE", scale=PCT),
    # --- airspeed ---
    _p("AIRSPEED_CRUISE", 15.0, 1.0, 400.0, "m/s", "cruise airspeed", gain="ARSPD_CRUISE"),
    _p("AIRSPEED_MIN", 10, 5, 300, "m/s", "minimum airspeed demanded in auto modes", gain="ARSPD_MIN"),
    _p("AIRSPEED_MAX", 22, 5, 400, "m/s", "maximum airspeed demanded in auto modes", gain="ARSPD_MAX"),
    _p("ARSPD_TYPE", 100, 0, 100, "", "airspeed sensor: 0 none, 100 SITL pitot", integer=True),
    _p("ARSPD_USE", 1, 0, 2, "", "use the airspeed sensor for flight control", integer=True),
    _p("ARSPD_RATIO", 1.9936, 0.0, 4.0, "", "dp = EAS^2 / ratio", gain="ARSPD_RATIO"),
    _p("ARSPD_OFFSET", 0.0, -1e4, 1e4, "Pa", "stored zero offset (the last calibration's)"),
    _p("ARSPD_SKIP_CAL", 0, 0, 2, "", "1: no calibration at boot, use ARSPD_OFFSET", integer=True),
    # --- L1 navigation ---
    _p("NAVL1_PERIOD", 17, 1, 60, "s", "L1 period (lower: tighter tracking)", gain="L1_PERIOD"),
    _p("NAVL1_DAMPING", 0.75, 0.6, 1.0, "", "L1 damping ratio", gain="L1_DAMPING"),
    _p("NAVL1_XTRACK_I", 0.02, 0.0, 0.1, "", "cross-track integrator gain", gain="L1_XTRACK_I"),
    _p("NAVL1_LIM_BANK", 0, 0, 89, "deg", "loiter radius grows so as not to need more bank (0: off)", gain="L1_LIM_BANK", scale=DEG),
    _p("WP_RADIUS", 90, 1, 32767, "m", "waypoint reached within this distance (or past the line)"),
    _p("WP_MAX_RADIUS", 0, 0, 32767, "m", "a waypoint counts as reached only this close (0: any)"),
    _p("WP_LOITER_RAD", 60, -32767, 32767, "m", "loiter radius (negative: counter-clockwise)"),
    _p("GROUND_STEER_ALT", 0, -100, 100, "m", "steer with the wheels below this height (0: only on the runway)"),
    _p("STEER2SRV_P", 5.0, 0.1, 20.0, "", "ground steering: rudder per yaw-rate error times speed (1/(rad/s) m/s)", gain="STEER_P"),
    _p("STEER2SRV_TCONST", 0.75, 0.4, 1.5, "s", "ground steering heading time constant", gain="STEER_TCONST"),
    # --- takeoff ---
    _p("TKOFF_ALT", 50, 0, 300, "m", "TAKEOFF mode altitude"),
    _p("TKOFF_LVL_ALT", 10, 0, 50, "m", "wings held level below this height in a takeoff"),
    _p("TKOFF_LVL_PITCH", 15, 0, 30, "deg", "takeoff climb pitch"),
    _p("TKOFF_DIST", 200, 0, 500, "m", "TAKEOFF mode loiters this far ahead of the start"),
    _p("TKOFF_ROTATE_SPD", 0, 0, 30, "m/s", "hold the nose down on the runway until this airspeed"),
    _p("TKOFF_THR_MINACC", 0, 0, 30, "m/s/s", "launch detection: forward acceleration (0: throttle at once)"),
    _p("TKOFF_THR_DELAY", 2, 0, 127, "ds", "launch detection: throttle this long after the acceleration"),
    _p("TKOFF_THR_MINSPD", 0, 0, 30, "m/s", "launch detection: minimum GPS ground speed"),
    _p("TKOFF_TDRAG_ELEV", 0, -100, 100, "%", "elevator held on the ground roll (tail draggers)"),
    # --- landing ---
    _p("LAND_FLARE_ALT", 3.0, 0.0, 30.0, "m", "flare at this height"),
    _p("LAND_FLARE_SEC", 2.0, 0.0, 10.0, "s", "flare this long before touchdown at the sink rate"),
    _p("LAND_PF_ALT", 10.0, 0.0, 30.0, "m", "pre-flare height"),
    _p("LAND_PF_SEC", 6.0, 0.0, 10.0, "s", "pre-flare time to touchdown"),
    _p("LAND_PF_ARSPD", 0, 0, 30, "m/s", "pre-flare airspeed (0: approach speed)"),
    _p("LAND_PITCH_DEG", 0, -20, 20, "deg", "least pitch in the flare"),
    _p("LAND_DISARMDELAY", 20, 0, 127, "s", "disarm this long after landing (0: never)", integer=True),
    _p("LAND_ABORT_THR", 0, 0, 1, "", "throttle up aborts a landing", integer=True),
    _p("LAND_SLOPE_MAX", 12, 1, 45, "deg", "steepest glide slope a landing accepts (skyloop: a steeper one is refused)"),
    # --- return ---
    _p("RTL_ALTITUDE", 100, -1, 32767, "m", "return altitude above home (-1: the current altitude)"),
    _p("RTL_RADIUS", 0, -32767, 32767, "m", "loiter radius at home (0: WP_LOITER_RAD)"),
    _p("RTL_AUTOLAND", 0, 0, 3, "", "1/2: land by the mission's DO_LAND_START after the return", integer=True),
    # --- failsafes (ArduPlane's short/long action) ---
    _p("FS_SHORT_ACTN", 0, 0, 4, "", "short failsafe: 0 CIRCLE (or continue in AUTO), 1 CIRCLE, 2 FBWA, 3 off", integer=True),
    _p("FS_LONG_ACTN", 0, 0, 4, "", "long failsafe: 0 continue in AUTO else RTL, 1 RTL, 2 glide, 3 parachute, 4 AUTO", integer=True),
    _p("FS_SHORT_TIMEOUT", 1.5, 1, 100, "s", "short failsafe after this long"),
    _p("FS_LONG_TIMEOUT", 5, 1, 300, "s", "long failsafe after this long"),
    _p("FS_GCS_ENABL", 0, 0, 3, "", "GCS failsafe: 1 heartbeat lost, 2 also RADIO_STATUS RSSI, 3 heartbeat lost in AUTO", integer=True),
    _p("THR_FAILSAFE", 1, 0, 2, "", "RC throttle failsafe: 0 off, 1 on, 2 report only", integer=True),
    _p("THR_FS_VALUE", 950, 925, 2200, "PWM", "throttle pulse below which the RC failsafe triggers"),
    # --- ArduPlane's meanings of shared names ---
    _p("BATT_FS_LOW_ACT", 0, 0, 6, "", "low battery action (ArduPlane): 0 none, 1 RTL, 2 land, 3 terminate, "
       "4 QLand, 5 parachute, 6 loiter to QLand", integer=True),
    _p("BATT_FS_CRT_ACT", 0, 0, 6, "", "critical battery action: as BATT_FS_LOW_ACT", integer=True),
    _p("FENCE_ACTION", 1, 0, 7, "", "breach action (ArduPlane): 0 report only, 1 RTL, 6 guided, "
       "7 guided with pilot throttle", integer=True),
    _p("FENCE_RET_ALT", 0, 0, 32767, "m", "fence breach GUIDED return altitude above home (0: RTL_ALTITUDE)"),
    # --- outputs ---
    *[_p(f"SERVO{n}_REVERSED", 0, 0, 1, "", f"output {n} reversed", integer=True, gain=f"SERVO{n}_REV")
      for n in range(1, 5)],
])

# an aircraft's whole set: the shared parameters with ArduPlane's own (a name in both takes
# the plane's definition)
PLANE_TABLE: tuple[ParamDef, ...] = tuple({d.name: d for d in COMMON_PARAMS + PLANE_PARAMS}.values())


def plane_table(vehicle: str, extra: tuple[ParamDef, ...] = ()) -> ParameterTable:
    """The aircraft's parameter table with its designed defaults
    (``autopilot/defaults/<vehicle>.parm``); ``extra``: the SITL's link/simulation set."""
    return ParameterTable.for_vehicle(vehicle, extra, base=PLANE_TABLE)
