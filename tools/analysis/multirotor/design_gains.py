"""Design the autopilot's default gains for a vehicle from its hover linearisation.

Seed 000's method ("choose k1, k2 for omega_n, zeta"), extended for the motor lag, an
integrator and a derivative.  Each loop of the cascade -- angle P around a rate PID
(roll, pitch, yaw), height P around a climb-rate PI, position P around a velocity PID --
sees the plant ``y'' = b (1 + T_z s) m``, ``tau m' = u - m``: a double integrator behind a
first-order lag (the motors for attitude and height; the closed attitude loop for
horizontal position).  With ``u = (Kp + Ki/s + Kd s)(Ka (y_t - y) - y')`` the closed loop is

    s^3 (tau s + 1) + b (1 + T_z s)(Kd s^2 + Kp s + Ki)(s + Ka) = 0.

With a derivative all four poles are placed: a dominant pair (wn, zeta), an integral pole
``a`` and a fast fourth pole ``p4`` (for T_z = 0 this reduces to a cubic in Ka).  Without
one (Kd = 0: yaw, height) the pair and ``a`` are placed and the fourth pole falls at
``-(1/tau - 2 zeta wn - a)``.  Yaw has a plant zero T_z: a rotor spinning up reacts on
the body at once (seed 003's counter moment) before its drag torque builds; its gains
are solved numerically from the zero-free solution.  The plant gains ``b`` come from the
vehicle's linear model *through the autopilot's own mixer* at the hover operating point,
so the design is of the loop as flown.  The attitude and height designs are exact for the
continuous loops with ideal sensing (``tests/autopilot/test_design.py`` closes them on
the full linearisation with python-control and checks the poles); the horizontal design
uses the closed attitude loop's equivalent lag and is checked in closed-loop simulation.

Run ``python -m tools.analysis.multirotor.design_gains --vehicle NAME [--write]`` to (re)write
``autopilot/defaults/NAME.parm``.
"""
from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import fsolve

from autopilot.copter.mixer import mixer_factors, thrust_to_command_nb
from autopilot.params import DEFAULTS_DIR
from tools.analysis.linearize import LinearModel, linearize
from tools.analysis.multirotor.trim import HoverTrim, trim_hover
from vehicles import load_vehicle, make_model
from vehicles.frames import allocation_matrix

G0 = 9.80665
EXPO = 1.0                    # MOT_THST_EXPO: our ESCs are linear in speed, thrust ~ speed^2


@dataclass(frozen=True)
class LoopTarget:
    """Closed-loop targets of one loop: dominant pair, integral pole ``integral_ratio *
    wn``; with ``derivative`` also the fourth pole at ``fourth_ratio * wn``."""

    wn_rad_s: float
    zeta: float
    integral_ratio: float = 0.12
    derivative: bool = False
    fourth_ratio: float = 3.0

    @property
    def integral_pole_rad_s(self) -> float:
        return self.integral_ratio * self.wn_rad_s


@dataclass(frozen=True)
class Targets:
    attitude_wn_max: float = 12.0
    attitude_lag_ratio: float = 0.45      # wn <= this / tau_motor
    attitude_zeta: float = 0.75
    yaw: LoopTarget = LoopTarget(3.0, 0.8)
    height: LoopTarget = LoopTarget(3.0, 0.9)
    horizontal_wn_max: float = 2.0
    horizontal_lag_ratio: float = 0.3     # wn <= this / attitude-loop lag
    horizontal_zeta: float = 0.75


