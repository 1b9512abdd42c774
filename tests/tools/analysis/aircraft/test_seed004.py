"""Seed 004's analytic state-variable model, rebuilt with the seed's own procedure and
numbers (imperial units): Tables 1-6, the printed A/B/C/D matrices and its modes."""
import numpy as np
import pytest

from tools.analysis.aircraft.analytic import (analytic_models, lateral_dimensional, lateral_primed,
                                      longitudinal_dimensional, longitudinal_primed,
                                      longitudinal_ss)
from tools.analysis.aircraft.modes import by_name, lateral_modes, longitudinal_modes

from tests.tools.analysis.aircraft import seed004 as S

# Table 1's M_u and M_Tu print as 0, but its own formulas give these (see learjet24.toml,
# note 4); the modes below need them.
MU_CORRECTED = 134.6 * 230 * 7 * 0.05 / (18800 * 677)
MTU_CORRECTED = 134.6 * 230 * 7 * -0.003 / (18800 * 677)


def table1_corrected():
    d = {k: float(v) for k, v in S.TABLE1.items()}
    d["Mu"], d["MTu"] = MU_CORRECTED, MTU_CORRECTED
    return d


def assert_printed(computed: float, text: str, what: str):
    value, tol = S.printed(text)
    assert abs(computed - value) <= tol, f"{what}: computed {computed:.6g}, seed prints {text}"


def assert_matrix(computed, printed, what):
    for i, row in enumerate(printed):
        for j, text in enumerate(row):
            assert_printed(float(np.asarray(computed)[i, j]), text, f"{what}[{i},{j}]")


def test_table1_from_the_nondimensional_derivatives():
    dim = longitudinal_dimensional(S.PUBLISHED, S.published_condition())
    for key, text in S.TABLE1.items():
        if key in ("Mu", "MTu"):
            continue
        assert_printed(dim[key], text, key)
    # the two small values Table 1 prints as 0
    assert dim["Mu"] == pytest.approx(8.51e-4, rel=1e-3)
    assert dim["MTu"] == pytest.approx(-5.11e-5, rel=1e-3)


def test_tables_2_and_3_primed_derivatives():
    primed = longitudinal_primed(table1_corrected(), S.V_FT, S.ALPHA1, S.G_FT)
    for key, text in {**S.TABLE2, **S.TABLE3}.items():
        assert_printed(primed[key], text, key)


def test_longitudinal_matrices_match_the_printed_ones():
    primed = longitudinal_primed(table1_corrected(), S.V_FT, S.ALPHA1, S.G_FT)
    sys = longitudinal_ss(primed, S.V_FT, S.ALPHA1)
    assert_matrix(sys.A, S.A_LONG, "A_long")
    assert_matrix(sys.B, S.B_LONG, "B_long")
    assert_matrix(sys.C[[0]], [S.C_AZ], "C a_z")
    assert_printed(float(sys.D[0, 0]), S.D_AZ, "D a_z")
    assert_matrix(sys.C[[5]], [S.C_GAMMA], "C gamma")
    assert np.array_equal(sys.C[1:5], np.eye(4))
    with_h = longitudinal_ss(primed, S.V_FT, S.ALPHA1, with_h=True)
    assert_matrix(with_h.A[[4]], [S.A_LONG_H_ROW], "A h row")


def test_longitudinal_modes_are_the_seeds():
    primed = longitudinal_primed(table1_corrected(), S.V_FT, S.ALPHA1, S.G_FT)
    sys = longitudinal_ss(primed, S.V_FT, S.ALPHA1)
    m = by_name(longitudinal_modes(sys.A, sys.state_labels))
    assert m["short_period"].wn_rad_s == pytest.approx(2.82, rel=0.01)
    assert m["short_period"].zeta == pytest.approx(0.352, rel=0.01)
    assert m["phugoid"].wn_rad_s == pytest.approx(0.091, rel=0.01)
    # zeta 0.10 is printed to two decimals; it also lies in Figure 11's range at the base Cmu
    assert round(m["phugoid"].zeta, 2) == 0.10
    assert 0.1005 <= m["phugoid"].zeta <= 0.103


