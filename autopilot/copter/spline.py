"""Spline waypoints (NAV_SPLINE_WAYPOINT), as ArduPilot's AC_WPNav / SplineCurve shape
them: each leg is a cubic Hermite curve from its origin to its destination whose end
tangents come from the neighbouring waypoints, so the path passes *through* every
waypoint with a continuous direction (no corner cutting, no stop).

Tangents (AC_WPNav::set_spline_destination): at the origin, the previous spline leg's
end tangent (a smooth join), else the straight line to the destination; at the
destination, toward the waypoint after it -- from this leg's origin when that one is a
spline too, from the destination when a straight leg follows -- and zero (a stop) when
none follows.  As SplineCurve, tangents longer together than four times the leg are
scaled down, which keeps short legs from overshooting.

The target moves along the curve's arc length with a speed profile that respects the
horizontal/vertical speed limits, the acceleration along the path and the lateral
acceleration the curvature asks for (v^2 kappa), planned forward from the start speed and
backward from the end speed over a sampled curve.
"""
from __future__ import annotations

import math

import numpy as np

SAMPLES = 201                 # points of the sampled curve (arc length, curvature, speed limit)
TANGENT_LIMIT = 4.0           # SplineCurve: |t0| + |t1| <= 4 |dest - origin|
LATERAL_ACCEL = 0.5           # fraction of the acceleration limit the curvature may use
ALONG_ACCEL = 0.7             # fraction of it the along-path speed changes use (the vehicle lags)


def spline_tangents(origin, dest, origin_tangent, dest_tangent) -> tuple[np.ndarray, np.ndarray]:
    """The Hermite end tangents after SplineCurve's overshoot scaling."""
    t0, t1 = np.asarray(origin_tangent, float), np.asarray(dest_tangent, float)
    chord = float(np.linalg.norm(np.asarray(dest, float) - np.asarray(origin, float)))
    total = float(np.linalg.norm(t0) + np.linalg.norm(t1))
    if total > TANGENT_LIMIT * chord > 0.0:
        scale = TANGENT_LIMIT * chord / total
        t0, t1 = t0 * scale, t1 * scale
    return t0, t1


