"""Motor mixing: collective thrust and roll/pitch/yaw torque demands -> motor commands.

Factors come from the frame's geometry (the allocation matrix the vehicle description
provides, rows Fz, L, M, N per newton of each rotor's thrust): the columns of its
pseudo-inverse give each motor's share of a pure roll, pitch, yaw and collective demand
(works for any frame: quad, hexa, the Y6 with its coaxial loss).  Roll/pitch/yaw factors
are normalised to a largest magnitude of 0.5 and the collective factors to a largest of
1, as ArduPilot's AP_MotorsMatrix does.

Saturation (ArduPilot's thrust/yaw priority): roll and pitch come first (scaled down only
if they alone exceed the motors' range); the collective is moved only as far as roll and
pitch need; yaw gets the headroom left around that collective.  The usable range of a
motor is MOT_SPIN_MIN..MOT_SPIN_MAX, so planned torque is torque delivered.  Thrust fractions map
to commands through the thrust curve ``T/Tmax = (1 - e) c + e c^2`` (MOT_THST_EXPO e) with
battery-voltage compensation (MOT_BAT_VOLT_MAX), floored at MOT_SPIN_MIN while flying.
Unlike ArduPilot, the curve is not offset to start at SPIN_MIN: the simulated ESCs are
linear in speed from zero, so the curve is exact for them with e = 1.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from autopilot.layout import (G_BAT_VOLT_MAX, G_SPIN_ARM, G_SPIN_MAX, G_SPIN_MIN, G_THST_EXPO,
                              S_HOVER_THR, S_LIM_RP, S_LIM_THR_HI, S_LIM_THR_LO, S_LIM_YAW,
                              S_MOT_LOST, S_MOTOR,
                              S_MOTOR_F, S_THR_OUT,
                              S_VOLT_F, SPOOL_GROUND_IDLE, SPOOL_SHUT_DOWN)

MIX_ROLL, MIX_PITCH, MIX_YAW, MIX_THROTTLE = 0, 1, 2, 3
MOTOR_OUT_YAW_WEIGHT = 0.0   # how hard the motor-out allocation avoids yaw torque (spin)
LOST_FILTER_S = 0.5      # filter on motor demands for lost-motor detection (ArduPilot's)
LOST_MIN_THRUST_SUM = 0.1  # ... which needs the filtered thrusts to sum above this (rpyt_sum > 0.1)


def mixer_factors(allocation: np.ndarray) -> np.ndarray:
    """(n, 4) factors [roll, pitch, yaw, throttle] from a 4 x n or 6 x n allocation matrix.

    A 6-row matrix is taken as (Fx, Fy, Fz, L, M, N); a 4-row one as (Fz, L, M, N).
    """
    a = np.asarray(allocation, dtype=float)
    if a.shape[0] == 6:
        a = a[2:6]
    if a.shape[0] != 4 or a.shape[1] < 4:
        raise ValueError(f"allocation: expected 4 or 6 rows and >= 4 motors, got {a.shape}")
    if np.linalg.matrix_rank(a) < 4:
        raise ValueError("allocation: the frame cannot control thrust, roll, pitch and yaw independently")
    pinv = np.linalg.pinv(a)            # n x 4: motor thrust per unit (Fz, L, M, N)
    out = np.zeros((a.shape[1], 4))
    for col, axis in ((1, MIX_ROLL), (2, MIX_PITCH), (3, MIX_YAW)):
        f = pinv[:, col]
        out[:, axis] = 0.5 * f / np.abs(f).max()
    thr = -pinv[:, 0]                   # thrust is up, Fz is down
    out[:, MIX_THROTTLE] = thr / np.abs(thr).max()
    return out


def mixer_table(allocation: np.ndarray) -> np.ndarray:
    """(n + 1, n, 4): the normal factors, then for each motor k the factors that fly the
    frame without motor k (zero row k), used once motor k is judged lost.

    A hexacopter with alternating spins cannot control yaw with a rotor out (Du, Quan and
    Cai, "Controllability analysis for multirotor helicopter rotor degradation and
    failure", J. Guidance 2015): the motor-out factors allocate collective, roll and pitch
    over the remaining motors (least squares, same wrench per unit demand as the normal
    mixer so the designed gains still hold) and leave yaw free.  Frames with fewer than six
    motors repeat the normal factors."""
    a = np.asarray(allocation, dtype=float)
    a = a[2:6] if a.shape[0] == 6 else a
    n = a.shape[1]
    normal = mixer_factors(a)
    out = np.repeat(normal[None, :, :], n + 1, axis=0)
    if n >= 6:
        per_unit = a @ normal                   # wrench (Fz, L, M, N) of each normal demand
        for k in range(n):
            keep = [i for i in range(n) if i != k]
            sub = a[0:3, keep]                  # Fz, L, M exactly; yaw left free but ...
            if np.linalg.matrix_rank(sub) < 3:
                continue
            yaw_row = a[3, keep] / np.abs(a[3, keep]).max()
            # ... weighted: least  |x|^2 + w (N x)^2, so the spin torque stays small
            w_inv = np.linalg.inv(np.eye(len(keep)) + MOTOR_OUT_YAW_WEIGHT * np.outer(yaw_row, yaw_row))
            gain = w_inv @ sub.T @ np.linalg.inv(sub @ w_inv @ sub.T)
            out[k + 1] = 0.0
            for axis in (MIX_ROLL, MIX_PITCH, MIX_THROTTLE):
                out[k + 1, keep, axis] = gain @ per_unit[0:3, axis]
    return out


@njit(cache=True)
def thrust_to_command_nb(thrust: float, expo: float) -> float:
    """Invert T = (1 - e) c + e c^2 for c in [0, 1]."""
    thrust = max(0.0, min(1.0, thrust))
    if expo <= 0.0:
        return thrust
    return ((expo - 1.0) + math.sqrt((1.0 - expo) ** 2 + 4.0 * expo * thrust)) / (2.0 * expo)


@njit(cache=True)
def _span_nb(mix: np.ndarray, roll: float, pitch: float, yaw: float, rp_scale: float,
             yaw_scale: float) -> tuple:
    """(lowest, highest) motor share of the torque demands at the given scales."""
    lo, hi = 1e9, -1e9
    for i in range(mix.shape[0]):
        v = rp_scale * (roll * mix[i, 0] + pitch * mix[i, 1]) + yaw_scale * yaw * mix[i, 2]
        lo = min(lo, v)
        hi = max(hi, v)
    return lo, hi


@njit(cache=True)
def _collective_range_nb(mix: np.ndarray, roll: float, pitch: float, rp_scale: float,
                         t_lo: float, t_hi: float, lost: int) -> tuple:
    """(lowest, highest) collective at which every motor (but a lost one) keeps its
    roll/pitch share inside its thrust range."""
    lo_thr, hi_thr = 0.0, 1.0
    for i in range(mix.shape[0]):
        f = mix[i, 3]
        if f > 1e-9 and i != lost:
            rp = rp_scale * (roll * mix[i, 0] + pitch * mix[i, 1])
            lo_thr = max(lo_thr, (t_lo - rp) / f)
            hi_thr = min(hi_thr, (t_hi - rp) / f)
    return lo_thr, hi_thr


@njit(cache=True)
def _detect_lost_motor_nb(st: np.ndarray, n: int, dt: float) -> None:
    """Lost-motor detection as ArduPilot's thrust boost does it
    (AP_MotorsMatrix::check_for_failed_motor): on frames of six or more motors, a motor
    whose filtered thrust demand is at least 1.5 times the average is taken as lost.
    Beyond ArduPilot, the mixer then re-allocates over the remaining motors (the
    :func:`mixer_table` row without it) so roll, pitch and yaw stay independent; the
    verdict holds until the vehicle is back on the ground."""
    if st[S_MOT_LOST] >= 0.0:
        return
    alpha = dt / (dt + LOST_FILTER_S)
    top, top_i, total = -1.0, -1, 0.0
    for i in range(n):
        st[S_MOTOR_F + i] += alpha * (st[S_MOTOR + i] ** 2 - st[S_MOTOR_F + i])
        total += st[S_MOTOR_F + i]
        if st[S_MOTOR_F + i] > top:
            top, top_i = st[S_MOTOR_F + i], i
    if n < 6 or total <= LOST_MIN_THRUST_SUM:
        return
    if top * n / total >= 1.5:
        st[S_MOT_LOST] = top_i


@njit(cache=True)
def mix_nb(st: np.ndarray, g: np.ndarray, mix_all: np.ndarray, thrust: float, roll: float,
           pitch: float, yaw: float, spool: int, dt: float, thr_mix: float) -> None:
    """Write motor commands (0..1) into st[S_MOTOR:] and the saturation flags.

    ``mix_all`` is :func:`mixer_table`: row 0 normal, row k+1 without motor k.
    ``thr_mix`` is ArduPilot's throttle-vs-attitude mix: 1 lets the collective rise as far
    as roll and pitch need to fit above spin-min (attitude first); below 1 it may rise only
    to ``max(T, T (1 - mix) + hover mix)`` and roll/pitch are scaled down beyond that --
    while landing (MOT_THR_MIX_MIN), so a vehicle on the ground cannot lift itself to
    correct an attitude error."""
    lost = int(st[S_MOT_LOST]) if st[S_MOT_LOST] >= 0.0 else -1
    mix = mix_all[lost + 1]
    n = mix.shape[0]
    if spool == SPOOL_SHUT_DOWN or spool == SPOOL_GROUND_IDLE:
        level = 0.0 if spool == SPOOL_SHUT_DOWN else g[G_SPIN_ARM]
        for i in range(n):
            st[S_MOTOR + i] = level
        st[S_LIM_RP] = st[S_LIM_YAW] = st[S_LIM_THR_HI] = 0.0
        st[S_LIM_THR_LO] = 1.0
        st[S_THR_OUT] = 0.0
        st[S_MOT_LOST] = -1.0
        for i in range(n):          # the loss monitor's filter follows the idle output too
            st[S_MOTOR_F + i] = level * level
        return
    vmax = g[G_BAT_VOLT_MAX]
    volt = st[S_VOLT_F]
    expo = g[G_THST_EXPO]
    lift = 1.0
    if vmax > 0.0 and volt > 0.0:
        r = max(0.25, min(1.5, volt / vmax))
        lift = (1.0 - expo) * r + expo * r * r
    # the thrust range a motor really has, MOT_SPIN_MIN..MOT_SPIN_MAX: the mixer must not
    # count on thrust below spin-min, or the torque it plans is not delivered
    c_lo, c_hi = g[G_SPIN_MIN], g[G_SPIN_MAX]
    t_lo = ((1.0 - expo) * c_lo + expo * c_lo * c_lo) * lift
    t_hi = min(1.0, ((1.0 - expo) * c_hi + expo * c_hi * c_hi) * lift)
    span = t_hi - t_lo
    rp_lo, rp_hi = _span_nb(mix, roll, pitch, yaw, 1.0, 0.0)
    rp_scale = 1.0
    if rp_hi - rp_lo > span:
        rp_scale = span / (rp_hi - rp_lo)
    st[S_LIM_RP] = 1.0 if rp_scale < 1.0 else 0.0
    # collective: as demanded, moved only as far as roll/pitch need to fit
    thr = max(0.0, min(1.0, thrust))
    lo_thr, hi_thr = _collective_range_nb(mix, roll, pitch, rp_scale, t_lo, t_hi, lost)
    if thr_mix < 1.0 and lo_thr > thr:
        cap = max(thr, thr * (1.0 - thr_mix) + st[S_HOVER_THR] * thr_mix)
        if lo_thr > cap:
            # roll/pitch shrink to fit at the capped collective
            s_rp = 1.0
            for i in range(n):
                f = mix[i, 3]
                if f > 1e-9 and i != lost:
                    rp = rp_scale * (roll * mix[i, 0] + pitch * mix[i, 1])
                    if rp < 0.0 and cap * f + rp < t_lo:
                        s_rp = min(s_rp, max(0.0, (cap * f - t_lo) / -rp))
            rp_scale *= s_rp
            st[S_LIM_RP] = 1.0
            lo_thr, hi_thr = _collective_range_nb(mix, roll, pitch, rp_scale, t_lo, t_hi, lost)
    st[S_LIM_THR_HI] = 0.0
    st[S_LIM_THR_LO] = 0.0
    if thr > hi_thr:
        thr = hi_thr
        st[S_LIM_THR_HI] = 1.0
    if thr < lo_thr:
        thr = lo_thr
        st[S_LIM_THR_LO] = 1.0
    st[S_THR_OUT] = thr
    # yaw last: the largest share that keeps every motor (but a lost one) inside its
    # range, as ArduPilot's yaw_allowed.  A motor roll/pitch already hold at a limit
    # leaves no room for yaw in its direction: yawing the others anyway would clip it
    # and take the difference out of roll and pitch
    ys = 1.0
    for i in range(n):
        if i == lost:
            continue
        base = thr * mix[i, 3] + rp_scale * (roll * mix[i, 0] + pitch * mix[i, 1])
        y = yaw * mix[i, 2]
        if y > 1e-12:
            ys = min(ys, max(0.0, (t_hi - base) / y))
        elif y < -1e-12:
            ys = min(ys, max(0.0, (t_lo - base) / y))
    st[S_LIM_YAW] = 1.0 if ys < 1.0 else 0.0
    for i in range(n):
        t = thr * mix[i, 3] + rp_scale * (roll * mix[i, 0] + pitch * mix[i, 1]) + ys * yaw * mix[i, 2]
        c = thrust_to_command_nb(t / lift, expo)
        st[S_MOTOR + i] = max(g[G_SPIN_MIN], min(g[G_SPIN_MAX], c))
    _detect_lost_motor_nb(st, n, dt)
