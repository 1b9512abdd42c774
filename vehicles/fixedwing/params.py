"""Slot layout of the fixed-wing parameter array and engine table (after P_COMMON).

The kernels read the packed spec from flat arrays; every slot is named here once.
Coefficient slots follow :data:`vehicles.fixedwing.spec.COEFFICIENT_NAMES` (checked at
import, so the two lists cannot drift apart).
"""
from __future__ import annotations

from vehicles.fixedwing.spec import COEFFICIENT_NAMES
from vehicles.layout import N_RIGID, P_COMMON

# --- extra states after the 13 rigid-body ones -----------------------------------
X_DE, X_DA, X_DR, X_ENG = N_RIGID, N_RIGID + 1, N_RIGID + 2, N_RIGID + 3
N_STATES = N_RIGID + 4
# --- inputs -------------------------------------------------------------------------
U_DE, U_DA, U_DR, U_THR = 0, 1, 2, 3
N_INPUTS = 4

# --- parameter slots -------------------------------------------------------------------
FP_S = P_COMMON                 # wing area, m^2
FP_CBAR = P_COMMON + 1          # mean aerodynamic chord, m
FP_B = P_COMMON + 2             # span, m
FP_VREF = P_COMMON + 3          # reference speed of the u-derivatives, m/s
FP_ALPHA_REF = P_COMMON + 4     # reference angle of attack (CmTa), rad
FP_STAB_AXES = P_COMMON + 5     # 1: lateral derivatives in stability axes, 0: body axes
FP_STALL_A0 = P_COMMON + 6      # stall angle of attack, rad
FP_STALL_M = P_COMMON + 7       # stall blend rate, 1/rad
FP_SURF = P_COMMON + 8          # 3 x (limit rad, rate rad/s, tau s): elevator, aileron, rudder
FP_ENG_KIND = P_COMMON + 17     # 0 jet, 1 electric propeller
FP_ENG_TAU = P_COMMON + 18      # engine / ESC lag, s
FP_JET_T0 = P_COMMON + 19       # total static sea-level thrust of all engines, N
FP_JET_KRHO = P_COMMON + 20     # density exponent
FP_JET_KV = P_COMMON + 21       # speed exponent
FP_PROP_D = P_COMMON + 22       # propeller diameter, m
FP_PROP_KV = P_COMMON + 23      # back-emf constant, V s/rad
FP_PROP_KQ = P_COMMON + 24      # torque constant, N m/A
FP_PROP_R = P_COMMON + 25       # motor resistance, ohm
FP_PROP_I0 = P_COMMON + 26      # no-load current, A
FP_PROP_CT = P_COMMON + 27      # 3: CT0, CT1, CT2
FP_PROP_CQ = P_COMMON + 30      # 3: CQ0, CQ1, CQ2
FP_PROP_SPIN = P_COMMON + 33    # +1 clockwise seen from behind
FP_ROLL_MU = P_COMMON + 34      # rolling friction coefficient
FP_BRAKE_MU = P_COMMON + 35     # added friction coefficient at full brake
FP_BRAKE = P_COMMON + 36        # the brake command now, 0..1 (run-time state, set by the host)
FP_STEER_MAX = P_COMMON + 37    # nose-wheel deflection at full rudder, rad (0: no steering)
FP_WHEELBASE = P_COMMON + 38    # distance from the main gear to the steered wheel, m
FP_LAUNCH = P_COMMON + 39       # launcher acceleration now along body x, m/s^2 (run-time state, set by the host)
FP_MAIN_GEAR = P_COMMON + 40    # main gear behind the CG, m (0: no pivot moment)
FP_COEF = P_COMMON + 41         # the aerodynamic coefficients
N_COEF = len(COEFFICIENT_NAMES)
N_PARAMS = FP_COEF + N_COEF

# coefficient offsets from FP_COEF
(K_CL0, K_CLA, K_CLAD, K_CLQ, K_CLU, K_CLDE,
 K_CD0, K_CDA, K_CDQ, K_CDU, K_CDDE, K_CDK,
 K_CM0, K_CMA, K_CMAD, K_CMQ, K_CMU, K_CMDE, K_CMTU, K_CMTA,
 K_CYB, K_CYP, K_CYR, K_CYDA, K_CYDR,
 K_CLB, K_CLP, K_CLR, K_CLDA, K_CLDR,
 K_CNB, K_CNP, K_CNR, K_CNDA, K_CNDR, K_CNTB) = range(36)
if N_COEF != 36:
    raise ImportError(f"fixed-wing coefficient slots: layout has 36, spec lists {N_COEF}")

# --- engine table columns --------------------------------------------------------
E_X, E_Y, E_Z, E_FAIL = 0, 1, 2, 3
N_ECOL = 4
