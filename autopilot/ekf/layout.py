"""The filter's workspace: one numba record holding everything the EKF kernels read and
write, so a kernel takes one argument and reads like the filter (``e.vel[0]``,
``e.P[E_V, E_V]``).

Nominal states (EKF3's, in SI units; biases as rates, not per-step deltas):

====== ===== ==========================================================
q      4     attitude, body FRD -> NED, scalar first
vel    3     velocity NED, m/s
pos    3     position NED from the EKF origin, m (down from the height datum)
bg     3     gyro bias, rad/s (body)
ba     3     accelerometer bias, m/s^2 (body)
mag_e  3     earth magnetic field NED, gauss
mag_b  3     body magnetic field bias (hard iron), gauss
wind   2     wind velocity N, E, m/s (the air moves towards)
====== ===== ==========================================================

The covariance ``P`` is over the 23 error states (PX4 EKF2's and Sola's formulation):
``E_TH`` the attitude error as a rotation vector in body axes (true = q x exp(dtheta)),
then the additive errors of the other states in the order above.

The filter runs on a delayed time horizon (EKF3): IMU data down-sampled to
``EKF_TARGET_DT_S`` go into the ring ``imu``; the filter predicts with the oldest entry
and fuses the measurements (rings ``gps``, ``baro``, ``mag``, ``tas``) stamped at or
before that time; the output predictor (fields ``oq``, ``ovel``, ``opos`` and the ring
``out``) carries the solution to the present at every IMU sample.
"""
from __future__ import annotations

import numpy as np

import skyloop  # noqa: F401  (refreshes stale cached kernels before any compiles)

# error-state indices ---------------------------------------------------------------------
E_TH, E_V, E_P, E_BG, E_BA, E_ME, E_MB, E_W = 0, 3, 6, 9, 12, 15, 18, 21
N_E = 23

# sizes -------------------------------------------------------------------------------------
N_IMU = 48            # down-sampled IMU ring: 0.6 s at the 12.5 ms filter step
N_GPS = 8             # 0.8 s of 10 Hz fixes
N_BARO = 24
N_MAG = 24
N_TAS = 24
N_H = 12              # most non-zero entries of one measurement's Jacobian row
EKF_TARGET_DT_S = 0.012          # EKF3's EKF_TARGET_DT: the filter step, ~80 Hz
MAX_DELAY_S = 0.5                # the longest sensor lag the buffers hold

# inhibit masks over the error states (bit i = state i is not corrected)
MASK_GBIAS = 0b111 << E_BG
MASK_ABIAS = 0b111 << E_BA
MASK_MAG = 0b111111 << E_ME
MASK_WIND = 0b11 << E_W
MASK_ALL = (1 << N_E) - 1

# aiding modes (EKF3's PV_AidingMode)
AID_ABSOLUTE, AID_NONE, AID_RELATIVE = 0, 1, 2

# event bits, raised by the kernels and cleared by the Python side (autopilot.ekf.status)
EV_TILT_ALIGNED = 1 << 0
EV_YAW_ALIGNED = 1 << 1
EV_USING_GPS = 1 << 2
EV_POS_RESET = 1 << 3
EV_VEL_RESET = 1 << 4
EV_HGT_RESET = 1 << 5
EV_YAW_RESET = 1 << 6
EV_STOPPED_AIDING = 1 << 7
EV_MAG_3D = 1 << 8
EV_BAD_INPUT = 1 << 9
EV_GPS_GLITCH = 1 << 10
EV_FILTER_RESET = 1 << 11
EV_WIND_START = 1 << 12
EV_INITIALISED = 1 << 13

# fault bits (sticky until the next good sample of that sensor)
FAULT_IMU, FAULT_GPS, FAULT_BARO, FAULT_MAG, FAULT_TAS, FAULT_STATE = 1, 2, 4, 8, 16, 32

# health flags (e.flags): MAVLink EKF_STATUS_FLAGS values (the autopilot speaks no MAVLink,
# so they are defined here), plus the filter's own "healthy" bit above them
FLAG_ATTITUDE, FLAG_VEL_HORIZ, FLAG_VEL_VERT = 1, 2, 4
FLAG_POS_HORIZ_REL, FLAG_POS_HORIZ_ABS, FLAG_POS_VERT_ABS, FLAG_POS_VERT_AGL = 8, 16, 32, 64
FLAG_CONST_POS_MODE, FLAG_PRED_POS_HORIZ_REL, FLAG_PRED_POS_HORIZ_ABS = 128, 256, 512
FLAG_UNINITIALIZED, FLAG_GPS_GLITCHING = 1024, 32768
FLAG_HEALTHY = 1 << 16
MAVLINK_FLAGS_MASK = FLAG_HEALTHY - 1

# GPS ring columns: measurement time, pos NED, vel NED, horizontal/vertical/speed accuracy
G_T, G_POS, G_VEL, G_HACC, G_VACC, G_SACC = 0, 1, 4, 7, 8, 9
N_GPS_COL = 10

