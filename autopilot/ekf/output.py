"""The output predictor (EKF3's ``calcOutputStates``): the filter's solution brought from
its delayed horizon to the present for the controllers.

Every IMU sample the output states (attitude, velocity, position) are propagated with
the bias-corrected IMU data plus a small attitude correction.  At every filter step the
output state stored for the horizon's time is compared with the filter's: the attitude
difference becomes the correction rate applied over the following samples (gain
``0.5 / delay``), and velocity and position differences drive a PI correction with time
constant EK3_TAU_OUTPUT added to every stored output state, so the present solution
converges on the filter's without the jumps a fusion step makes.

The attitude difference is taken, and its correction applied, in the earth frame
(``q_filter (x) q_output^-1``, left-multiplied onto the output): an error measured at the
horizon and applied as a body-frame rate now would point the wrong way by the rotation
between the two times -- 64 deg for a hexa spinning at 5 rad/s over a 0.225 s horizon,
which let the output walk 5 deg from the filter within 30 s.  (EKF3 takes the
difference in the earth frame and adds it to the body-frame delta angle, which is the
same for a vehicle that does not spin.)
"""
from __future__ import annotations

from numba import njit

from autopilot.ekf.layout import N_IMU
from autopilot.ekf.predict import GRAVITY
from autopilot.ekf.quat import dcm, qexp, qlog, qmul, qnorm

TAU_MIN_S, TAU_MAX_S = 0.1, 0.5       # EKF3: constrain(0.01 tau_output, 0.1, 0.5)


@njit(cache=True)
def output_reset_nb(e) -> None:
    """Output states = filter states (at start and after resets), corrections zero."""
    for i in range(4):
        e.oq[i] = e.q[i]
    for i in range(3):
        e.ovel[i] = e.vel[i]
        e.opos[i] = e.pos[i]
        e.da_corr[i] = 0.0
        e.vel_int[i] = 0.0
        e.pos_int[i] = 0.0
    for k in range(N_IMU):
        for i in range(4):
            e.out[k, i] = e.q[i]
        for i in range(3):
            e.out[k, 4 + i] = e.vel[i]
            e.out[k, 7 + i] = e.pos[i]


@njit(cache=True)
def output_predict_nb(e, gx: float, gy: float, gz: float, ax: float, ay: float, az: float,
                      dt: float) -> None:
    """Propagate the present-time output states by one IMU sample (rates rad/s, specific
    force m/s^2, body)."""
    dax, day, daz = (gx - e.bg[0]) * dt, (gy - e.bg[1]) * dt, (gz - e.bg[2]) * dt
    dvx, dvy, dvz = (ax - e.ba[0]) * dt, (ay - e.ba[1]) * dt, (az - e.ba[2]) * dt
    d = qexp(dax, day, daz)
    q = qmul(e.oq[0], e.oq[1], e.oq[2], e.oq[3], d[0], d[1], d[2], d[3])
    c = qexp(e.da_corr[0], e.da_corr[1], e.da_corr[2])       # earth-frame correction
    q = qnorm(*qmul(c[0], c[1], c[2], c[3], q[0], q[1], q[2], q[3]))
    e.oq[0], e.oq[1], e.oq[2], e.oq[3] = q
    r = dcm(q[0], q[1], q[2], q[3])
    v0, v1, v2 = e.ovel[0], e.ovel[1], e.ovel[2]
    e.ovel[0] += r[0] * dvx + r[1] * dvy + r[2] * dvz
    e.ovel[1] += r[3] * dvx + r[4] * dvy + r[5] * dvz
    e.ovel[2] += r[6] * dvx + r[7] * dvy + r[8] * dvz + GRAVITY * dt
    e.opos[0] += 0.5 * (v0 + e.ovel[0]) * dt
    e.opos[1] += 0.5 * (v1 + e.ovel[1]) * dt
    e.opos[2] += 0.5 * (v2 + e.ovel[2]) * dt


@njit(cache=True)
def output_store_nb(e, k: int) -> None:
    """Store the present output state with the IMU ring entry ``k`` just pushed."""
    for i in range(4):
        e.out[k, i] = e.oq[i]
    for i in range(3):
        e.out[k, 4 + i] = e.ovel[i]
        e.out[k, 7 + i] = e.opos[i]


@njit(cache=True)
def output_correct_nb(e, k_delayed: int, k_newest: int, tau_output_cs: float) -> None:
    """Compare the filter with the output state stored for its time and set the
    corrections (see the module docstring)."""
    o = e.out[k_delayed]
    # attitude: the earth-frame rotation from the output to the filter, q (x) o^-1
    dq = qmul(e.q[0], e.q[1], e.q[2], e.q[3], o[0], -o[1], -o[2], -o[3])
    err = qlog(dq[0], dq[1], dq[2], dq[3])
    delay = max(e.imu[k_newest, 0] - e.imu[k_delayed, 0], e.imu_dt)
    gain = 0.5 / delay * e.imu_dt
    for i in range(3):
        e.da_corr[i] = err[i] * gain
    tau = min(max(0.01 * tau_output_cs, TAU_MIN_S), TAU_MAX_S)
    kp = e.dt_ekf / max(tau, e.dt_ekf)
    for i in range(3):
        ve = e.vel[i] - o[4 + i]
        pe = e.pos[i] - o[7 + i]
        e.vel_int[i] += ve
        e.pos_int[i] += pe
        vc = ve * kp + e.vel_int[i] * kp * kp * 0.1
        pc = pe * kp + e.pos_int[i] * kp * kp * 0.1
        for j in range(N_IMU):
            e.out[j, 4 + i] += vc
            e.out[j, 7 + i] += pc
        e.ovel[i] = e.out[k_newest, 4 + i]
        e.opos[i] = e.out[k_newest, 7 + i]
