"""Index layouts of the flat arrays the physics kernels exchange.

The kernels are compiled with numba and work on flat ``float64`` arrays, so the
meaning of each slot is fixed here, once, and imported everywhere else.

State vector ``x`` (rigid body, then one speed per rotor or actuator state):

====== ============================================= =========
slot   quantity                                      unit
====== ============================================= =========
0-2    position of the centre of mass, NED            m
3-5    inertial velocity in body axes (u, v, w), FRD  m/s
6-9    attitude quaternion [w, x, y, z], body -> NED  -
10-12  body angular rate (p, q, r), FRD               rad/s
13..   vehicle specific (rotor speeds, servo states)
====== ============================================= =========

Velocity is kept in body axes, as in seeds 000 and 001 (u, v, w): aerodynamics and
drag need it there, and the linearised hover model of seed 000 is written in it.

Environment input ``env`` (exogenous, held constant over one integration step):
wind, air density, supply voltage at the motors, disturbances and gravity.

Auxiliary outputs ``aux`` are written by the step kernel after each step: specific
force for the IMU, ground contact status, battery state.
"""

import skyloop  # noqa: F401  (refreshes stale cached kernels before any compiles)


# --- state -----------------------------------------------------------------
X_PN, X_PE, X_PD = 0, 1, 2
X_U, X_V, X_W = 3, 4, 5
X_QW, X_QX, X_QY, X_QZ = 6, 7, 8, 9
X_P, X_Q, X_R = 10, 11, 12
N_RIGID = 13

# --- environment inputs ----------------------------------------------------
ENV_WIND_N, ENV_WIND_E, ENV_WIND_D = 0, 1, 2   # wind velocity, NED, m/s (air moving toward)
ENV_RHO = 3                                    # air density, kg/m^3
ENV_VOLT = 4                                   # supply voltage at the ESCs, V
ENV_FDIST_N, ENV_FDIST_E, ENV_FDIST_D = 5, 6, 7   # disturbance force, NED, N
ENV_MDIST_X, ENV_MDIST_Y, ENV_MDIST_Z = 8, 9, 10  # disturbance moment, body FRD, N m
ENV_GRAVITY = 11                               # gravitational acceleration, m/s^2 (down)
N_ENV = 12

# --- auxiliary outputs -------------------------------------------------------
AUX_FX, AUX_FY, AUX_FZ = 0, 1, 2     # specific force (what an accelerometer reads), body, m/s^2
AUX_ON_GROUND = 3                    # 1.0 while resting on the ground
AUX_TOUCHDOWNS = 4                   # count of touchdowns since start
AUX_IMPACT_SPEED = 5                 # speed into the ground at the last touchdown, m/s
AUX_CRASHED = 6                      # 1.0 once a touchdown exceeded the crash speed
AUX_BATT_SOC = 7                     # battery state of charge, 0..1
AUX_BATT_VOLT = 8                    # battery terminal voltage under load, V
AUX_BATT_CURR = 9                    # battery current, A
AUX_BATT_USED_AH = 10                # charge drawn since start, Ah
AUX_BATT_ENERGY_WH = 11              # energy drawn since start, Wh
AUX_POWER_W = 12                     # electrical power drawn by the propulsion, W
AUX_TIME_S = 13                      # simulated time of the state, s
AUX_SUM_GX, AUX_SUM_GY, AUX_SUM_GZ = 14, 15, 16   # integral of body rate since the last IMU read, rad
AUX_SUM_FX, AUX_SUM_FY, AUX_SUM_FZ = 17, 18, 19   # integral of specific force since then, m/s
AUX_SUM_T = 20                       # time those integrals cover, s
AUX_STEER_RATE = 21                  # yaw rate the steered wheels impose while rolling, rad/s (wheel mode)
N_AUX = 22

# --- vehicle parameter array, slots common to every vehicle kind --------------
P_MASS = 0              # kg
P_J = 1                 # 9 slots: inertia tensor row-major, kg m^2
P_JINV = 10             # 9 slots: its inverse
P_GROUND_D = 19         # NED down coordinate of the CG when resting on the ground, m
P_CRASH_SPEED = 20      # touchdown speed (down) above which it is a crash, m/s
P_CRASH_TILT = 21       # tilt at touchdown above which it is a crash, rad
P_GROUND_MODE = 22      # 0: skid (multirotor, comes to rest), 1: wheels (rolls along body x)
P_COMMON = 23           # first kind-specific slot