@dataclass(frozen=True)
class AxisDesign:
    kp: float
    ki: float
    k_angle: float
    kd: float
    tau_s: float
    b: float
    target: LoopTarget
    fourth_pole: float
    zero_s: float = 0.0
    damping: float = 0.0

    @property
    def target_poles(self) -> np.ndarray:
        t = self.target
        wd = t.wn_rad_s * math.sqrt(max(0.0, 1.0 - t.zeta ** 2))
        return np.array([complex(-t.zeta * t.wn_rad_s, wd), complex(-t.zeta * t.wn_rad_s, -wd),
                         complex(-t.integral_pole_rad_s, 0.0), complex(self.fourth_pole, 0.0)])

    def closed_loop(self) -> tuple[np.ndarray, np.ndarray]:
        """(numerator, denominator) of y/y_target, highest power first."""
        num = np.polymul([self.zero_s, 1.0], [self.kd, self.kp, self.ki]) * self.b * self.k_angle
        den = closed_loop_polynomial(self.tau_s, self.b, self.zero_s, self.kp, self.ki,
                                     self.k_angle, self.kd, self.damping)
        return num, den

    @property
    def response_lag_s(self) -> float:
        """Lag a slower outer loop sees: the dominant pair's 2 zeta / wn plus the fourth
        pole's time constant (the integral pole nearly cancels the controller zero, and
        the derivative zeros are not counted, to stay conservative)."""
        t = self.target
        return 2.0 * t.zeta / t.wn_rad_s - 1.0 / self.fourth_pole


def closed_loop_polynomial(tau_s: float, b: float, zero_s: float, kp: float, ki: float,
                           k_angle: float, kd: float = 0.0, damping: float = 0.0) -> np.ndarray:
    """Coefficients (highest power first) of the loop's characteristic polynomial
    ``s^2 (s + d)(tau s + 1) + b (1 + T_z s)(Kd s^2 + Kp s + Ki)(s + Ka)``."""
    ctrl = np.polymul([kd, kp, ki], [1.0, k_angle])
    plant = np.polymul(np.polymul([1.0, 0.0, 0.0], [1.0, damping]), [tau_s, 1.0])
    return np.polyadd(plant, np.polymul([zero_s, 1.0], ctrl) * b)


def design_axis(tau_s: float, b: float, target: LoopTarget, zero_s: float = 0.0,
                damping: float = 0.0) -> AxisDesign:
    """Place the loop's poles (see module docstring); raises ValueError if impossible.

    ``damping`` d is the plant's own rate damping (``y'' = -d y' + ...``: drag, rotor
    damping) and ``zero_s`` its numerator zero T_z; both come from the linearisation.
    The zero-free, damping-free solution is closed form and seeds a numerical solve.
    """
    w, z, a = target.wn_rad_s, target.zeta, target.integral_pole_rad_s
    pair_a = np.polymul([1.0, 2 * z * w, w * w], [1.0, a])        # s^3 + e2 s^2 + e1 s + e0
    e2, e1, e0 = pair_a[1:]
    if target.derivative:
        # fourth pole: fourth_ratio * wn, and fast enough that the derivative gain is
        # positive (tau * sum of poles > 1; margin 25 %)
        p4 = max(target.fourth_ratio * w, 1.25 / tau_s - e2)
        t = np.polymul(pair_a, [1.0, p4])                        # monic quartic
        kd = (tau_s * t[1] - 1.0) / b
        if kd < 0.0:
            raise ValueError(f"poles too slow for a derivative term (tau = {tau_s:.3f} s)")
        # -b Kd Ka^3 + tau t2 Ka^2 - tau t1 Ka + tau t0 = 0
        roots = np.roots([-b * kd, tau_s * t[2], -tau_s * t[3], tau_s * t[4]])
        # of the (up to three) solutions, take the one whose outer (angle) gain is nearest the
        # loop's bandwidth in log scale: outer loop at wn, the rate loop clearly above it
        options = []
        for ka in (r.real for r in roots if abs(r.imag) < 1e-9 and r.real > 0):
            kp = tau_s * t[2] / b - kd * ka
            ki = tau_s * t[4] / (b * ka)
            if kp > 0 and ki > 0:
                options.append((abs(math.log(ka / w)), kp, ki, ka))
        if not options:
            raise ValueError("no positive gains place these poles")
        _, kp, ki, ka = min(options)
        c = tau_s * p4
    else:
        kd = 0.0
        c = 1.0 - tau_s * e2
        if c <= 0.0:
            raise ValueError(f"target too fast for the lag tau = {tau_s:.3f} s (c = {c:.3f} <= 0)")
        kp = (tau_s * e1 + c * e2) / b
        x = (tau_s * e0 + c * e1) / b
        y = c * e0 / b
        disc = x * x - 4.0 * kp * y
        if disc < 0.0:
            raise ValueError("no real angle gain places these poles; lower the integral pole")
        ka = (x + math.sqrt(disc)) / (2.0 * kp)
        ki = y / ka
    if zero_s != 0.0 or damping != 0.0:
        kp, ki, ka, kd, c = _refine(tau_s, b, zero_s, damping, pair_a, target.derivative,
                                    (kp, ki, ka, kd, c))
    return AxisDesign(kp, ki, ka, kd, tau_s, b, target, -c / tau_s, zero_s, damping)


