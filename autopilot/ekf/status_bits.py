"""The filter's health in the form ArduPilot reports it: EKF3's ``healthy()`` and the
``nav_filter_status`` flags (``updateFilterStatus``), computed in the kernel after every
sample into ``e.flags`` (MAVLink EKF_STATUS_FLAGS values plus ``FLAG_HEALTHY``)."""
from __future__ import annotations

from numba import njit

from autopilot.ekf.layout import (AID_ABSOLUTE, AID_NONE, FAULT_IMU, FAULT_STATE, FLAG_ATTITUDE,
                                  FLAG_CONST_POS_MODE, FLAG_GPS_GLITCHING, FLAG_HEALTHY,
                                  FLAG_POS_HORIZ_ABS, FLAG_POS_HORIZ_REL, FLAG_POS_VERT_ABS,
                                  FLAG_PRED_POS_HORIZ_ABS, FLAG_PRED_POS_HORIZ_REL,
                                  FLAG_UNINITIALIZED, FLAG_VEL_HORIZ, FLAG_VEL_VERT)

SETTLE_S = 1.0                 # EKF3: a second to settle before the filter counts as healthy
STATIC_INNOV_MAX = 1.0         # m: on the ground without aiding, innovations must stay below


@njit(cache=True)
def healthy_nb(e) -> bool:
    """EKF3 ``healthy()``: no fault, not all three test ratios above one, settled, and
    static innovations small while waiting on the ground without aiding."""
    if not e.initialised or e.faults & (FAULT_IMU | FAULT_STATE):
        return False
    if e.vel_tr > 1.0 and e.pos_tr > 1.0 and e.hgt_tr > 1.0:
        return False
    if e.t_now - e.init_t < SETTLE_S:
        return False
    if e.on_ground and e.aiding == AID_NONE:
        h2 = e.innov_pos[0] ** 2 + e.innov_pos[1] ** 2
        if h2 > STATIC_INNOV_MAX ** 2 or abs(e.hgt_innov_filt) > STATIC_INNOV_MAX:
            return False
    return True


@njit(cache=True)
def compute_flags_nb(e) -> None:
    flags = 0
    healthy = healthy_nb(e)
    good = healthy and e.tilt_aligned and e.yaw_aligned
    normal_gps_nav = e.aiding == AID_ABSOLUTE and not e.pos_timeout
    horiz_ref = not (e.vel_timeout and e.pos_timeout)
    vert_ref = (e.aiding == AID_ABSOLUTE and not e.vel_timeout) or not e.hgt_timeout
    if good:
        flags |= FLAG_ATTITUDE
        if horiz_ref:
            flags |= FLAG_VEL_HORIZ
        if vert_ref:
            flags |= FLAG_VEL_VERT
        if normal_gps_nav:
            flags |= FLAG_POS_HORIZ_REL | FLAG_POS_HORIZ_ABS
            flags |= FLAG_PRED_POS_HORIZ_REL | FLAG_PRED_POS_HORIZ_ABS
        if not e.hgt_timeout:
            flags |= FLAG_POS_VERT_ABS
        if e.aiding == AID_NONE:
            flags |= FLAG_CONST_POS_MODE
    if e.gps_glitching and e.aiding == AID_ABSOLUTE:
        flags |= FLAG_GPS_GLITCHING
    if not healthy:
        flags |= FLAG_UNINITIALIZED          # EKF3: 'initalized' is in effect healthy()
    else:
        flags |= FLAG_HEALTHY
    e.flags = flags
