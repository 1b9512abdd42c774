"""Sensitivity sweeps (seed 004 section 5) of all eight derivatives the seed sweeps.

1. Seed 004's own model (data as published, its procedure) reproduces Figures 7-14:
   every swept value lies inside the figure's axis range.
2. The nonlinear learjet24 (corrected data, re-trimmed and re-linearised at each point)
   has the same trends: same direction and a size within a factor of 2 of the seed's
   change over -20 %..+20 %; where the seed's figure is flat (< 0.5 % change) ours is
   flat too.  Dutch-roll damping is compared as the real part of the root (zeta wn):
   the sign-corrected CYb shifts the root left by a near-constant -Y_beta'/2, so its
   sensitivities carry over while zeta itself starts from +0.035 instead of -0.013.
   Spiral time constants pass through infinity when the root crosses zero (as in the
   seed's figures), so the root -1/tau is compared.
"""
import pytest

from skyloop.errors import ParameterError, TrimError
from tools.analysis.aircraft.analytic import analytic_models
from tools.analysis.aircraft.modes import aircraft_modes, mode_figures
from tools.analysis.aircraft.sweep import SEED004_SWEEPS, parse_range, sweep

from tests.conftest import spec_of
from tests.tools.analysis.aircraft import seed004 as S

FRACTIONS = [0.8 + 0.04 * i for i in range(11)]


def seed_figures(param: str, fraction: float) -> dict:
    """Seed 004's sweep: its primed formulas drop M_Tu (CmTu = 0 reproduces that)."""
    k = {**S.PUBLISHED, "CmTu": 0.0}
    k[param] = S.PUBLISHED[param] * fraction
    lon, lat = analytic_models(k, S.published_condition())
    return mode_figures(aircraft_modes(lon, lat))


def compared(fig: dict, key: str) -> float:
    if key == "dutch_roll_zeta_abs":
        return fig["dutch_roll_zeta"] * fig["dutch_roll_wn"]       # -Re(lambda)
    if key == "spiral_tau_s":
        return -1.0 / fig["spiral_tau_s"]                         # the root
    return fig[key]


def test_all_eight_seed_sweeps_are_the_seeds_figures():
    assert set(S.FIGURE_RANGES) == set(SEED004_SWEEPS)
    for param, figures in S.FIGURE_RANGES.items():
        for f in FRACTIONS:
            fig = seed_figures(param, f)
            for key, (lo, hi) in figures.items():
                value = abs(fig["dutch_roll_zeta"]) if key == "dutch_roll_zeta_abs" else fig[key]
                assert lo <= value <= hi, f"{param} x{f:.2f}: {key} = {value:.6g} outside [{lo}, {hi}]"


@pytest.mark.parametrize("param", SEED004_SWEEPS)
def test_nonlinear_sweep_has_the_seeds_trends(param):
    spec = spec_of("learjet24")
    base = spec.aero.value(param)
    lo, hi = parse_range("-20%:+20%", base)
    ours = sweep(spec, param, lo, hi, 3)
    assert ours.values[1] == pytest.approx(base)
    seed_lo, seed_base, seed_hi = (seed_figures(param, f) for f in (0.8, 1.0, 1.2))
    for key in S.FIGURE_RANGES[param]:
        d_seed = compared(seed_hi, key) - compared(seed_lo, key)
        d_ours = compared(ours.rows[2], key) - compared(ours.rows[0], key)
        scale_seed = abs(compared(seed_base, key)) if key != "spiral_tau_s" else 1.0
        scale_ours = abs(compared(ours.rows[1], key)) if key != "spiral_tau_s" else 1.0
        if abs(d_seed) < 0.005 * scale_seed:
            assert abs(d_ours) < 0.005 * scale_ours, (param, key, d_seed, d_ours)
            continue
        assert d_ours * d_seed > 0.0, f"{param}: {key} moves the other way ({d_seed:+.4g} vs {d_ours:+.4g})"
        assert 0.5 <= d_ours / d_seed <= 2.0, f"{param}: {key} change {d_ours:+.4g} vs seed {d_seed:+.4g}"


def test_short_period_trends_in_numbers():
    """The issue's examples: short-period wn and zeta both rise with CLa and with -Cmq
    (seed 004: +0.043 rad/s and +0.042 / +0.060 over the sweep)."""
    spec = spec_of("learjet24")
    for param, (d_wn, d_zeta) in {"CLa": (0.043, 0.042), "Cmq": (0.043, 0.060)}.items():
        r = sweep(spec, param, *parse_range("-20%:+20%", spec.aero.value(param)), 2)
        wn, zeta = r.series("short_period_wn"), r.series("short_period_zeta")
        # +20 % of a negative Cmq is more pitch damping: both rise in either sweep
        assert wn[1] - wn[0] == pytest.approx(d_wn, abs=0.005)
        assert zeta[1] - zeta[0] == pytest.approx(d_zeta, abs=0.005)


def test_alpha_derivatives_pivot_about_the_flight_condition():
    from tools.analysis.aircraft.sweep import swept_spec
    spec = spec_of("learjet24")
    a_ref = spec.condition.alpha_rad
    moved = swept_spec(spec, "CLa", 7.0)
    assert moved.aero.CLa == 7.0
    assert moved.aero.CL0 + 7.0 * a_ref == pytest.approx(spec.aero.CL0 + spec.aero.CLa * a_ref)
    assert swept_spec(spec, "Cnb", 0.2).aero.as_dict() == {**spec.aero.as_dict(), "Cnb": 0.2}


def test_analytic_method_and_range_forms():
    spec = spec_of("learjet24")
    r = sweep(spec, "Cma", *parse_range("-0.768:-0.512", -0.64), 3, method="analytic")
    wn = r.series("short_period_wn")
    assert wn[0] > wn[1] > wn[2]                       # stiffer with more negative Cma
    assert r.to_dict()["points"][0]["value"] == pytest.approx(-0.768)
    assert parse_range("-10%:+5%", 2.0) == pytest.approx((1.8, 2.1))


def test_unknown_derivative_is_a_clear_error():
    spec = spec_of("learjet24")
    with pytest.raises(ParameterError, match="unknown aerodynamic derivative 'CLx'.*CLa"):
        sweep(spec, "CLx", 1.0, 2.0, 3)
    with pytest.raises(ParameterError, match="did you mean 'CLa'"):
        sweep(spec, "cla", 1.0, 2.0, 3)
    with pytest.raises(ParameterError, match="steps"):
        sweep(spec, "CLa", 1.0, 2.0, 1)
    with pytest.raises(ParameterError, match="range"):
        parse_range("-20%", 1.0)


def test_range_that_makes_trim_impossible_names_what_failed():
    spec = spec_of("learjet24")
    with pytest.raises(TrimError, match=r"sweep of Cmde on learjet24: at Cmde = -0.0\d+.*elevator"):
        sweep(spec, "Cmde", *parse_range("-98%:-90%", spec.aero.Cmde), 3)
