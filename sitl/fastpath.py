"""The lockstep hot path: one compiled call per autopilot tick.

A tick is: the physics steps up to the tick (RK4, wind, battery, ground), the IMU
sample averaged over them, and the autopilot's 400 Hz fast loop (estimator, cascade,
mixer) whose motor commands drive the next steps.  Done as separate Python calls this
costs ~25 us per tick in glue; fused here into one kernel it is a single dispatch.

The kernel calls the very functions the Python path calls, in the same order, so both
paths give bit-identical states (tests/sitl/test_fastpath.py checks it).  Ticks on
which a slower sensor (baro, magnetometer, GPS, battery monitor) delivers, or the
autopilot runs on truth, use the split path: :func:`physics_imu_nb` first, then the
Python sensor models, then the autopilot's own tick.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from autopilot.copter.fastloop import fast_loop_nb
from autopilot.layout import M_DT, M_FLAGS, M_IMU, S_MOTOR
from vehicles.atmosphere import isa_nb
from vehicles.layout import ENV_RHO, X_PD
from vehicles.multirotor import multirotor_step_nb
from vehicles.sensors.imu import imu_sample_nb


@njit(cache=True)
def physics_imu_nb(x: np.ndarray, u: np.ndarray, env: np.ndarray, p: np.ndarray, rot: np.ndarray,
                   aux: np.ndarray, batt: np.ndarray, wind: np.ndarray, turb: np.ndarray,
                   work: np.ndarray, dt_s: float, n_steps: int, home_alt_m: float,
                   imu_spec: np.ndarray, imu_bias: np.ndarray, imu_noise: np.ndarray, imu_row: int,
                   tick_dt_s: float, imu_out: np.ndarray, ms: np.ndarray) -> None:
    """Physics for ``n_steps`` (air density at the current altitude, as
    ``Aircraft.step``), then the IMU sample into ``imu_out`` and the autopilot's sample
    slots ``ms[M_IMU:M_IMU+6]``, ``ms[M_DT]``."""
    if n_steps > 0:
        _, _, rho = isa_nb(home_alt_m - x[X_PD])
        env[ENV_RHO] = rho
        multirotor_step_nb(x, u, env, p, rot, aux, batt, wind, turb, work, dt_s, n_steps)
    imu_sample_nb(x, aux, imu_spec, imu_bias, imu_noise, imu_row, tick_dt_s, imu_out)
    for i in range(6):
        ms[M_IMU + i] = imu_out[i]
    ms[M_DT] = tick_dt_s


@njit(cache=True)
def tick_nb(x: np.ndarray, u: np.ndarray, env: np.ndarray, p: np.ndarray, rot: np.ndarray,
            aux: np.ndarray, batt: np.ndarray, wind: np.ndarray, turb: np.ndarray,
            work: np.ndarray, dt_s: float, n_steps: int, home_alt_m: float,
            imu_spec: np.ndarray, imu_bias: np.ndarray, imu_noise: np.ndarray, imu_row: int,
            tick_dt_s: float, imu_out: np.ndarray,
            st: np.ndarray, g: np.ndarray, sp: np.ndarray, ms: np.ndarray, ekf: np.ndarray,
            mix: np.ndarray) -> None:
    """A whole tick: :func:`physics_imu_nb`, the fast loop, and its motor commands into
    ``u`` (the autopilot's ``Autopilot.tick`` minus its Python bookkeeping)."""
    physics_imu_nb(x, u, env, p, rot, aux, batt, wind, turb, work, dt_s, n_steps, home_alt_m,
                   imu_spec, imu_bias, imu_noise, imu_row, tick_dt_s, imu_out, ms)
    fast_loop_nb(st, g, sp, ms, ekf, mix)
    ms[M_FLAGS] = 0.0
    for i in range(u.shape[0]):
        u[i] = st[S_MOTOR + i]
