"""Slot layouts of the arrays the autopilot's fast loop (400 Hz, numba) works on.

``st``: estimator and controller state (owned by the fast loop).
``sp``: setpoints written by the flight modes (Python, slower) and read by the fast loop.
``g``: gains and limits, filled from the parameter table.
``ms``: measurements handed in with each tick (IMU always; others flagged as new).
``mix``: mixer factors, one row per motor (roll, pitch, yaw, throttle).

Units are SI: rad, rad/s, m, m/s, m/s^2; thrust and torque demands are normalised
(collective 1 = every motor at full thrust; torque +-1 = the mixer's full differential).
"""

import skyloop  # noqa: F401  (refreshes stale cached kernels before any compiles)



def _slots(names: str, start: int = 0) -> tuple[dict[str, int], int]:
    """Allocate consecutive slots: 'A B:3 C' -> {'A': 0, 'B': 1, 'C': 4}, next 5."""
    table, i = {}, start
    for token in names.split():
        name, _, count = token.partition(":")
        table[name] = i
        i += int(count) if count else 1
    return table, i


_ST, N_ST = _slots(
    # navigation filter outputs (autopilot.ekf writes them every sample): the output
    # predictor's present-time attitude, position, velocity; the filter's IMU biases;
    # health figures (test ratios: innovation^2 / (gate^2 variance); flags: MAVLink
    # EKF_STATUS_FLAGS | autopilot.ekf.layout.FLAG_HEALTHY)
    "Q:4 BG:3 POS:3 VEL:3 BA:3 INIT ALIGN_T GPS_OK TIME TILT_SD VEL_INNOV:3 POS_INNOV:2 "
    "HGT_INNOV YAW_INNOV MAG_INNOV:3 TAS_INNOV VEL_TR POS_TR HGT_TR MAG_TR TAS_TR EKF_FLAGS WIND:2 "
    # controller
    "RATE_I:3 RATE_DF:3 RATE_EPREV:3 SH_EUL:3 SH_RATE:3 RATE_TGT:3 TORQUE:3 VEL_I:3 "
    "POS_TGT:3 VEL_TGT:3 ACC_TGT:3 THRUST HOVER_THR LIM_RP LIM_YAW LIM_THR_HI LIM_THR_LO "
    "EUL_TGT:3 VOLT_F MOTOR:12 THR_OUT YAW_TGT LANDED_T VEL_EPREV:2 VEL_DF:2 MOT_LOST MOT_LOST_T MOTOR_F:12 "
    "LEAN_MARGIN GYROF:3 RESETS_XY RESETS_Z")
