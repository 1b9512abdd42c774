"""Waypoint navigation: a target that moves along straight legs with speed and
acceleration limits (trapezoidal speed profile), for the position controller to follow.

The target's position, velocity and acceleration are handed to the fast loop as
setpoints with feed-forward, so the vehicle tracks a smooth trajectory instead of
chasing a step.  At a pass-through waypoint the corner is rounded by a circular arc
(:func:`corner`) flown at the speed the acceleration limit allows: the incoming leg ends
at that speed where the arc begins and the outgoing leg starts from it where the arc
ends, so velocity stays continuous (smooth cornering).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

BRAKE_PLAN = 0.7           # fraction of the acceleration limit the braking plan uses
SPEED_GAIN = 4.0           # 1/s: how hard the target's speed follows the braking curve
CORNER_ACCEL = 0.5         # fraction of it an arc's centripetal acceleration uses (margin
                           # for the vehicle's lag entering and leaving the arc)


@dataclass
class Leg:
    """A straight leg from ``origin`` to ``dest`` (NED, m)."""

    origin: np.ndarray
    dest: np.ndarray
    speed_xy_m_s: float
    speed_up_m_s: float
    speed_dn_m_s: float
    accel_m_s2: float
    end_speed_m_s: float = 0.0
    start_speed_m_s: float = 0.0
    jerk_m_s3: float = 2.0

    def __post_init__(self) -> None:
        self.origin = np.asarray(self.origin, dtype=float)
        self.dest = np.asarray(self.dest, dtype=float)
        delta = self.dest - self.origin
        self.length_m = float(np.linalg.norm(delta))
        self.direction = delta / self.length_m if self.length_m > 1e-9 else np.zeros(3)
        self.s_m = 0.0
        self.v_m_s = min(self.start_speed_m_s, self.max_speed_m_s)
        self.a_m_s2 = 0.0
        self.pace = 1.0          # time scaling of the target's progress (mode's track_scaler)

    @property
    def max_speed_m_s(self) -> float:
        """Largest along-track speed that respects the horizontal and vertical limits."""
        d = self.direction
        limits = []
        h = math.hypot(d[0], d[1])
        if h > 1e-9:
            limits.append(self.speed_xy_m_s / h)
        if d[2] < -1e-9:
            limits.append(self.speed_up_m_s / -d[2])
        elif d[2] > 1e-9:
            limits.append(self.speed_dn_m_s / d[2])
        return min(limits) if limits else 0.0

    @property
    def done(self) -> bool:
        return self.s_m >= self.length_m - 1e-6

    @property
    def remaining_m(self) -> float:
        return max(0.0, self.length_m - self.s_m)

    def step(self, dt: float) -> None:
        """Advance the target by ``dt`` seconds.

        The along-track speed follows the fastest profile that can still stop (or slow to
        the end speed) at the destination, with acceleration limited to ``accel_m_s2`` and
        its rate of change to ``jerk_m_s3`` (ArduPilot's WPNAV_ACCEL / WPNAV_JERK), so the
        feed-forward acceleration handed to the position controller is continuous.
        """
        if self.done:
            self.v_m_s = self.end_speed_m_s if self.end_speed_m_s > 0.0 else 0.0
            self.a_m_s2 = 0.0
            return
        a_max, jerk = self.accel_m_s2, self.jerk_m_s3
        v_end = min(self.end_speed_m_s, self.max_speed_m_s)
        v, acc = self.v_m_s, self.a_m_s2
        # brake (at BRAKE_PLAN of the limit: the vehicle lags its target) once the distance
        # needed -- ramping the acceleration down at the jerk limit, then constant
        # deceleration to the end speed -- reaches the distance left
        a_b = BRAKE_PLAN * a_max
        t1 = max(0.0, (acc + a_b) / jerk)
        d1 = v * t1 + 0.5 * acc * t1 * t1 - jerk * t1 ** 3 / 6.0
        v1 = max(0.0, v + acc * t1 - 0.5 * jerk * t1 * t1)
        d_stop = d1 + max(0.0, v1 * v1 - v_end * v_end) / (2.0 * a_b)
        if v > v_end and self.remaining_m <= d_stop:
            a_need = (v * v - v_end * v_end) / (2.0 * max(self.remaining_m, 1e-3))
            a_cmd = -min(a_max, max(a_b, a_need))
            if v - v_end < 0.5:
                a_cmd = -min(-a_cmd, (v - v_end) * SPEED_GAIN)
        else:
            a_cmd = max(-a_max, min(a_max, (self.max_speed_m_s - v) * SPEED_GAIN))
        da = jerk * dt
        a_new = max(self.a_m_s2 - da, min(self.a_m_s2 + da, a_cmd))
        v_new = max(0.0, self.v_m_s + a_new * dt)
        if v_new < 0.05 and self.remaining_m < 0.05 and v_end == 0.0:
            self.s_m, v_new, a_new = self.length_m, 0.0, 0.0      # arrived
        self.s_m = min(self.length_m, self.s_m + 0.5 * (self.v_m_s + v_new) * dt)
        if self.remaining_m < 1e-3 and v_end == 0.0:
            self.s_m, v_new, a_new = self.length_m, 0.0, 0.0
        self.a_m_s2 = a_new
        self.v_m_s = v_new

    def target(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(position, velocity, acceleration) of the target, NED."""
        d = self.direction
        return self.origin + d * self.s_m, d * self.v_m_s, d * self.a_m_s2

    def target_ne(self) -> tuple[float, float, float, float]:
        """(north, east, v_north, v_east) of the target: the horizontal part of
        :meth:`target` as floats (for the 50 Hz track scaler)."""
        d, o = self.direction, self.origin
        return (float(o[0] + d[0] * self.s_m), float(o[1] + d[1] * self.s_m),
                float(d[0] * self.v_m_s), float(d[1] * self.v_m_s))


@dataclass
class Arc:
    """A circular arc flown at constant speed, tangent to the legs before and after it."""

    origin: np.ndarray          # start point (on the incoming leg)
    dest: np.ndarray            # end point (on the outgoing leg)
    center: np.ndarray
    d1: np.ndarray              # unit tangent at the start
    normal: np.ndarray          # unit vector from the start point toward the centre
    radius_m: float
    sweep_rad: float
    speed_m_s: float

    def __post_init__(self) -> None:
        self.length_m = self.radius_m * self.sweep_rad
        self.s_m = 0.0
        self.pace = 1.0
        self.end_speed_m_s = self.speed_m_s
        self.v_m_s = self.speed_m_s

    @property
    def done(self) -> bool:
        return self.s_m >= self.length_m - 1e-9

    def step(self, dt: float) -> None:
        self.s_m = min(self.length_m, self.s_m + self.speed_m_s * dt)

    def target_ne(self) -> tuple[float, float, float, float]:
        """(north, east, v_north, v_east) of the target, floats (the 50 Hz track scaler)."""
        phi = self.s_m / self.radius_m
        c, sn = math.cos(phi), math.sin(phi)
        n, d, r, v = self.normal, self.d1, self.radius_m, self.speed_m_s
        return (float(self.center[0] + r * (d[0] * sn - n[0] * c)),
                float(self.center[1] + r * (d[1] * sn - n[1] * c)),
                float(v * (n[0] * sn + d[0] * c)), float(v * (n[1] * sn + d[1] * c)))

    def target(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        phi = self.s_m / self.radius_m
        c, s = math.cos(phi), math.sin(phi)
        pos = self.center + self.radius_m * (-self.normal * c + self.d1 * s)
        vel = self.speed_m_s * (self.normal * s + self.d1 * c)
        acc = self.speed_m_s ** 2 / self.radius_m * (self.normal * c - self.d1 * s)
        return pos, vel, acc


def corner(start: np.ndarray, waypoint: np.ndarray, nxt: np.ndarray, speed_m_s: float,
           accel_m_s2: float, radius_m: float) -> tuple[np.ndarray, Arc] | None:
    """Round the corner at ``waypoint`` between the legs start->waypoint->nxt.

    Returns (where the incoming leg should end, the arc) or None when the legs are
    (nearly) straight or reverse.  The arc passes within half the acceptance radius of the
    waypoint, uses at most half of either leg, and is flown at the speed whose centripetal
    acceleration equals ``accel_m_s2``.
    """
    a, b = waypoint - start, nxt - waypoint
    la, lb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    if la < 1e-3 or lb < 1e-3:
        return None
    d1, d2 = a / la, b / lb
    cos_t = float(np.clip(d1 @ d2, -1.0, 1.0))
    theta = math.acos(cos_t)
    if theta < 1e-3 or theta > math.radians(150.0):
        return None
    half = 0.5 * theta
    # cut distance r (1/cos(half) - 1) <= radius/2 ; tangent length r tan(half) <= half a leg
    r = 0.5 * radius_m / (1.0 / math.cos(half) - 1.0)
    r = min(r, 0.5 * min(la, lb) / math.tan(half), speed_m_s ** 2 / accel_m_s2)
    t = r * math.tan(half)
    normal = d2 - d1 * cos_t
    normal /= np.linalg.norm(normal)
    p_in = waypoint - d1 * t
    p_out = waypoint + d2 * t
    v = min(speed_m_s, math.sqrt(CORNER_ACCEL * accel_m_s2 * r))
    return p_in, Arc(p_in, p_out, p_in + normal * r, d1, normal, r, theta, v)


def corner_speed(leg_in: np.ndarray, leg_out: np.ndarray, speed_m_s: float, accel_m_s2: float,
                 radius_m: float) -> float:
    """Speed at which to pass a waypoint between two legs.

    Straight on: full speed; a reversal: zero.  In between, the speed at which the turn
    fits in the acceptance radius at the acceleration limit (v^2 / r <= a) scaled by how
    sharp the turn is.
    """
    a, b = np.asarray(leg_in, float), np.asarray(leg_out, float)
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    if na < 1e-6 or nb < 1e-6:
        return 0.0
    cos_turn = float(np.clip(a @ b / (na * nb), -1.0, 1.0))
    if cos_turn <= 0.0:
        return 0.0
    turn = math.acos(cos_turn)
    if turn < 1e-3:
        return speed_m_s
    # a turn through angle 'turn' cut inside the acceptance radius has a radius of about
    # radius / (1/cos(turn/2) - 1); v = sqrt(a r)
    r = radius_m / max(1e-3, 1.0 / math.cos(0.5 * turn) - 1.0)
    return min(speed_m_s, math.sqrt(accel_m_s2 * r))
