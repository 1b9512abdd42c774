"""Reading the state estimate out of the fast loop's state array (whoever wrote it: the
navigation filter, or the simulator's truth with AHRS_EKF_TYPE = 10)."""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from autopilot.layout import S_Q

GRAVITY = 9.80665


@njit(cache=True)
def euler_of_nb(st: np.ndarray) -> tuple:
    """(roll, pitch, yaw) of the attitude estimate, rad (3-2-1)."""
    w, x, y, z = st[S_Q], st[S_Q + 1], st[S_Q + 2], st[S_Q + 3]
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    s = max(-1.0, min(1.0, 2.0 * (w * y - x * z)))
    return roll, math.asin(s), math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
