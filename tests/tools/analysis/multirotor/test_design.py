"""The designed attitude and height loops, closed on the full hover linearisation with
python-control, have exactly the poles the design targets; the shipped defaults are the
design's output."""
import control
import numpy as np
import pytest

from autopilot.params import DEFAULTS_DIR, read_parm_file
from tools.analysis.multirotor.design_gains import design_vehicle, parm_text

from tests.conftest import MULTIROTORS

G0 = 9.80665


def closed_loop_poles(design) -> np.ndarray:
    lin = design.linear
    n_states = lin.A.shape[0]
    idx = lin.index
    # plant outputs: angles, rates, height, climb rate, and the roll/pitch accelerations the
    # rate loops' derivative terms use (a proper output: C = A rows, D = B rows)
    rows = ["phi", "theta", "psi", "p", "q", "r", "pd", "w"]
    c = np.vstack([np.eye(n_states)[[idx(s) for s in rows]], lin.A[[idx("p"), idx("q")]]])
    d = np.vstack([np.zeros((len(rows), lin.B.shape[1])), lin.B[[idx("p"), idx("q")]]])
    # demands (roll, pitch, yaw torque; climb acceleration) -> motor commands via the mixer
    mixer = design.command_jacobian.copy()
    mixer[:, 3] *= -design.hover_thrust / G0          # a_down -> collective thrust
    plant = control.ss(lin.A, lin.B @ mixer, c, d @ mixer)
    ax = design.axes
    # controller: integrators z of e = Ka (0 - y) - y', output u = Kp e + Ki z + Kd e'
    loops = [("roll", 0, 3, 8), ("pitch", 1, 4, 9), ("yaw", 2, 5, None), ("height", 6, 7, None)]
    az = np.zeros((4, 4))
    bz = np.zeros((4, 10))
    cz = np.zeros((4, 4))
    dz = np.zeros((4, 10))
    for k, (name, y, yd, ydd) in enumerate(loops):
        a = ax[name]
        bz[k, y], bz[k, yd] = -a.k_angle, -1.0
        cz[k, k] = a.ki
        dz[k, y], dz[k, yd] = -a.kp * a.k_angle, -a.kp
        if ydd is not None:
            dz[k, yd] += -a.kd * a.k_angle
            dz[k, ydd] += -a.kd
    controller = control.ss(az, bz, cz, dz)
    loop = control.feedback(plant, controller, sign=1)
    return np.asarray(loop.poles())


@pytest.mark.parametrize("name", MULTIROTORS)
def test_closed_loop_poles_match_design_targets(name):
    design = design_vehicle(name)
    poles = closed_loop_poles(design)
    for axis in ("roll", "pitch", "yaw", "height"):
        for target in design.axes[axis].target_poles:
            nearest = np.min(np.abs(poles - target))
            assert nearest <= 0.01 * abs(target), f"{axis}: no closed-loop pole near {target}"
    # and nothing unstable beyond the uncontrolled horizontal integrators at zero
    assert np.max(poles.real) < 1e-6


@pytest.mark.parametrize("name", MULTIROTORS)
def test_shipped_defaults_are_the_design(name):
    stored = read_parm_file(DEFAULTS_DIR / f"{name}.parm")
    design = design_vehicle(name)
    for key, value in design.params.items():
        assert stored[key] == pytest.approx(value, rel=1e-5, abs=1e-9), key
    assert parm_text(design).splitlines()[2:] == (DEFAULTS_DIR / f"{name}.parm").read_text().splitlines()[2:]


def test_design_rejects_impossible_targets():
    from tools.analysis.multirotor.design_gains import LoopTarget, design_axis
    with pytest.raises(ValueError, match="too fast"):
        design_axis(0.1, 1.0, LoopTarget(20.0, 0.8))
