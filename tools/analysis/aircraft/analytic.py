"""Seed 004's analytic state-variable model, built exactly as the seed does it.

Non-dimensional derivatives + flight condition -> dimensional derivatives (seed 004
Appendix A/B, Roskam's definitions; Tables 1 and 4) -> primed derivatives (Tables 2 and
5) -> longitudinal ``(u, alpha, q, theta [, h])`` and lateral ``(beta, p, r, phi)`` A, B
with the outputs a_z, gamma (Table 3 double-primed derivatives) and a_y (Table 6).

The functions are unit-agnostic: feed them imperial numbers (the seed's tables come
out) or SI (the nonlinear model's units).  Two deliberate departures from the seed's
listing, both documented in ``vehicles/data/learjet24.toml``:

* ``theta1`` is a parameter.  ``theta1 = alpha1`` reproduces the printed matrices; the
  physically consistent value for these stability-axis derivatives is the steady
  flight-path angle ``gamma1`` (0 in level flight), which :func:`condition_from_spec` and
  :func:`condition_from_trim` use by default.
* ``M_u' = M_adot Z_u' + M_u + M_Tu`` and ``M_a' = M_adot Z_a' + M_a + M_Ta``: the seed's
  own equations carry ``(M_u + M_Tu) u`` and ``(M_a + M_Ta) alpha`` but its primed
  formulas drop the thrust terms (both print as 0 in Table 1).

Lateral: stability-axis inertias from the body ones (seed 004 Appendix B), then
``I1 = Ixz/Ixx``, ``I2 = Ixz/Izz`` and ``L' = (L + I1 N)/(1 - I1 I2)``,
``N' = (I2 L + N)/(1 - I1 I2)``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Mapping

import control
import numpy as np

from vehicles.atmosphere import G0_M_S2
from vehicles.fixedwing.aero import aero_wrench_nb
from vehicles.layout import ENV_GRAVITY, ENV_RHO

LONG_STATES = ("u", "alpha", "q", "theta")
LAT_STATES = ("beta", "p", "r", "phi")
LONG_OUTPUTS = ("a_z", "u", "alpha", "q", "theta", "gamma")
LAT_OUTPUTS = ("a_y", "beta", "p", "r", "phi")


@dataclass(frozen=True)
class SeedCondition:
    """Everything the seed's formulas need besides the coefficients (consistent units).

    ``ixx``, ``izz``, ``ixz`` are stability-axis inertias (see :func:`stability_axis_inertia`);
    ``iyy`` is the same in both.  ``ctxu`` is the thrust speed derivative.
    """

    q: float
    s: float
    c: float
    b: float
    v: float
    mass: float
    ixx: float
    iyy: float
    izz: float
    ixz: float
    theta1: float
    g: float
    CL1: float
    CD1: float
    CTx1: float
    CTxu: float
    Cm1: float = 0.0
    CmT1: float = 0.0


def stability_axis_inertia(ixx_b: float, izz_b: float, ixz_b: float, alpha1: float) -> tuple:
    """Body-axis (Ixx, Izz, Ixz) rotated into stability axes by ``alpha1`` (seed 004 App. B)."""
    c2, s2, s2a = math.cos(alpha1) ** 2, math.sin(alpha1) ** 2, math.sin(2.0 * alpha1)
    return (c2 * ixx_b + s2 * izz_b - s2a * ixz_b,
            s2 * ixx_b + c2 * izz_b + s2a * ixz_b,
            0.5 * s2a * (ixx_b - izz_b) + math.cos(2.0 * alpha1) * ixz_b)


def longitudinal_dimensional(k: Mapping[str, float], f: SeedCondition) -> dict[str, float]:
    """Table 1: X_u .. M_dE from the non-dimensional coefficients ``k`` (data-file names)."""
    qs, m, v, c, iyy = f.q * f.s, f.mass, f.v, f.c, f.iyy
    return {
        "Xu": -qs * (k["CDu"] + 2.0 * f.CD1) / (m * v),
        "XTu": qs * (f.CTxu + 2.0 * f.CTx1) / (m * v),
        "Xa": -qs * (k["CDa"] - f.CL1) / m,
        "XdE": -qs * k["CDde"] / m,
        "Zu": -qs * (k["CLu"] + 2.0 * f.CL1) / (m * v),
        "Za": -qs * (k["CLa"] + f.CD1) / m,
        "Zad": -qs * c * k["CLad"] / (2.0 * m * v),
        "Zq": -qs * c * k["CLq"] / (2.0 * m * v),
        "ZdE": -qs * k["CLde"] / m,
        "Mu": qs * c * (k["Cmu"] + 2.0 * f.Cm1) / (iyy * v),
        "MTu": qs * c * (k["CmTu"] + 2.0 * f.CmT1) / (iyy * v),
        "Ma": qs * c * k["Cma"] / iyy,
        "MTa": qs * c * k["CmTa"] / iyy,
        "Mad": qs * c * c * k["Cmad"] / (2.0 * iyy * v),
        "Mq": qs * c * c * k["Cmq"] / (2.0 * iyy * v),
        "MdE": qs * c * k["Cmde"] / iyy,
    }


def lateral_dimensional(k: Mapping[str, float], f: SeedCondition) -> dict[str, float]:
    """Table 4: Y_beta .. N_dR (stability-axis inertias)."""
    qs, m, v, b = f.q * f.s, f.mass, f.v, f.b
    out = {"Yb": qs * k["CYb"] / m, "Yp": qs * b * k["CYp"] / (2.0 * m * v),
           "Yr": qs * b * k["CYr"] / (2.0 * m * v), "YdA": qs * k["CYda"] / m,
           "YdR": qs * k["CYdr"] / m, "NTb": qs * b * k["CnTb"] / f.izz}
    for moment, inertia, pre in (("l", f.ixx, "L"), ("n", f.izz, "N")):
        out[f"{pre}b"] = qs * b * k[f"C{moment}b"] / inertia
        out[f"{pre}p"] = qs * b * b * k[f"C{moment}p"] / (2.0 * inertia * v)
        out[f"{pre}r"] = qs * b * b * k[f"C{moment}r"] / (2.0 * inertia * v)
        out[f"{pre}dA"] = qs * b * k[f"C{moment}da"] / inertia
        out[f"{pre}dR"] = qs * b * k[f"C{moment}dr"] / inertia
    return out


def longitudinal_primed(d: Mapping[str, float], v: float, theta1: float, g: float) -> dict:
    """Tables 2 and 3: single- and double-primed longitudinal derivatives."""
    den = v - d["Zad"]
    zu, za, zq = d["Zu"] / den, d["Za"] / den, (d["Zq"] + v) / den
    zth, zde = -g * math.sin(theta1) / den, d["ZdE"] / den
    mad = d["Mad"]
    p = {"XuP": d["Xu"] + d["XTu"], "XaP": d["Xa"], "XqP": 0.0, "XthP": -g * math.cos(theta1),
         "XdEP": d["XdE"], "ZuP": zu, "ZaP": za, "ZqP": zq, "ZthP": zth, "ZdEP": zde,
         "MuP": mad * zu + d["Mu"] + d["MTu"], "MaP": mad * za + d["Ma"] + d["MTa"],
         "MqP": mad * zq + d["Mq"], "MthP": mad * zth, "MdEP": mad * zde + d["MdE"]}
    gs = g * math.sin(theta1)
    p.update({"ZuPP": zu * v, "ZaPP": za * v - gs, "ZqPP": (zq - 1.0) * v, "ZthPP": zth * v + gs,
              "ZdEPP": zde * v})
    return p


def lateral_primed(d: Mapping[str, float], f: SeedCondition) -> dict:
    """Tables 5 and 6: single- and double-primed lateral derivatives."""
    v, g = f.v, f.g
    i1, i2 = f.ixz / f.ixx, f.ixz / f.izz
    den = 1.0 - i1 * i2
    nb = d["Nb"] + d["NTb"]
    p = {"YbP": d["Yb"] / v, "YpP": d["Yp"] / v, "YrP": (d["Yr"] - v) / v,
         "YphP": g * math.cos(f.theta1) / v, "YdAP": d["YdA"] / v, "YdRP": d["YdR"] / v}
    for key, lv, nv in (("b", d["Lb"], nb), ("p", d["Lp"], d["Np"]), ("r", d["Lr"], d["Nr"]),
                        ("dA", d["LdA"], d["NdA"]), ("dR", d["LdR"], d["NdR"])):
        p[f"L{key}P"] = (lv + i1 * nv) / den
        p[f"N{key}P"] = (i2 * lv + nv) / den
    p.update({"YbPP": p["YbP"] * v, "YpPP": p["YpP"] * v, "YrPP": v * (p["YrP"] + 1.0),
              "YphPP": p["YphP"] * v - g * math.cos(f.theta1), "YdAPP": p["YdAP"] * v,
              "YdRPP": p["YdRP"] * v})
    return p


def longitudinal_ss(p: Mapping[str, float], v: float, theta1: float = 0.0,
                    with_h: bool = False, name: str = "longitudinal") -> control.StateSpace:
    """Longitudinal StateSpace from primed derivatives: states u, alpha, q, theta [, h];
    input elevator; outputs a_z, u, alpha, q, theta, gamma (seed 004 section 3.1)."""
    a = np.array([[p["XuP"], p["XaP"], p["XqP"], p["XthP"]],
                  [p["ZuP"], p["ZaP"], p["ZqP"], p["ZthP"]],
                  [p["MuP"], p["MaP"], p["MqP"], p["MthP"]],
                  [0.0, 0.0, 1.0, 0.0]])
    b = np.array([[p["XdEP"]], [p["ZdEP"]], [p["MdEP"]], [0.0]])
    c = np.vstack([[p["ZuPP"], p["ZaPP"], p["ZqPP"], p["ZthPP"]], np.eye(4), [0.0, -1.0, 0.0, 1.0]])
    d = np.array([[p["ZdEPP"]], [0], [0], [0], [0], [0]], dtype=float)
    states = list(LONG_STATES)
    if with_h:
        a = np.block([[a, np.zeros((4, 1))], [np.array([[0.0, -v, 0.0, v, 0.0]])]])
        b = np.vstack([b, [[0.0]]])
        c = np.hstack([c, np.zeros((c.shape[0], 1))])
        states.append("h")
    return control.ss(a, b, c, d, states=states, inputs=["elevator"], outputs=list(LONG_OUTPUTS),
                      name=name)


def lateral_ss(p: Mapping[str, float], theta1: float = 0.0,
               name: str = "lateral") -> control.StateSpace:
    """Lateral StateSpace: states beta, p, r, phi; inputs aileron, rudder; outputs a_y,
    beta, p, r, phi (seed 004 section 3.2)."""
    a = np.array([[p["YbP"], p["YpP"], p["YrP"], p["YphP"]],
                  [p["LbP"], p["LpP"], p["LrP"], 0.0],
                  [p["NbP"], p["NpP"], p["NrP"], 0.0],
                  [0.0, 1.0, math.tan(theta1), 0.0]])
    b = np.array([[p["YdAP"], p["YdRP"]], [p["LdAP"], p["LdRP"]], [p["NdAP"], p["NdRP"]], [0.0, 0.0]])
    c = np.vstack([[p["YbPP"], p["YpPP"], p["YrPP"], p["YphPP"]], np.eye(4)])
    d = np.vstack([[p["YdAPP"], p["YdRPP"]], np.zeros((4, 2))])
    return control.ss(a, b, c, d, states=list(LAT_STATES), inputs=["aileron", "rudder"],
                      outputs=list(LAT_OUTPUTS), name=name)


def analytic_models(k: Mapping[str, float], f: SeedCondition, with_h: bool = False
                    ) -> tuple[control.StateSpace, control.StateSpace]:
    """(longitudinal, lateral) StateSpace models from coefficients and a condition."""
    lon = longitudinal_primed(longitudinal_dimensional(k, f), f.v, f.theta1, f.g)
    lat = lateral_primed(lateral_dimensional(k, f), f)
    return longitudinal_ss(lon, f.v, f.theta1, with_h), lateral_ss(lat, f.theta1)


def condition_from_spec(spec, theta1: float | None = None, g: float = G0_M_S2) -> SeedCondition:
    """The data set's own flight condition in SI (steady coefficients as the data give them).

    ``theta1`` defaults to the flight-path angle of level flight, 0 (module docstring);
    pass ``spec.condition.alpha_rad`` for the seed's convention.
    """
    fc = spec.condition
    inertia = spec.inertia
    ixx, izz, ixz = stability_axis_inertia(inertia[0, 0], inertia[2, 2], -inertia[0, 2], fc.alpha_rad)
    kv = getattr(spec.propulsion, "speed_exponent", 2.0)
    return SeedCondition(q=fc.dynamic_pressure_pa, s=spec.geometry.wing_area_m2,
                         c=spec.geometry.mean_chord_m, b=spec.geometry.span_m, v=fc.speed_m_s,
                         mass=spec.mass_kg, ixx=ixx, iyy=inertia[1, 1], izz=izz, ixz=ixz,
                         theta1=0.0 if theta1 is None else theta1, g=g, CL1=fc.CL1, CD1=fc.CD1,
                         CTx1=fc.CTx1, CTxu=(kv - 2.0) * fc.CTx1, Cm1=fc.Cm1, CmT1=fc.CmT1)


def condition_from_trim(model, trim, g: float | None = None) -> SeedCondition:
    """The flight condition of a nonlinear trim: its q, V, alpha and the steady lift, drag
    and thrust coefficients the model produces there; ``theta1 = gamma1``."""
    spec = model.spec
    x, env = trim.x, trim.env
    v, alpha = trim.airspeed_m_s, trim.alpha_rad
    fx, _, fz, *_ = aero_wrench_nb(model.params, alpha, trim.beta_rad, v, float(env[ENV_RHO]),
                                   x[10], x[11], x[12], x[13], x[14], x[15])
    qs = trim.dynamic_pressure_pa * spec.geometry.wing_area_m2
    lift = fx * math.sin(alpha) - fz * math.cos(alpha)
    drag = -fx * math.cos(alpha) - fz * math.sin(alpha)
    thrust = model.thrust_n(x, env)
    dv = 1e-4 * v
    xp, xm = x.copy(), x.copy()
    xp[3:6] *= (v + dv) / v
    xm[3:6] *= (v - dv) / v
    dtdv = (model.thrust_n(xp, env) - model.thrust_n(xm, env)) / (2.0 * dv)
    ctx1 = thrust * math.cos(alpha) / qs
    base = condition_from_spec(spec, g=float(env[ENV_GRAVITY]) if g is None else g)
    ixx, izz, ixz = stability_axis_inertia(spec.inertia[0, 0], spec.inertia[2, 2],
                                           -spec.inertia[0, 2], alpha)
    return replace(base, q=trim.dynamic_pressure_pa, v=v, ixx=ixx, izz=izz, ixz=ixz,
                   theta1=trim.gamma_rad, CL1=lift / qs, CD1=drag / qs, CTx1=ctx1,
                   CTxu=dtdv * math.cos(alpha) * v / qs - 2.0 * ctx1, Cm1=0.0, CmT1=0.0)