S_Q, S_BG, S_POS, S_VEL, S_BA = (_ST[k] for k in ("Q", "BG", "POS", "VEL", "BA"))
S_INIT, S_ALIGN_T, S_GPS_OK, S_TIME = (_ST[k] for k in ("INIT", "ALIGN_T", "GPS_OK", "TIME"))
# innovations (measurement - prediction) of the last fusion of each: GPS velocity NED m/s,
# GPS position NE m, height m (up), heading rad, magnetometer body gauss, airspeed m/s
S_TILT_SD, S_VEL_INNOV, S_POS_INNOV = _ST["TILT_SD"], _ST["VEL_INNOV"], _ST["POS_INNOV"]
S_HGT_INNOV, S_YAW_INNOV, S_MAG_INNOV, S_TAS_INNOV = (_ST[k] for k in ("HGT_INNOV", "YAW_INNOV", "MAG_INNOV", "TAS_INNOV"))
S_VEL_TR, S_POS_TR, S_HGT_TR, S_MAG_TR, S_TAS_TR = (_ST[k] for k in ("VEL_TR", "POS_TR", "HGT_TR", "MAG_TR", "TAS_TR"))
S_EKF_FLAGS, S_WIND, S_GYROF = _ST["EKF_FLAGS"], _ST["WIND"], _ST["GYROF"]
# EKF position/height reset counts the position controller has moved its targets for
S_RESETS_XY, S_RESETS_Z = _ST["RESETS_XY"], _ST["RESETS_Z"]
S_RATE_I, S_RATE_DF, S_RATE_EPREV = _ST["RATE_I"], _ST["RATE_DF"], _ST["RATE_EPREV"]
S_SH_EUL, S_SH_RATE, S_RATE_TGT, S_TORQUE = _ST["SH_EUL"], _ST["SH_RATE"], _ST["RATE_TGT"], _ST["TORQUE"]
S_VEL_I, S_POS_TGT, S_VEL_TGT, S_ACC_TGT = _ST["VEL_I"], _ST["POS_TGT"], _ST["VEL_TGT"], _ST["ACC_TGT"]
S_THRUST, S_HOVER_THR = _ST["THRUST"], _ST["HOVER_THR"]
S_LIM_RP, S_LIM_YAW, S_LIM_THR_HI, S_LIM_THR_LO = (_ST[k] for k in ("LIM_RP", "LIM_YAW", "LIM_THR_HI", "LIM_THR_LO"))
S_EUL_TGT, S_VOLT_F, S_MOTOR, S_THR_OUT = _ST["EUL_TGT"], _ST["VOLT_F"], _ST["MOTOR"], _ST["THR_OUT"]
S_YAW_TGT, S_LANDED_T = _ST["YAW_TGT"], _ST["LANDED_T"]
S_VEL_EPREV, S_VEL_DF = _ST["VEL_EPREV"], _ST["VEL_DF"]
S_MOT_LOST, S_MOT_LOST_T, S_MOTOR_F = _ST["MOT_LOST"], _ST["MOT_LOST_T"], _ST["MOTOR_F"]
# pi/2 minus the lean angle that still leaves thrust to hold height (0 = no limit yet)
S_LEAN_MARGIN = _ST["LEAN_MARGIN"]
MAX_MOTORS = 12

# setpoints ---------------------------------------------------------------
_SP, N_SP = _slots(
    "SPOOL H_MODE V_MODE YAW_MODE POS:3 VEL:3 ACC:3 T ROLL PITCH THROTTLE YAW YAW_RATE "
    "SPEED_XY SPEED_UP SPEED_DN ACCEL_XY RESET Q:4 LAND LANDING SOFTEN")
SP_SPOOL, SP_H_MODE, SP_V_MODE, SP_YAW_MODE = (_SP[k] for k in ("SPOOL", "H_MODE", "V_MODE", "YAW_MODE"))
SP_POS, SP_VEL, SP_ACC, SP_T = _SP["POS"], _SP["VEL"], _SP["ACC"], _SP["T"]
SP_ROLL, SP_PITCH, SP_THROTTLE, SP_YAW, SP_YAW_RATE = (_SP[k] for k in ("ROLL", "PITCH", "THROTTLE", "YAW", "YAW_RATE"))
SP_SPEED_XY, SP_SPEED_UP, SP_SPEED_DN, SP_ACCEL_XY = (_SP[k] for k in ("SPEED_XY", "SPEED_UP", "SPEED_DN", "ACCEL_XY"))
SP_RESET, SP_Q, SP_LAND = _SP["RESET"], _SP["Q"], _SP["LAND"]
SP_LANDING = _SP["LANDING"]     # 1 while a lander descends: the mixer's throttle mix at minimum
# 1 once a landing may have touched down (land_complete_maybe): the horizontal position
# controller holds where it is and relaxes its velocity integrator (AC_PosControl
# soften_for_landing), so the vehicle stops leaning into the wind on its feet
SP_SOFTEN = _SP["SOFTEN"]

# spool states (ArduPilot's AP_Motors spool states, simplified)
SPOOL_SHUT_DOWN, SPOOL_GROUND_IDLE, SPOOL_THROTTLE_UNLIMITED = 0, 1, 2
# horizontal control: lean angles given, velocity, position, attitude quaternion given
H_ANGLE, H_VELOCITY, H_POSITION, H_QUATERNION = 0, 1, 2, 3
# vertical control: collective thrust given, climb rate, altitude
V_THROTTLE, V_CLIMB_RATE, V_ALTITUDE = 0, 1, 2
# yaw control: heading, rate
YAW_ANGLE, YAW_RATE = 0, 1