def test_printed_mu_of_zero_would_not_give_the_seeds_phugoid():
    """Why Table 1's M_u = 0 is a display artefact: with it the phugoid is 15 % slower."""
    d = {k: float(v) for k, v in S.TABLE1.items()}
    sys = longitudinal_ss(longitudinal_primed(d, S.V_FT, S.ALPHA1, S.G_FT), S.V_FT, S.ALPHA1)
    ph = by_name(longitudinal_modes(sys.A, sys.state_labels))["phugoid"]
    assert ph.wn_rad_s == pytest.approx(0.0777, rel=0.01)
    # the short period does not care
    assert by_name(longitudinal_modes(sys.A, sys.state_labels))["short_period"].wn_rad_s == \
        pytest.approx(2.82, rel=0.01)


def test_lateral_tables_4_5_6_and_matrices_as_published():
    cond = S.published_condition()
    dim = lateral_dimensional(S.PUBLISHED, cond)
    for key, text in S.TABLE4.items():
        assert_printed(dim[key], text, key)
    primed = lateral_primed(dim, cond)
    for key, text in {**S.TABLE5, **S.TABLE6}.items():
        assert_printed(primed[key], text, key)
    _, lat = analytic_models(S.PUBLISHED, cond)
    assert_matrix(lat.A, S.A_LAT, "A_lat")
    assert_matrix(lat.B, S.B_LAT, "B_lat")
    assert_matrix(lat.C[[0]], [S.C_AY], "C a_y")
    assert_matrix(lat.D[[0]], [S.D_AY], "D a_y")


def test_as_published_the_dutch_roll_and_spiral_are_unstable_as_the_seed_says():
    _, lat = analytic_models(S.PUBLISHED, S.published_condition())
    m = by_name(lateral_modes(lat.A, lat.state_labels))
    assert m["dutch_roll"].eigenvalue.real > 0.0 and m["spiral"].eigenvalue.real > 0.0
    assert m["dutch_roll"].wn_rad_s == pytest.approx(1.6817, abs=1e-4)   # Figure 9's axis
    assert m["roll"].tau_s == pytest.approx(2.0, rel=0.01)


def test_the_cyb_sign_slip_is_what_destabilises_the_dutch_roll():
    corrected = {**S.PUBLISHED, "CYb": -0.73}
    cond = S.published_condition()
    _, lat = analytic_models(corrected, cond)
    m = by_name(lateral_modes(lat.A, lat.state_labels))
    assert lat.A[0, 0] == pytest.approx(-0.0827, abs=1e-4)
    assert m["dutch_roll"].eigenvalue.real < 0.0
    assert m["dutch_roll"].zeta == pytest.approx(0.035, abs=0.002)
    assert m["dutch_roll"].wn_rad_s == pytest.approx(1.684, abs=0.002)   # frequency ~unchanged


def test_theta1_alpha1_in_stability_axes_is_what_makes_the_spiral_divergent():
    """With the corrected CYb, the spiral is divergent only under the seed's theta1 = alpha1;
    the consistent stability-axis theta1 = gamma1 = 0 gives a (very slow) convergent one."""
    corrected = {**S.PUBLISHED, "CYb": -0.73}
    seed_way = S.published_condition()
    _, lat_seed = analytic_models(corrected, seed_way)
    from dataclasses import replace
    _, lat_ok = analytic_models(corrected, replace(seed_way, theta1=0.0))
    spiral_seed = by_name(lateral_modes(lat_seed.A, lat_seed.state_labels))["spiral"]
    spiral_ok = by_name(lateral_modes(lat_ok.A, lat_ok.state_labels))["spiral"]
    assert spiral_seed.eigenvalue.real > 0.0 and spiral_seed.time_to_double_s == pytest.approx(927, rel=0.02)
    assert spiral_ok.eigenvalue.real < 0.0 and spiral_ok.tau_s == pytest.approx(841, rel=0.02)
    # the classical criterion agrees: L'b N'r - L'r N'b > 0 (stable) with these numbers
    a = lat_ok.A
    assert a[1, 0] * a[2, 2] - a[1, 2] * a[2, 0] > 0.0
