"""A parked aircraft stays on its wheels in a crosswind with turbulence: the longitudinal
aerodynamics act on the plane-of-symmetry flow (qbar cos^2 beta), the pitching moment is
bounded and continuous past the stall, the alpha-dot terms fade with the attached flow,
and the main gear behind the CG pivots the load nose-down (vehicles/fixedwing/aero.py,
dynamics.py).  Before, the aerosonde parked in an 8 m/s crosswind with light turbulence
was pitched to 90 deg within ~10 s (the linear Cma alpha at alpha = atan2(w, u) of two
gust-sized components, +-180 deg, on the wind's dynamic pressure)."""
import math

import numpy as np
import pytest

from vehicles import Aircraft
from vehicles.fixedwing.aero import aero_wrench_nb, attached_fraction_nb
from vehicles.fixedwing.params import FP_ALPHA_REF, FP_VREF
from vehicles.wind import WindSpec, turbulence_level

from tests.conftest import model_of

G = 9.80665


def _cm(model, alpha, beta=0.0, rho=1.2):
    """Cm at the reference speed (no speed-derivative term)."""
    g = model.spec.geometry
    speed = model.params[FP_VREF]
    my = aero_wrench_nb(model.params, alpha, beta, speed, rho, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)[4]
    return my / (0.5 * rho * speed ** 2 * g.wing_area_m2 * g.mean_chord_m)


@pytest.mark.parametrize("name", ["aerosonde", "trainer", "learjet24"])
def test_pitching_moment_is_linear_attached_and_bounded_continuous_past_the_stall(name):
    model = model_of(name)
    a = model.spec.aero
    small = 0.3 * a.alpha_stall_rad                   # attached: the linear law
    att = attached_fraction_nb(small, a.alpha_stall_rad, a.stall_blend_per_rad)
    assert att > 0.99
    linear = a.Cm0 + a.Cma * small + a.CmTa * (small - model.params[FP_ALPHA_REF])
    stalled = a.Cm0 + a.Cma * math.sin(small) + a.CmTa * (math.sin(small) - math.sin(model.params[FP_ALPHA_REF]))
    assert _cm(model, small) == pytest.approx(att * linear + (1 - att) * stalled, rel=1e-9)
    assert _cm(model, small) == pytest.approx(linear, rel=0.01, abs=1e-3)
    sweep = np.linspace(-math.pi + 1e-6, math.pi - 1e-6, 2001)
    cm = np.array([_cm(model, al) for al in sweep])
    bound = abs(a.Cma) + abs(a.Cm0) + 2.0 * abs(a.CmTa)
    assert np.max(np.abs(cm[np.abs(sweep) > a.alpha_stall_rad + 0.2])) <= bound
    assert np.max(np.abs(cm)) <= bound
    # continuous through +-180 deg (the linear law jumps by 2 pi Cma there)
    assert abs(cm[0] - cm[-1]) < 1e-3
    assert np.max(np.abs(np.diff(cm))) < 0.05


def test_longitudinal_aerodynamics_act_on_the_plane_of_symmetry_flow():
    """Lift, drag and pitching moment scale with cos^2 beta; beta = 0 is unchanged and the
    lateral terms keep the full dynamic pressure."""
    model = model_of("aerosonde")
    p = model.params
    args = (0.08, 20.0, 1.2, 0.1, 0.2, 0.05, 0.02, 0.03, 0.01)
    w0 = np.array(aero_wrench_nb(p, args[0], 0.0, *args[1:]))
    beta = 0.6
    wb = np.array(aero_wrench_nb(p, args[0], beta, *args[1:]))
    k = math.cos(beta) ** 2
    assert wb[[0, 2, 4]] == pytest.approx(k * w0[[0, 2, 4]], rel=1e-12)
    assert wb[[6, 7]] == pytest.approx(k * w0[[6, 7]], rel=1e-12)
    a = model.spec.aero
    g = model.spec.geometry
    qs = 0.5 * 1.2 * 20.0 ** 2 * g.wing_area_m2
    side0 = qs * (a.CYp * 0.1 * g.span_m / 40.0 + a.CYr * 0.05 * g.span_m / 40.0 + a.CYda * 0.03 + a.CYdr * 0.01)
    assert w0[1] == pytest.approx(side0, rel=1e-12)
    assert wb[1] == pytest.approx(side0 + qs * a.CYb * beta, rel=1e-12)


def test_alpha_dot_terms_fade_past_the_stall():
    model = model_of("learjet24")          # the one with CLad and Cmad
    a = model.spec.aero
    assert a.Cmad != 0.0 and a.CLad != 0.0
    _, _, _, _, _, _, kl0, km0 = aero_wrench_nb(model.params, 0.05, 0.0, 200.0, 0.3, 0, 0, 0, 0, 0, 0)
    _, _, _, _, _, _, kl1, km1 = aero_wrench_nb(model.params, a.alpha_stall_rad + 0.3, 0.0, 200.0, 0.3,
                                                0, 0, 0, 0, 0, 0)
    assert abs(km0) > 0.0 and abs(kl0) > 0.0
    assert abs(km1) <= 1e-4 * abs(km0)
    assert abs(kl1) <= 1e-4 * abs(kl0)


def _parked(name, moment_nm=0.0, wind=WindSpec(), seed=0, seconds=5.0):
    model = model_of(name)
    ac = Aircraft(model, wind=wind, seed=seed)
    ac.set_disturbance(moment_body_nm=(0.0, moment_nm, 0.0))
    pitch = []
    for _ in range(int(seconds * 10)):
        ac.run_for(0.1)
        pitch.append(math.degrees(ac.euler[1]))
    return ac, np.array(pitch)


def test_main_gear_pivot_holds_the_nose_down_until_a_moment_beats_the_load():
    """The aerosonde's main wheels are 0.05 m behind the CG: a nose-up moment below
    m g x 0.05 leaves it on its nose wheel, one above it rotates the airframe."""
    model = model_of("aerosonde")
    hold = model.spec.mass_kg * G * model.spec.ground.main_gear_aft_m
    assert hold > 1.0
    _, below = _parked("aerosonde", 0.8 * hold)
    assert np.max(below) == 0.0
    ac, above = _parked("aerosonde", 1.3 * hold, seconds=1.0)
    assert above[-1] > 5.0


@pytest.mark.parametrize("seed,wind_from_deg", [(0, 90.0), (1, 270.0), (2, 0.0)])
def test_parked_aerosonde_stays_on_its_wheels_in_a_crosswind_with_light_turbulence(seed, wind_from_deg):
    ac, pitch = _parked("aerosonde", wind=WindSpec(8.0, wind_from_deg, turbulence_w20_m_s=turbulence_level("light")),
                        seed=seed, seconds=60.0)
    assert ac.on_ground
    assert np.max(pitch) < 1.0, np.max(pitch)
    assert float(np.linalg.norm(ac.position_ned[:2])) < 1.0