# measurements -------------------------------------------------------------
_MS, N_MS = _slots("IMU:6 DT FLAGS BARO_ALT MAG:3 GPS_POS:3 GPS_VEL:3 GPS_LAG GPS_HACC BATT_V DECL "
                   "GPS_VACC GPS_SACC TAS MAG_LAG")
M_IMU, M_DT, M_FLAGS, M_BARO_ALT, M_MAG = _MS["IMU"], _MS["DT"], _MS["FLAGS"], _MS["BARO_ALT"], _MS["MAG"]
M_GPS_POS, M_GPS_VEL, M_GPS_LAG, M_GPS_HACC = _MS["GPS_POS"], _MS["GPS_VEL"], _MS["GPS_LAG"], _MS["GPS_HACC"]
M_BATT_V, M_DECL = _MS["BATT_V"], _MS["DECL"]
M_GPS_VACC, M_GPS_SACC, M_TAS = _MS["GPS_VACC"], _MS["GPS_SACC"], _MS["TAS"]
M_MAG_LAG = _MS["MAG_LAG"]          # the compass's measurement latency, s
NEW_BARO, NEW_MAG, NEW_GPS, NEW_TAS = 1, 2, 4, 8

# gains and limits ----------------------------------------------------------
GAIN_NAMES = (
    # attitude: angle P per axis, rate PID per axis, limits
    "ANG_RLL_P ANG_PIT_P ANG_YAW_P "
    "RAT_RLL_P RAT_PIT_P RAT_YAW_P RAT_RLL_I RAT_PIT_I RAT_YAW_I RAT_RLL_D RAT_PIT_D RAT_YAW_D "
    "RAT_RLL_IMAX RAT_PIT_IMAX RAT_YAW_IMAX RAT_RLL_FLTD RAT_PIT_FLTD RAT_YAW_FLTD "
    "RAT_RLL_FF RAT_PIT_FF RAT_YAW_FF "
    "ACCEL_R_MAX ACCEL_P_MAX ACCEL_Y_MAX RATE_R_MAX RATE_P_MAX RATE_Y_MAX INPUT_TC ANGLE_MAX "
    "GYRO_FILTER "
    # position
    "POSXY_P VELXY_P VELXY_I VELXY_D VELXY_IMAX VELXY_FLTD POSZ_P VELZ_P VELZ_I VELZ_IMAX ACCZ_MAX "
    # motors
    "SPIN_ARM SPIN_MIN SPIN_MAX THST_EXPO BAT_VOLT_MAX THST_HOVER HOVER_LEARN YAW_HEADROOM "
    "TRUTH "
    # motors, appended
    "THR_MIX_MIN "
    # navigation filter (ArduPilot's EK3_ parameters, SI units; gates in SD x 100)
    "EK3_GYRO_P_NSE EK3_ACC_P_NSE EK3_GBIAS_P_NSE EK3_ABIAS_P_NSE EK3_WIND_P_NSE EK3_WIND_PSCALE "
    "EK3_MAGE_P_NSE EK3_MAGB_P_NSE EK3_VELNE_M_NSE EK3_VELD_M_NSE EK3_POSNE_M_NSE EK3_ALT_M_NSE "
    "EK3_MAG_M_NSE EK3_EAS_M_NSE EK3_YAW_M_NSE EK3_NOAID_M_NSE EK3_VEL_I_GATE EK3_POS_I_GATE "
    "EK3_HGT_I_GATE EK3_MAG_I_GATE EK3_EAS_I_GATE EK3_YAW_I_GATE EK3_GLITCH_RAD EK3_HGT_DELAY "
    "EK3_TAU_OUTPUT EK3_MAG_CAL EK3_ACC_BIAS_LIM EK3_BETA_MASK EK3_DRAG_BCOEF_X EK3_DRAG_BCOEF_Y "
    "EK3_DRAG_M_NSE EK3_DRAG_MCOEF GPS_DELAY"
).split()
G = {name: i for i, name in enumerate(GAIN_NAMES)}
N_G = len(GAIN_NAMES)
# G_<NAME> integer constants for the kernels (numba reads module globals at compile time)
for _i, _name in enumerate(GAIN_NAMES):
    globals()[f"G_{_name}"] = _i
del _i, _name