EKF_DTYPE = np.dtype([
    # nominal states
    ("q", np.float64, (4,)), ("vel", np.float64, (3,)), ("pos", np.float64, (3,)),
    ("bg", np.float64, (3,)), ("ba", np.float64, (3,)), ("mag_e", np.float64, (3,)),
    ("mag_b", np.float64, (3,)), ("wind", np.float64, (2,)),
    ("P", np.float64, (N_E, N_E)),
    # down-sampler: delta angle/velocity accumulated since the last filter step (the
    # velocity rotated into the attitude at the start of the accumulation)
    ("acc_q", np.float64, (4,)), ("acc_dv", np.float64, (3,)), ("acc_dt", np.float64),
    # down-sampled IMU ring: [t_end, dA(3), dV(3), dt], head = next slot to write
    ("imu", np.float64, (N_IMU, 8)), ("imu_head", np.int64), ("imu_count", np.int64),
    ("delay_steps", np.int64),
    # output predictor: present-time solution and its ring (aligned with imu)
    ("oq", np.float64, (4,)), ("ovel", np.float64, (3,)), ("opos", np.float64, (3,)),
    ("out", np.float64, (N_IMU, 10)), ("da_corr", np.float64, (3,)),
    ("vel_int", np.float64, (3,)), ("pos_int", np.float64, (3,)),
    # measurement rings (t < 0: empty)
    ("gps", np.float64, (N_GPS, N_GPS_COL)), ("baro", np.float64, (N_BARO, 2)),
    ("mag", np.float64, (N_MAG, 4)), ("tas", np.float64, (N_TAS, 2)),
    # clocks, s (simulation time of the autopilot's samples)
    ("t_now", np.float64), ("t_filter", np.float64), ("imu_dt", np.float64),
    ("dt_ekf", np.float64),
    # status
    ("initialised", np.int64), ("tilt_aligned", np.int64), ("yaw_aligned", np.int64),
    ("aiding", np.int64), ("gps_origin", np.int64), ("in_flight", np.int64),
    ("mag_3d", np.int64), ("wind_active", np.int64), ("use_drag", np.int64),
    ("align_n", np.int64), ("align_mag", np.int64), ("init_t", np.float64), ("align_f", np.float64, (3,)), ("align_m", np.float64, (3,)),
    ("decl", np.float64), ("hgt_ref", np.float64), ("hgt_ref_set", np.int64),
    ("last_gps_rx_t", np.float64), ("last_pos_pass_t", np.float64),
    ("last_vel_pass_t", np.float64), ("last_hgt_pass_t", np.float64),
    ("last_mag_pass_t", np.float64), ("last_tas_pass_t", np.float64),
    ("last_baro_rx_t", np.float64), ("last_mag_rx_t", np.float64), ("last_tas_rx_t", np.float64),
    ("aid_start_t", np.float64), ("last_known_pos", np.float64, (2,)), ("tilt_var", np.float64),
    ("gps_glitching", np.int64), ("armed", np.int64), ("on_ground", np.int64),
    ("pos_d_takeoff", np.float64), ("t_took_off", np.float64), ("final_yaw_init", np.int64),
    ("bias_learned", np.int64), ("inhibit", np.int64), ("pos_timeout", np.int64),
    ("vel_timeout", np.int64), ("hgt_timeout", np.int64), ("last_const_pos_t", np.float64),
    ("last_mag_fuse_t", np.float64), ("acc_nav", np.float64, (3,)), ("acc_nav_mag", np.float64),
    ("last_innov_pass_t", np.float64), ("last_innov_high_t", np.float64),
    ("innov_good", np.int64), ("hgt_innov_filt", np.float64), ("gps_good", np.int64),
    ("acc_dt_rate", np.float64), ("rate_b", np.float64, (3,)), ("fly_forward", np.int64),
    # innovations, their variances and test ratios (innov^2 / (gate^2 var))
    ("innov_vel", np.float64, (3,)), ("innov_pos", np.float64, (2,)), ("innov_hgt", np.float64),
    ("innov_mag", np.float64, (3,)), ("innov_yaw", np.float64), ("innov_tas", np.float64),
    ("innov_beta", np.float64), ("innov_drag", np.float64, (2,)),
    ("var_vel", np.float64, (3,)), ("var_pos", np.float64, (2,)), ("var_hgt", np.float64),
    ("var_mag", np.float64, (3,)), ("var_yaw", np.float64), ("var_tas", np.float64),
    ("vel_tr", np.float64), ("pos_tr", np.float64), ("hgt_tr", np.float64),
    ("mag_tr", np.float64, (3,)), ("yaw_tr", np.float64), ("tas_tr", np.float64),
    ("beta_tr", np.float64), ("drag_tr", np.float64),
    # resets, as EKF3 reports them to the controllers (delta and a counter)
    ("reset_pos_ne", np.float64, (2,)), ("reset_pos_d", np.float64),
    ("reset_vel_ne", np.float64, (2,)), ("reset_yaw", np.float64),
    ("n_reset_pos", np.int64), ("n_reset_hgt", np.int64), ("n_reset_yaw", np.int64),
    ("n_reset_vel", np.int64),
    ("events", np.int64), ("faults", np.int64), ("flags", np.int64),
    ("n_predict", np.int64), ("n_fused", np.int64), ("n_rejected", np.int64),
    # scratch space of the kernels (no allocation in the loop)
    ("work_b", np.float64, (9, N_E)), ("work_bt", np.float64, (N_E, 9)),
    ("work_c", np.float64, (9, 9)), ("q_var", np.float64, (N_E,)),
    ("ph", np.float64, (N_E,)), ("h_idx", np.int64, (N_H,)), ("h_val", np.float64, (N_H,)),
], align=True)


def new_workspace() -> np.ndarray:
    """A zeroed one-element EKF record array (pass it to the kernels; ``w[0]`` inside)."""
    return np.zeros(1, dtype=EKF_DTYPE)