def _refine(tau_s, b, zero_s, damping, pair_a, derivative, guess):
    """Solve the placement with the plant's zero and damping, from the ideal solution.

    With a derivative the fourth pole stays where the ideal design put it and Kd is
    solved for; without one Kd stays 0 and the fourth pole is solved for."""
    kp0, ki0, ka0, kd0, c0 = guess
    p4 = c0 / tau_s
    want_fixed = np.polymul(pair_a, [1.0, p4])

    def residual(v):
        if derivative:
            kp, ki, ka, kd = v
            want = want_fixed
        else:
            kp, ki, ka, c = v
            kd = 0.0
            want = np.polymul(pair_a, [1.0, c / tau_s])
        got = closed_loop_polynomial(tau_s, b, zero_s, kp, ki, ka, kd, damping)
        return got[1:] / got[0] - want[1:]

    x0 = (kp0, ki0, ka0, kd0) if derivative else (kp0, ki0, ka0, c0)
    sol, _, ok, msg = fsolve(residual, x0, full_output=True, xtol=1e-13)
    if ok != 1 or np.max(np.abs(residual(sol))) > 1e-6 * max(1.0, abs(want_fixed[-1])):
        raise ValueError(f"pole placement with the plant zero/damping failed: {msg}")
    if derivative:
        kp, ki, ka, kd = (float(v) for v in sol)
        return kp, ki, ka, kd, c0
    kp, ki, ka, c = (float(v) for v in sol)
    return kp, ki, ka, 0.0, c


@dataclass
class VehicleDesign:
    vehicle: str
    trim: HoverTrim
    linear: LinearModel
    mixer: np.ndarray                     # n x 4 factors
    command_jacobian: np.ndarray          # n x 4: d(motor command)/d(roll, pitch, yaw, thrust)
    hover_thrust: float
    axes: dict[str, AxisDesign] = field(default_factory=dict)
    params: dict[str, float] = field(default_factory=dict)


def command_jacobian(trim: HoverTrim, mix: np.ndarray, volt_max: float) -> tuple[np.ndarray, float]:
    """d(command_i)/d(roll, pitch, yaw, collective) of the mixer at hover, and the hover
    collective thrust fraction (thrust curve T = c^2 with voltage compensation)."""
    lift = (trim.voltage_v / volt_max) ** 2
    c = trim.u
    hover = float(np.mean(c) ** 2 * lift)
    dcdt = 1.0 / (2.0 * np.sqrt(np.maximum(c * c, 1e-9))) / lift
    jac = np.zeros((mix.shape[0], 4))
    for axis in range(3):
        jac[:, axis] = dcdt * mix[:, axis]
    jac[:, 3] = dcdt * mix[:, 3]
    # sanity: the mixer's own thrust curve at hover reproduces the trim commands
    assert abs(thrust_to_command_nb(hover / lift, EXPO) - float(np.mean(c))) < 1e-9
    return jac, hover


