"""Seed 004's printed numbers (imperial units: ft, s, slug, lbf, rad) as test fixtures.

Tables 1-6, the printed longitudinal and lateral A/B/C matrices, the Appendix A/B
flight condition and non-dimensional derivatives *as published* (including the sign
slip CYb = --0.73 = +0.73 and with Table 1's/section 5's Cmq = -15.5, Cnr = -0.2), and
the axis ranges of the sensitivity figures 7-14 (the curves lie inside them).
"""
from tools.analysis.aircraft.analytic import SeedCondition, stability_axis_inertia

G_FT = 32.2
ALPHA1 = 2.7 / 57.3                       # seed's conversion
V_FT = 677.0

# Appendix A/B non-dimensional derivatives, as published (CYb = "--0.73")
PUBLISHED = {
    "CL0": 0.13, "CLa": 5.84, "CLad": 2.2, "CLq": 4.7, "CLu": 0.4, "CLde": 0.46,
    "CD0": 0.0216, "CDa": 0.3, "CDq": 0.0, "CDu": 0.104, "CDde": 0.0,
    "Cm0": 0.05, "Cma": -0.64, "Cmad": -6.7, "Cmq": -15.5, "Cmu": 0.05, "Cmde": -1.24,
    "CmTu": -0.003, "CmTa": 0.0,
    "CYb": +0.73, "CYp": 0.0, "CYr": 0.4, "CYda": 0.0, "CYdr": 0.14,
    "Clb": -0.11, "Clp": -0.45, "Clr": 0.16, "Clda": 0.178, "Cldr": 0.019,
    "Cnb": 0.127, "Cnp": -0.008, "Cnr": -0.2, "Cnda": -0.02, "Cndr": -0.074, "CnTb": 0.0,
}


def published_condition(izz_b: float = 47000.0) -> SeedCondition:
    """Appendix A/B flight condition and inertias (stability axes as the seed rotates them)."""
    ixx, izz, ixz = stability_axis_inertia(28000.0, izz_b, 1300.0, ALPHA1)
    return SeedCondition(q=134.6, s=230.0, c=7.0, b=34.0, v=V_FT, mass=13000.0 / G_FT,
                         ixx=ixx, iyy=18800.0, izz=izz, ixz=ixz, theta1=ALPHA1, g=G_FT,
                         CL1=0.41, CD1=0.0335, CTx1=0.0335, CTxu=-0.07)


# Table 1, as printed (M_u and M_Tu print as 0; see test_seed004)
TABLE1 = {"Xu": "-0.0194", "XTu": "-0.0003", "Xa": "8.4349", "XdE": "0.0", "Zu": "-0.1382", "Za": "-450.4",
          "Zad": "-0.8721", "Zq": "-1.863", "ZdE": "-35.27", "Mu": "0.0", "MTu": "0.0", "Ma": "-7.377",
          "MTa": "0.0", "Mad": "-0.3993", "Mq": "-0.9237", "MdE": "-14.29"}
# Table 2 (single primed) and Table 3 (double primed)
TABLE2 = {"XuP": "-0.0197", "ZuP": "0.0", "MuP": "0.0", "XaP": "8.435", "ZaP": "-0.6644", "MaP": "-7.112",
          "XthP": "-32.16", "ZthP": "-0.0022", "MthP": "0.0", "XqP": "0.0", "ZqP": "0.9960", "MqP": "-1.321",
          "XdEP": "0.0", "ZdEP": "-0.0520", "MdEP": "-14.27"}
TABLE3 = {"ZuPP": "-0.1380", "ZthPP": "0.0020", "ZaPP": "-451.3", "ZdEPP": "-35.23", "ZqPP": "-2.731"}
# Table 4 (lateral dimensional), Table 5 (primed), Table 6 (double primed)
TABLE4 = {"Yb": "55.98", "Lb": "-4.147", "Nb": "2.839", "Yp": "0.0", "Lp": "-0.4260", "NTb": "0.0",
          "Yr": "0.7702", "Lr": "0.1515", "Np": "-0.0045", "YdA": "0.0", "LdA": "6.711", "Nr": "-0.1123",
          "YdR": "10.74", "LdR": "0.7163", "NdA": "-0.4471", "NdR": "-1.654"}