class SplineSegment:
    """One spline leg (NED m), flown at most at ``speed_xy``/``speed_up``/``speed_dn`` m/s
    with ``accel`` m/s/s, entered at ``start_speed`` and left at ``end_speed``."""

    def __init__(self, origin, dest, origin_tangent, dest_tangent, speed_xy: float, speed_up: float,
                 speed_dn: float, accel: float, start_speed: float = 0.0, end_speed: float = 0.0) -> None:
        self.origin = np.asarray(origin, float)
        self.dest = np.asarray(dest, float)
        self.t0, self.t1 = spline_tangents(self.origin, self.dest, origin_tangent, dest_tangent)
        self.accel = accel
        u = np.linspace(0.0, 1.0, SAMPLES)
        self._u = u
        pts, d1, d2 = self._eval(u)
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        self._s = np.concatenate([[0.0], np.cumsum(seg)])
        self.length_m = float(self._s[-1])
        speed = np.maximum(np.linalg.norm(d1, axis=1), 1e-9)
        self._dir = np.where(speed[:, None] > 1e-6, d1 / speed[:, None], self._chord_dir())
        curvature = np.linalg.norm(np.cross(d1, d2), axis=1) / speed ** 3
        curvature[speed < 1e-6] = 0.0
        self._kappa = curvature
        v_lim = np.minimum(self._direction_limits(speed_xy, speed_up, speed_dn),
                           np.sqrt(LATERAL_ACCEL * accel / np.maximum(curvature, 1e-9)))
        self.start_limit_m_s = float(v_lim[0])
        self.end_limit_m_s = float(v_lim[-1])
        self.end_speed_m_s = min(end_speed, float(v_lim[-1]))
        self._v = self._profile(v_lim, min(start_speed, float(v_lim[0])), self.end_speed_m_s)
        self.s_m = 0.0
        self.v_m_s = min(start_speed, float(self._v[0]))
        self.a_m_s2 = 0.0
        self.pace = 1.0

    # -- geometry --------------------------------------------------------------------------
    def _eval(self, u: np.ndarray):
        """Points, first and second derivatives (per unit u) of the Hermite curve."""
        p0, p1, m0, m1 = self.origin, self.dest, self.t0, self.t1
        u = u[:, None]
        u2, u3 = u * u, u * u * u
        pts = ((2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * p1
               + (u3 - u2) * m1)
        d1 = (6 * u2 - 6 * u) * p0 + (3 * u2 - 4 * u + 1) * m0 + (-6 * u2 + 6 * u) * p1 + (3 * u2 - 2 * u) * m1
        d2 = (12 * u - 6) * p0 + (6 * u - 4) * m0 + (-12 * u + 6) * p1 + (6 * u - 2) * m1
        return pts, d1, d2

    def _chord_dir(self) -> np.ndarray:
        chord = self.dest - self.origin
        n = np.linalg.norm(chord)
        return chord / n if n > 1e-9 else np.array([1.0, 0.0, 0.0])

    def _direction_limits(self, speed_xy: float, speed_up: float, speed_dn: float) -> np.ndarray:
        d = self._dir
        h = np.hypot(d[:, 0], d[:, 1])
        lim = np.where(h > 1e-9, speed_xy / np.maximum(h, 1e-9), np.inf)
        lim = np.minimum(lim, np.where(d[:, 2] < -1e-9, speed_up / np.maximum(-d[:, 2], 1e-9), np.inf))
        lim = np.minimum(lim, np.where(d[:, 2] > 1e-9, speed_dn / np.maximum(d[:, 2], 1e-9), np.inf))
        return lim

    def _profile(self, v_lim: np.ndarray, v_start: float, v_end: float) -> np.ndarray:
        """Fastest speed at each sample reachable from v_start and able to slow to v_end."""
        a = ALONG_ACCEL * self.accel
        ds = np.diff(self._s)
        v = v_lim.copy()
        v[0] = min(v[0], v_start)
        for i in range(len(ds)):
            v[i + 1] = min(v[i + 1], math.sqrt(v[i] ** 2 + 2 * a * ds[i]))
        v[-1] = min(v[-1], v_end)
        for i in range(len(ds) - 1, -1, -1):
            v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2 * a * ds[i]))
        return v

    # -- flying ----------------------------------------------------------------------------
    @property
    def done(self) -> bool:
        return self.s_m >= self.length_m - 1e-6

    def step(self, dt: float) -> None:
        if self.done:
            self.v_m_s, self.a_m_s2 = self.end_speed_m_s, 0.0
            return
        a = ALONG_ACCEL * self.accel
        v = self.v_m_s
        sample = self.length_m / (SAMPLES - 1)
        # the limit a little ahead: from rest the profile's first sample is the one allowed
        limit = float(np.interp(min(self.length_m, self.s_m + max(v * dt, sample)), self._s, self._v))
        v_new = max(0.0, min(v + a * dt, limit))
        if self.end_speed_m_s == 0.0 and self.length_m - self.s_m <= sample and v_new <= a * dt * 2:
            self.s_m, self.v_m_s, self.a_m_s2 = self.length_m, 0.0, 0.0     # arrived
            return
        self.s_m = min(self.length_m, self.s_m + 0.5 * (v + v_new) * dt)
        self.a_m_s2 = (v_new - v) / dt if dt > 0 else 0.0
        self.v_m_s = v_new

    def _at(self, s: float) -> tuple[np.ndarray, np.ndarray, float]:
        u = float(np.interp(s, self._s, self._u))
        pts, d1, d2 = self._eval(np.array([u]))
        d = d1[0]
        n = float(np.linalg.norm(d))
        direction = d / n if n > 1e-6 else self._dir[min(int(u * (SAMPLES - 1)), SAMPLES - 1)]
        return pts[0], direction, float(np.interp(s, self._s, self._kappa))

    def tangent_at_end(self) -> np.ndarray:
        """Unit direction of travel at the destination."""
        return self._dir[-1].copy()

    def target(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(position, velocity, acceleration) of the target, NED."""
        pos, direction, kappa = self._at(self.s_m)
        vel = direction * self.v_m_s
        acc = direction * self.a_m_s2
        if kappa > 1e-9 and self.v_m_s > 1e-3:
            ahead, _, _ = self._at(min(self.length_m, self.s_m + 0.05))
            lateral = ahead - pos - direction * float(np.dot(ahead - pos, direction))
            nl = float(np.linalg.norm(lateral))
            if nl > 1e-9:
                acc = acc + lateral / nl * self.v_m_s ** 2 * kappa
        return pos, vel, acc

    def target_ne(self) -> tuple[float, float, float, float]:
        pos, direction, _ = self._at(self.s_m)
        return (float(pos[0]), float(pos[1]), float(direction[0] * self.v_m_s),
                float(direction[1] * self.v_m_s))