def design_vehicle(name: str, targets: Targets = Targets()) -> VehicleDesign:
    spec = load_vehicle(name)
    model = make_model(spec)
    trim = trim_hover(model)
    lin = linearize(model, trim.x, trim.u, trim.env)
    prop = spec.propulsion
    km = prop.ktau_nm_per_rad2_s2 / prop.ka_n_per_rad2_s2
    mix = mixer_factors(allocation_matrix(spec.rotors, km))
    jac, hover = command_jacobian(trim, mix, prop.voltage_nominal_v)
    tau = prop.motor_tau_s
    n = model.n_rotors
    motors = slice(12, 12 + n)
    # steady-state motor speed per command is tau * B (the lag's DC gain)
    speed_per_cmd = tau * lin.B[motors, :]
    design = VehicleDesign(name, trim, lin, mix, jac, hover)

    def plant_gain(state: str, axis: int) -> float:
        """Steady-state d(state rate)/d(demand): through the motor speeds plus any direct term."""
        i = lin.index(state)
        return float((lin.A[i, motors] @ speed_per_cmd + lin.B[i, :]) @ jac[:, axis])

    def plant_zero(state: str, axis: int) -> float:
        """T_z of the plant numerator (1 + T_z s): the direct (counter-moment) share."""
        return float(tau * (lin.B[lin.index(state), :] @ jac[:, axis]) / plant_gain(state, axis))

    w_att = min(targets.attitude_wn_max, targets.attitude_lag_ratio / tau)
    att = LoopTarget(w_att, targets.attitude_zeta, integral_ratio=0.15, derivative=True)
    def damping(state: str) -> float:
        return float(-lin.A[lin.index(state), lin.index(state)])

    design.axes["roll"] = design_axis(tau, plant_gain("p", 0), att, damping=damping("p"))
    design.axes["pitch"] = design_axis(tau, plant_gain("q", 1), att, damping=damping("q"))
    design.axes["yaw"] = design_axis(tau, plant_gain("r", 2), targets.yaw, plant_zero("r", 2),
                                     damping("r"))
    # height: acceleration demand -> thrust = hover (g - a)/g -> w' ; b should be ~1
    b_z = -plant_gain("w", 3) * hover / G0
    design.axes["height"] = design_axis(tau, b_z, targets.height, damping=damping("w"))
    lag = design.axes["roll"].response_lag_s
    w_xy = min(targets.horizontal_wn_max, targets.horizontal_lag_ratio / lag)
    design.axes["horizontal"] = design_axis(lag, 1.0, LoopTarget(w_xy, targets.horizontal_zeta,
                                                                 integral_ratio=0.2, derivative=True),
                                            damping=damping("u"))
    p = design.params
    for axis, prefix in (("roll", "RLL"), ("pitch", "PIT"), ("yaw", "YAW")):
        d = design.axes[axis]
        p[f"ATC_RAT_{prefix}_P"] = d.kp
        p[f"ATC_RAT_{prefix}_I"] = d.ki
        p[f"ATC_RAT_{prefix}_D"] = d.kd
        p[f"ATC_ANG_{prefix}_P"] = d.k_angle
    h = design.axes["height"]
    p.update(PSC_POSZ_P=h.k_angle, PSC_VELZ_P=h.kp, PSC_VELZ_I=h.ki)
    xy = design.axes["horizontal"]
    p.update(PSC_POSXY_P=xy.k_angle, PSC_VELXY_P=xy.kp, PSC_VELXY_I=xy.ki, PSC_VELXY_D=xy.kd)
    cells = spec.battery.cells
    p.update(MOT_THST_HOVER=hover, MOT_THST_EXPO=EXPO, MOT_BAT_VOLT_MAX=prop.voltage_nominal_v,
             BATT_CAPACITY=spec.battery.capacity_ah * 1000.0, BATT_LOW_VOLT=3.5 * cells,
             BATT_CRT_VOLT=3.3 * cells)
    return design


def parm_text(design: VehicleDesign) -> str:
    lines = [f"# skyloop autopilot defaults for {design.vehicle}",
             "# written by: python -m tools.analysis.multirotor.design_gains --vehicle "
             f"{design.vehicle} --write  (do not edit by hand; change the targets instead)"]
    for name, d in design.axes.items():
        poles = ", ".join(f"{v.real:.3f}{v.imag:+.3f}j" for v in d.target_poles)
        zero = f", zero T_z {d.zero_s:.4f} s" if d.zero_s else ""
        lines.append(f"# {name}: plant b = {d.b:.5g}, lag {d.tau_s:.3f} s{zero}, closed-loop poles {poles}")
    for name in sorted(design.params):
        lines.append(f"{name} {design.params[name]:.6g}")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", required=True)
    ap.add_argument("--write", action="store_true", help="write autopilot/defaults/<vehicle>.parm")
    args = ap.parse_args(argv)
    design = design_vehicle(args.vehicle)
    text = parm_text(design)
    if args.write:
        path = DEFAULTS_DIR / f"{design.vehicle}.parm"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        print(f"wrote {path}")
    else:
        print(text, end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