TABLE5 = {"YbP": "0.0827", "LbP": "-4.107", "NbP": "2.804", "YpP": "0.0", "LpP": "-0.4261",
          "NpP": "-0.0081", "YrP": "-0.9989", "LrP": "0.1499", "NrP": "-0.1110", "YphP": "0.0475",
          "LdAP": "6.705", "NdAP": "-0.3901", "YdAP": "0.0", "LdRP": "0.6927", "NdRP": "-1.649",
          "YdRP": "0.0159"}
TABLE6 = {"YbPP": "55.98", "YphPP": "0.0", "YpPP": "0.0", "YdAPP": "0.0", "YrPP": "0.7702", "YdRPP": "10.74"}

# section 3.1 / 3.2 printed matrices
A_LONG = [["-0.0197", "8.435", "0", "-32.16"], ["0", "-0.6644", "0.9960", "-0.0022"], ["0", "-7.112", "-1.321", "0"],
          ["0", "0", "1", "0"]]
B_LONG = [["0"], ["-0.0520"], ["-14.27"], ["0"]]
A_LONG_H_ROW = ["0", "-677", "0", "677", "0"]
C_AZ = ["-0.1380", "-451.3", "-2.731", "0.0020"]
D_AZ = "-35.23"
C_GAMMA = ["0", "-1", "0", "1"]
A_LAT = [["0.0827", "0", "-0.9989", "0.0475"], ["-4.107", "-0.4261", "0.1499", "0"], ["2.804", "-0.0081", "-0.1110", "0"],
         ["0", "1", "0.0472", "0"]]
B_LAT = [["0", "0.0159"], ["6.705", "0.6927"], ["-0.3901", "-1.649"], ["0", "0"]]
C_AY = ["55.98", "0", "0.7702", "0"]
D_AY = ["0", "10.74"]

# section 5 figure axis ranges (curves inside): derivative -> figure -> (lo, hi).
# Dutch-roll zeta is plotted as |Re|/wn; spiral time as -1/lambda.
FIGURE_RANGES = {
    "CLa": {"short_period_wn": (2.77, 2.85), "short_period_zeta": (0.31, 0.38),
            "phugoid_wn": (0.087, 0.094), "phugoid_zeta": (0.095, 0.106)},
    "Cma": {"short_period_wn": (0.0, 3.5), "short_period_zeta": (0.0, 0.45)},
    "Clb": {"dutch_roll_wn": (1.68165, 1.68185), "dutch_roll_zeta_abs": (0.0, 0.02),
            "roll_tau_s": (1.9, 2.06), "spiral_tau_s": (-10000.0, 8000.0)},
    "Cnb": {"dutch_roll_wn": (0.0, 2.0), "dutch_roll_zeta_abs": (0.0, 0.025),
            "roll_tau_s": (1.85, 2.1), "spiral_tau_s": (-15000.0, 5000.0)},
    "Cmu": {"phugoid_wn": (0.086, 0.095), "phugoid_zeta": (0.1005, 0.103)},
    "Cmq": {"short_period_wn": (2.77, 2.85), "short_period_zeta": (0.29, 0.39)},
    "Clp": {"roll_tau_s": (0.0, 3.0)},
    "Cnr": {"dutch_roll_wn": (1.6785, 1.6835), "dutch_roll_zeta_abs": (0.0, 0.025),
            "roll_tau_s": (1.975, 2.015), "spiral_tau_s": (-10000.0, 6000.0)},
}


def printed(text: str) -> tuple[float, float]:
    """(value, tolerance) of a number as the seed prints it: one unit in its last digit
    (the tables were computed from unrounded intermediates, so the last digit can be off by
    one).  Printed zeros stand for small values dropped by the spreadsheet's display
    (Z_u' = -2.0e-4 prints as 0): tolerance 1e-3."""
    value = float(text)
    if value == 0.0:
        return 0.0, 1e-3
    if "." not in text:                 # kinematic entries (1, +-V) are exact
        return value, 1e-9 * abs(value)
    return value, 10.0 ** -len(text.split(".")[1])
