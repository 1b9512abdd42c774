"""How far the autopilot's state estimate is from the simulator's truth over a flight.

:class:`EstimateErrors` is sampled by a flight loop (``skyloop fly`` samples it at 10 Hz
while armed) and summarises the attitude error -- the angle of the rotation between the
estimated and the true attitude, and per Euler axis -- and the position and velocity
errors in the autopilot's NED frame (truth expressed relative to the EKF origin).
"""
from __future__ import annotations

import math

import numpy as np

from autopilot.layout import S_POS, S_Q, S_VEL
from vehicles.layout import X_QW

DEG = 180.0 / math.pi


def _wrap_deg(a: float) -> float:
    return (a + 180.0) % 360.0 - 180.0


def _euler(w: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - x * z))))
    return roll, pitch, math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


class EstimateErrors:
    """Running estimate-vs-truth error statistics (degrees, metres, m/s)."""

    def __init__(self) -> None:
        self.n = 0
        self._att_sq = 0.0
        self._axis_sq = np.zeros(3)
        self.att_max_deg = 0.0
        self.axis_max_deg = np.zeros(3)
        self.pos_h_max_m = 0.0
        self.pos_v_max_m = 0.0
        self._pos_h_sq = 0.0
        self.vel_max_m_s = 0.0

    def sample(self, sim) -> None:
        """One sample of a :class:`sitl.simulation.Simulation` (estimate and truth now)."""
        st = sim.autopilot.st
        x = sim.aircraft.x
        qe = (float(st[S_Q]), float(st[S_Q + 1]), float(st[S_Q + 2]), float(st[S_Q + 3]))
        qt = (float(x[X_QW]), float(x[X_QW + 1]), float(x[X_QW + 2]), float(x[X_QW + 3]))
        dot = abs(sum(a * b for a, b in zip(qe, qt)))
        angle = 2.0 * math.acos(min(1.0, dot)) * DEG
        ee, et = _euler(*qe), _euler(*qt)
        self.n += 1
        self._att_sq += angle * angle
        self.att_max_deg = max(self.att_max_deg, angle)
        for k in range(3):
            e = abs(_wrap_deg((ee[k] - et[k]) * DEG))
            self._axis_sq[k] += e * e
            self.axis_max_deg[k] = max(self.axis_max_deg[k], e)
        if sim.autopilot.origin is not None:
            d = st[S_POS:S_POS + 3] - sim.truth_relative_to_autopilot()
            h = math.hypot(d[0], d[1])
            self._pos_h_sq += h * h
            self.pos_h_max_m = max(self.pos_h_max_m, h)
            self.pos_v_max_m = max(self.pos_v_max_m, abs(float(d[2])))
        dv = st[S_VEL:S_VEL + 3] - sim.aircraft.velocity_ned
        self.vel_max_m_s = max(self.vel_max_m_s, float(np.linalg.norm(dv)))

    def to_dict(self) -> dict:
        n = max(self.n, 1)
        axis_rms = np.sqrt(self._axis_sq / n)
        return {"samples": self.n,
                "attitude_rms_deg": round(math.sqrt(self._att_sq / n), 3),
                "attitude_max_deg": round(self.att_max_deg, 3),
                "roll_pitch_yaw_rms_deg": [round(float(v), 3) for v in axis_rms],
                "roll_pitch_yaw_max_deg": [round(float(v), 3) for v in self.axis_max_deg],
                "horizontal_rms_m": round(math.sqrt(self._pos_h_sq / n), 3),
                "horizontal_max_m": round(self.pos_h_max_m, 3),
                "vertical_max_m": round(self.pos_v_max_m, 3),
                "velocity_max_m_s": round(self.vel_max_m_s, 3)}
