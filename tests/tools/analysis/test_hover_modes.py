"""Open-loop hover modes of every multirotor: the zero modes carry honest names and the
split-off pure integrators lose no eigenvalue."""
import numpy as np
import pytest

from tools.analysis.linearize import linearize
from tools.analysis.modes import modes, pure_integrators
from tools.analysis.multirotor.trim import trim_hover

from tests.conftest import MULTIROTORS, model_of

G0 = 9.80665
ZERO_MODES = {"north_integrator": "pn", "east_integrator": "pe", "down_integrator": "pd",
              "yaw_integrator": "psi", "pitch_integrator": "theta", "roll_integrator": "phi"}


@pytest.mark.parametrize("name", MULTIROTORS)
def test_hover_zero_modes_are_position_heading_and_attitude(name):
    model = model_of(name)
    trim = trim_hover(model)
    lm = linearize(model, trim.x, trim.u, trim.env)
    found = modes(lm.A, lm.state_names)
    zero = {m.name: m for m in found if abs(m.eigenvalue) == 0.0}
    assert set(zero) == set(ZERO_MODES), sorted(zero)
    for mode_name, state in ZERO_MODES.items():
        assert zero[mode_name].dominant_states[0] == state
    # the pure integrators are exactly position and heading (nothing depends on them at hover)
    assert {lm.state_names[i] for i in pure_integrators(lm.A)} == {"pn", "pe", "pd", "psi"}
    # the eigenvalues are those of A itself, each conjugate pair listed once
    listed = [m.eigenvalue for m in found] + [m.eigenvalue.conjugate() for m in found if m.eigenvalue.imag > 0]
    ours = np.sort_complex(np.array(listed))
    theirs = np.sort_complex(np.linalg.eigvals(lm.A))
    assert len(ours) == len(theirs)
    assert np.allclose(ours, theirs, atol=1e-6)
    # the pitch zero mode is the held attitude: theta constant drives a steady surge
    # u = -g theta / d_u (seed 000's du/dt = -g theta, plus the linear drag d_u)
    ia, iu = lm.index("theta"), lm.index("u")
    d_u = -lm.A[iu, iu]
    assert lm.A[iu, ia] == pytest.approx(-G0, rel=1e-6)
    v = np.zeros(lm.A.shape[0])
    v[ia], v[iu] = 1.0, -G0 / d_u
    residual = lm.A @ v
    residual[[lm.index("pn"), lm.index("pe"), lm.index("pd")]] = 0.0   # the chain ends in position
    assert np.max(np.abs(residual)) < 1e-6 * G0 / d_u
