"""The learjet24 data file: imperial data converted once, the corrections to seed 004
written down and checked against physics, and the flight condition self-consistent."""
import math

import numpy as np
import pytest

from vehicles.atmosphere import isa
from vehicles.fixedwing.loader import FT_M, LBF_N, SLUG_KG

from tests.conftest import spec_of


@pytest.fixture(scope="module")
def spec():
    return spec_of("learjet24")


def test_imperial_values_converted_once_and_kept(spec):
    assert spec.source_value("body.weight_lbf") == 13000
    assert spec.mass_kg == pytest.approx(13000 * LBF_N / 9.80665)
    assert spec.geometry.wing_area_m2 == pytest.approx(230 * FT_M ** 2)
    assert spec.geometry.span_m == pytest.approx(34 * FT_M)
    assert spec.condition.speed_m_s == pytest.approx(677 * FT_M)
    assert spec.condition.dynamic_pressure_pa == pytest.approx(134.6 * LBF_N / FT_M ** 2)
    slug_ft2 = SLUG_KG * FT_M ** 2
    assert spec.inertia[1, 1] == pytest.approx(18800 * slug_ft2)
    assert spec.inertia[0, 2] == pytest.approx(-1300 * slug_ft2)   # tensor holds -Ixz
    assert spec.condition.alpha_rad == pytest.approx(math.radians(2.7))


def test_flight_condition_is_40000_ft_mach_07(spec):
    c = spec.condition
    assert c.altitude_m == pytest.approx(40000 * FT_M, abs=60.0)
    a = isa(c.altitude_m).speed_of_sound_m_s
    assert c.speed_m_s / a == pytest.approx(c.mach, rel=0.005)
    # steady lift coefficient needed by the weight vs the data's CL1 (note 8 of the file)
    assert spec.derived()["CL_level_at_condition"] == pytest.approx(0.420, abs=0.001)
    assert c.CL1 == 0.41


def test_side_force_due_to_sideslip_is_negative(spec):
    """Seed 004's 'Cyb=--0.73' (+0.73) would push the airplane into the sideslip."""
    assert spec.aero.CYb == -0.73
    assert spec.aero.Cnb > 0.0 and spec.aero.Clb < 0.0       # weathercock and dihedral stable


def test_cmq_and_cnr_follow_table1_table4_not_the_listings(spec):
    q, s, c, v = 134.6, 230.0, 7.0, 677.0
    assert q * s * c * c * spec.aero.Cmq / (2 * 18800 * v) == pytest.approx(-0.9237, abs=1e-4)
    assert spec.aero.Cmq != -18.6 and spec.aero.Cnr != -0.24


def test_inertia_is_a_rigid_body_tensor(spec):
    eig = np.linalg.eigvalsh(spec.inertia)
    assert eig[0] + eig[1] >= eig[2]
    seed = np.array([[28000, 0, -1300], [0, 18800, 0], [-1300, 0, 47000]]) * SLUG_KG * FT_M ** 2
    seed_eig = np.linalg.eigvalsh(seed)
    assert seed_eig[0] + seed_eig[1] < seed_eig[2]           # the seed's is not one
    assert spec.source_value("body.izz_slug_ft2") == 46600


def test_drag_intercept_reproduces_cd1_and_thrust_law_reproduces_xtu(spec):
    a = spec.aero
    assert a.CD0 + a.CDa * spec.condition.alpha_rad == pytest.approx(spec.condition.CD1, abs=2e-5)
    c = spec.condition
    k_v = spec.propulsion.speed_exponent
    assert k_v * c.CTx1 == pytest.approx(-0.07 + 2 * c.CTx1)      # (V/T) dT/dV = (CTxu+2CTx1)/CTx1


def test_lift_and_moment_at_the_reference_are_the_data_steady_state(spec):
    """CL0, CLa, Cm0, Cma, Cmde, CLde are consistent with CL1 = 0.41 and Cm1 = 0 at 2.7 deg."""
    a, alpha = spec.aero, spec.condition.alpha_rad
    de = -(a.Cm0 + a.Cma * alpha) / a.Cmde
    assert a.CL0 + a.CLa * alpha + a.CLde * de == pytest.approx(0.41, abs=0.005)
