"""The plane autopilot's FBWA attitude loops closed around an aircraft's linear model.

The decoupled models (:func:`tools.analysis.aircraft.linear.numeric_decoupled`) with the
pitch and roll controllers of :mod:`autopilot.plane.attitude` linearised about wings
level -- angle error / TCONST -> rate demand; ``scaler^2 (P e + I int e) + FF scaler
rate_dem`` in degrees of the +-45 deg servo throw (e = rate demand - rate, deg/s; D and
the rate limits left out: 0 by default); the normalised output to the surface through
its limit and the sign of ``SERVOn_REVERSED`` (the simulator maps 1000-2000 us onto
-limit..+limit), then the servo's first-order lag; the rudder gets KFF_RDDRMIX of the
aileron (the yaw damper's washed-out term is left out: YAW2SRV_DAMP 0).  Rates the
controllers see are body rates: ``p = p_s cos(alpha) - r_s sin(alpha)`` from the
stability-axis ones.  Input: the angle demand (rad); outputs: the model's outputs.
"""
from __future__ import annotations

import math

import control
import numpy as np

from autopilot.plane.attitude import RAD2DEG as R2D
from autopilot.plane.attitude import SCALER_MAX, SCALER_MIN, SERVO_THROW_DEG


def speed_scaler(scaling_speed: float, eas: float) -> float:
    """ArduPlane's SCALING_SPEED / EAS, clipped to 0.5..2."""
    return min(SCALER_MAX, max(SCALER_MIN, scaling_speed / eas))


def _surface_gain(spec, k: int, reversed_: bool) -> float:
    """rad of surface ``k`` (0 elevator, 1 aileron, 2 rudder) per unit normalised output."""
    return (-1.0 if reversed_ else 1.0) * spec.surfaces[k].limit_rad


def _rate_loop(size: int, angle: int, rate_row: np.ndarray, integ: int, s: float, kp: float,
               ki: float, kff: float, tc: float) -> tuple:
    """Rows (over the closed-loop state, length ``size``) of the controller's output in
    degrees of throw and of its integrator's derivative, and their input gains:
    ``rate_dem = (dem - x[angle]) / tc``, ``e = rate_dem - rate_row @ x``,
    ``out = s^2 kp R e + x[integ] + kff s R rate_dem``, ``d x[integ]/dt = s^2 ki R e``."""
    row_dem = np.zeros(size)
    row_dem[angle] = -1.0 / tc
    row_e = row_dem - rate_row
    out_row = s * s * kp * R2D * row_e + kff * s * R2D * row_dem
    out_row[integ] += 1.0
    out_in = (s * s * kp + kff * s) * R2D / tc
    return out_row, out_in, s * s * ki * R2D * row_e, s * s * ki * R2D / tc


def pitch_closed_loop(models, spec, params, eas: float) -> control.StateSpace:
    """Pitch-demand (rad) to the longitudinal outputs, FBWA's pitch loop closed."""
    lon = models.longitudinal
    a, b = lon.A, lon.B[:, 0]
    names = list(lon.state_labels)
    iq, ith = names.index("q"), names.index("theta")
    n = a.shape[0]
    s = speed_scaler(params["SCALING_SPEED"], eas)
    kp, ki, kff = params["PTCH_RATE_P"], params["PTCH_RATE_I"], params["PTCH_RATE_FF"]
    tc = params["PTCH2SRV_TCONST"]
    g = _surface_gain(spec, 0, params["SERVO2_REVERSED"] == 1) / SERVO_THROW_DEG
    tau = spec.surfaces[0].tau_s
    # states: aircraft (n), elevator, integrator (deg of throw)
    big = np.zeros((n + 2, n + 2))
    bin_ = np.zeros((n + 2, 1))
    big[:n, :n] = a
    big[:n, n] = b
    rate = np.zeros(n + 2)
    rate[iq] = 1.0
    out_row, out_in, int_row, int_in = _rate_loop(n + 2, ith, rate, n + 1, s, kp, ki, kff, tc)
    big[n, :] = g * out_row / tau               # the elevator servo: de_cmd = g out
    big[n, n] -= 1.0 / tau
    bin_[n, 0] = g * out_in / tau
    big[n + 1, :], bin_[n + 1, 0] = int_row, int_in
    c = np.hstack([lon.C, np.zeros((lon.C.shape[0], 2))])
    c[:, n] += lon.D[:, 0]
    return control.ss(big, bin_, c, np.zeros((c.shape[0], 1)), inputs=["pitch_dem"],
                      outputs=list(lon.output_labels), name=f"{models.vehicle} FBWA pitch")


def roll_closed_loop(models, spec, params, eas: float, alpha_rad: float) -> control.StateSpace:
    """Bank-demand (rad) to the lateral outputs, FBWA's roll loop closed (with the
    aileron-to-rudder mix)."""
    lat = models.lateral
    a, b = lat.A, lat.B
    names = list(lat.state_labels)
    ip, ir, iphi = names.index("p"), names.index("r"), names.index("phi")
    n = a.shape[0]
    s = speed_scaler(params["SCALING_SPEED"], eas)
    kp, ki, kff = params["RLL_RATE_P"], params["RLL_RATE_I"], params["RLL_RATE_FF"]
    tc = params["RLL2SRV_TCONST"]
    ga = _surface_gain(spec, 1, params["SERVO1_REVERSED"] == 1) / SERVO_THROW_DEG
    gr = _surface_gain(spec, 2, params["SERVO4_REVERSED"] == 1) * params["KFF_RDDRMIX"] / SERVO_THROW_DEG
    ta, tr = spec.surfaces[1].tau_s, spec.surfaces[2].tau_s
    # states: aircraft (n), aileron, rudder, integrator
    big = np.zeros((n + 3, n + 3))
    bin_ = np.zeros((n + 3, 1))
    big[:n, :n] = a
    big[:n, n] = b[:, 0]
    big[:n, n + 1] = b[:, 1]
    rate = np.zeros(n + 3)
    rate[ip], rate[ir] = math.cos(alpha_rad), -math.sin(alpha_rad)   # body p from p_s, r_s
    out_row, out_in, int_row, int_in = _rate_loop(n + 3, iphi, rate, n + 2, s, kp, ki, kff, tc)
    big[n, :] = ga * out_row / ta
    big[n, n] -= 1.0 / ta
    bin_[n, 0] = ga * out_in / ta
    big[n + 1, :] = gr * out_row / tr
    big[n + 1, n + 1] -= 1.0 / tr
    bin_[n + 1, 0] = gr * out_in / tr
    big[n + 2, :], bin_[n + 2, 0] = int_row, int_in
    c = np.hstack([lat.C, np.zeros((lat.C.shape[0], 3))])
    c[:, n:n + 2] += lat.D
    return control.ss(big, bin_, c, np.zeros((c.shape[0], 1)), inputs=["roll_dem"],
                      outputs=list(lat.output_labels), name=f"{models.vehicle} FBWA roll")


def step_figures(t: np.ndarray, y: np.ndarray, final: float) -> dict[str, float]:
    """Rise time 10-90 % (s), overshoot (% of ``final``) and the value at the end."""
    frac = y / final
    t10 = float(t[np.argmax(frac >= 0.1)]) if np.any(frac >= 0.1) else math.nan
    t90 = float(t[np.argmax(frac >= 0.9)]) if np.any(frac >= 0.9) else math.nan
    return {"rise_s": t90 - t10, "overshoot_pct": 100.0 * max(0.0, float(np.max(frac)) - 1.0),
            "end": float(y[-1])}
