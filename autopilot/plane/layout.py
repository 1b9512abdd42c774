"""Slot layouts of the plane fast loop's own arrays (beside the shared estimator slots of
:mod:`autopilot.layout`).

``pst``: controller state (integrators, filters, TECS and L1 state, outputs).
``psp``: what the flight mode asks (written by Python at 50 Hz, read at 400 Hz).
``pg``: gains and limits, filled from the parameter table (SI after each ``scale``).

Output sense is ArduPlane's: aileron +1 rolls right, elevator +1 pitches the nose up,
rudder +1 yaws the nose right, throttle 0..1; SERVOn_REVERSED turns a channel round
when the PWM goes out.  Units: rad, rad/s, m, m/s, s.
"""
from __future__ import annotations

from autopilot.layout import _slots

_PST, N_PST = _slots(
    "RLL_I PTCH_I YAW_I YAW_HP YAW_RPREV RLL_DPREV PTCH_DPREV OUT:4 PWM:4 "
    # airspeed estimate (EAS, m/s), its filtered rate; the nav outputs
    "EAS EAS_F EAS_DOT NAV_ROLL NAV_PITCH NAV_BEARING XTRACK WP_DIST TGT_BEARING XTRACK_I "
    "LOITER_DIR DATA_OK L1_DIST "
    # TECS state
    "T_HGT T_CLIMB T_HGT_DEM T_HGT_RATE_FF T_SPD_DEM T_SPD T_SPD_RATE T_THR_I T_PIT_I "
    "T_KE_I T_THR T_PITCH_DEM STE_ERR SEB_ERR T_UNDERSPEED T_VDOT T_INIT THR_SLEW "
    "SPE SKE SPE_DEM SKE_DEM ROLL_DEM PITCH_DEM RATE_DEM:3 STEER_OUT")
globals().update({f"PS_{k}": v for k, v in _PST.items()})

_PSP, N_PSP = _slots(
    # NAV: 0 none (roll/pitch from ROLL/PITCH), 1 waypoint leg PREV->NEXT, 2 loiter about NEXT,
    # 3 heading hold (HEADING; ground roll, level flight)
    "NAV PREV:2 NEXT:2 RADIUS LOITER_DIR HEADING "
    # SPD: 0 none (THROTTLE and PITCH given), 1 TECS (height HGT_DEM up from the origin, m;
    # airspeed SPD_DEM m/s), 2 takeoff (TECS speed priority, pitch >= PITCH_MIN_DEM)
    "SPD HGT_DEM SPD_DEM ROLL PITCH THROTTLE YAW PITCH_MIN_DEM THR_MAX_DEM THR_MIN_DEM "
    # phases: LEVEL wings level (ground roll, flare), GROUND steering on the wheels,
    # FLARE the landing flare (TECS land sink), RESET zero the integrators, ARMED
    # MANUAL: ROLL/PITCH/YAW/THROTTLE are the servo outputs themselves; ROLL_LIM a bank
    # limit below ROLL_LIMIT_DEG (0: none; the flare's LEVEL_ROLL_LIMIT); LANDING the whole
    # landing (ArduPlane's FlightStage::LAND: approach and flare), LAND_FRAC the share of
    # the approach flown (0..1, AP_TECS's path proportion)
    "LEVEL GROUND FLARE RESET ARMED SINK_DEM BRAKE MANUAL ROLL_LIM LANDING LAND_FRAC")
globals().update({f"PP_{k}": v for k, v in _PSP.items()})

NAV_NONE, NAV_WAYPOINT, NAV_LOITER, NAV_HEADING = 0, 1, 2, 3
SPD_NONE, SPD_TECS, SPD_TAKEOFF = 0, 1, 2

# gains and limits (from autopilot.plane.params; each ParamDef.gain names its slot)
PLANE_GAIN_NAMES = (
    "RLL_TCONST RLL_RMAX RLL_P RLL_I RLL_D RLL_FF RLL_IMAX "
    "PTCH_TCONST PTCH_RMAX_UP PTCH_RMAX_DN PTCH_RLL PTCH_P PTCH_I PTCH_D PTCH_FF PTCH_IMAX "
    "YAW_DAMP YAW_RLL YAW_INT RDDRMIX SCALING_SPEED ROLL_LIMIT PTCH_MAX PTCH_MIN PTCH_TRIM "
    "CLMB_MAX SINK_MIN SINK_MAX TCONST THR_DAMP INTEG_GAIN VERT_ACC RLL2THR SPDWEIGHT PTCH_DAMP "
    "TECS_PITCH_MAX TECS_PITCH_MIN LAND_SINK LAND_TCONST LAND_SPDWGT HGT_OMEGA SPD_OMEGA "
    "THR_MIN THR_MAX TRIM_THROTTLE THR_SLEWRATE ARSPD_MIN ARSPD_MAX ARSPD_CRUISE ARSPD_RATIO "
    "L1_PERIOD L1_DAMPING L1_XTRACK_I L1_LIM_BANK STEER_P STEER_TCONST "
    "SERVO1_REV SERVO2_REV SERVO3_REV SERVO4_REV"
).split()
PG = {name: i for i, name in enumerate(PLANE_GAIN_NAMES)}
N_PG = len(PLANE_GAIN_NAMES)
globals().update({f"PG_{name}": i for i, name in enumerate(PLANE_GAIN_NAMES)})
