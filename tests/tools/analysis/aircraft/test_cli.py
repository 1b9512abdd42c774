"""The aircraft commands end to end: trim, linearize, modes, response, sweep, design."""
import json
import math

import pytest

from skyloop.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def run_json(capsys, *argv):
    code, out, err = run(capsys, *argv, "--json")
    assert code == 0, err
    return json.loads(out)


def test_trim_json_and_table(capsys):
    d = run_json(capsys, "trim", "--vehicle", "learjet24")
    assert d["kind"] == "fixedwing" and d["condition"] == "straight and level"
    assert d["alpha_deg"] == pytest.approx(2.76, abs=0.01)
    assert 0.0 < d["throttle"] < 1.0 and d["residual_m_s2"] < 1e-7
    code, out, _ = run(capsys, "trim", "--vehicle", "aerosonde", "--airspeed", "22", "--altitude", "300")
    assert code == 0 and "22.00 m/s, 300 m" in out and "throttle" in out


def test_modes_json_has_the_five_aircraft_modes(capsys):
    d = run_json(capsys, "modes", "--vehicle", "learjet24")
    assert d["vehicle"] == "learjet24"
    names = {m["name"] for m in d["modes"]}
    assert names == {"short_period", "phugoid", "dutch_roll", "roll", "spiral"}
    for m in d["modes"]:
        assert set(m) >= {"name", "eigenvalue", "wn_rad_s", "zeta", "tau_s", "time_to_half_s",
                          "time_to_double_s"}
    sp = next(m for m in d["modes"] if m["name"] == "short_period")
    assert sp["wn_rad_s"] == pytest.approx(2.82, rel=0.01) and sp["eigenvalue"][1] > 0
    # multirotors still go through the foundation's path
    d = run_json(capsys, "modes", "--vehicle", "quad-x")
    assert d["vehicle"] == "quad-x" and d["modes"]


def test_linearize_full_and_decoupled(capsys):
    d = run_json(capsys, "linearize", "--vehicle", "learjet24")
    assert len(d["states"]) == 16 and d["inputs"] == ["elevator", "aileron", "rudder", "throttle"]
    d = run_json(capsys, "linearize", "--vehicle", "learjet24", "--decoupled")
    assert d["longitudinal"]["states"] == ["u", "alpha", "q", "theta"]
    assert d["longitudinal"]["outputs"] == ["a_z", "u", "alpha", "q", "theta", "gamma"]
    assert d["lateral"]["inputs"] == ["aileron", "rudder"]
    assert d["lateral"]["A"][0][0] == pytest.approx(-0.0826, abs=2e-4)     # Y_beta', corrected sign
    code, out, _ = run(capsys, "linearize", "--vehicle", "aerosonde", "--decoupled")
    assert code == 0 and "longitudinal: x = [u, alpha, q, theta]" in out


def test_response_with_nonlinear_overlay_and_plot(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    png = tmp_path / "doublet.png"
    code, out, err = run(capsys, "response", "--vehicle", "learjet24", "--input", "elevator-doublet",
                         "--duration", "8", "--plot", str(png), "--nonlinear")
    assert code == 0, err
    assert png.stat().st_size > 10_000 and "nonlinear" in out
    d = run_json(capsys, "response", "--vehicle", "aerosonde", "--input", "step:rudder:1",
                 "--duration", "2")
    assert d["axis"] == "lateral" and len(d["time_s"]) == 101 and "nonlinear" not in d


def test_sweep_json_and_plot(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    png = tmp_path / "sweep.png"
    d = run_json(capsys, "sweep", "--vehicle", "learjet24", "--param", "CLa", "--range",
                 "-20%:+20%", "--steps", "3", "--plot", str(png))
    assert [p["value"] for p in d["points"]] == pytest.approx([4.672, 5.84, 7.008])
    assert d["points"][2]["short_period_zeta"] > d["points"][0]["short_period_zeta"]
    assert png.exists()


def test_design_prints_gains_and_closed_loop_modes(capsys):
    d = run_json(capsys, "design", "--vehicle", "learjet24", "--loop", "yaw-damper", "--place",
                 "--zeta", "0.5")
    dr = next(m for m in d["closed_loop_modes"] if m["name"] == "dutch_roll")
    assert dr["zeta"] == pytest.approx(0.5, abs=1e-6)
    assert set(d["gains"]) == {"beta", "p", "r", "phi"} and d["gains"]["r"] < 0.0
    code, out, _ = run(capsys, "design", "--vehicle", "aerosonde", "--loop", "pitch-attitude",
                       "--lqr", "--weights", "theta=5,q=0.5")
    assert code == 0 and "K_theta" in out and "closed loop:" in out


@pytest.mark.parametrize("argv, message", [
    (("sweep", "--param", "CLx"), "unknown aerodynamic derivative 'CLx'"),
    (("sweep", "--param", "Cmde", "--range", "-99%:-95%", "--steps", "2"), "sweep of Cmde"),
    (("trim", "--vehicle", "learjet24", "--airspeed", "60"), "cannot trim at 60.00 m/s"),
    (("response", "--vehicle", "quad-x"), "needs a fixed-wing vehicle"),
    (("response", "--input", "flap-doublet"), "input 'flap-doublet'"),
    (("design", "--weights", "zeta=3"), "LQR weight on unknown state 'zeta'"),
])
def test_bad_input_exits_2_with_a_clear_message(capsys, argv, message):
    code, _, err = run(capsys, *argv)
    assert code == 2 and message in err


def test_default_lqr_yaw_damper_damps_the_dutch_roll(capsys):
    """A yaw damper worth the name: dutch-roll zeta 0.035 -> ~0.5 at about the same
    frequency, with a rudder gain of order 1 rad per rad/s."""
    d = run_json(capsys, "design", "--vehicle", "learjet24", "--loop", "yaw-damper", "--lqr")
    before = next(m for m in d["open_loop_modes"] if m["name"] == "dutch_roll")
    after = next(m for m in d["closed_loop_modes"] if m["name"] == "dutch_roll")
    assert before["zeta"] < 0.05 and 0.3 < after["zeta"] < 0.7
    assert after["wn_rad_s"] == pytest.approx(before["wn_rad_s"], rel=0.1)
    assert -2.0 < d["gains"]["r"] < -0.5
    assert all(m["eigenvalue"][0] < 0.0 for m in d["closed_loop_modes"])


def test_response_prints_in_the_units_of_its_plot(capsys):
    """The text table and the plot agree: degrees, deg/s and g (the JSON stays SI)."""
    d = run_json(capsys, "response", "--vehicle", "learjet24", "--input", "elevator-doublet", "--duration", "8")
    code, out, _ = run(capsys, "response", "--vehicle", "learjet24", "--input", "elevator-doublet",
                       "--duration", "8")
    assert code == 0
    rows = {line.split()[0]: line.split() for line in out.splitlines()[2:]}
    assert rows["a_z"][1] == "(g)" and rows["alpha"][1] == "(deg)" and rows["q"][1] == "(deg/s)"
    peak_g = max(abs(v) for v in d["linear"]["a_z"]) / 9.80665
    assert float(rows["a_z"][2]) == pytest.approx(peak_g, rel=1e-3)
    peak_deg = math.degrees(max(abs(v) for v in d["linear"]["alpha"]))
    assert float(rows["alpha"][2]) == pytest.approx(peak_deg, rel=1e-3)


def test_sweep_plot_axes_show_plain_numbers_and_a_flat_line_for_a_flat_figure(tmp_path):
    pytest.importorskip("matplotlib")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from tools.analysis.aircraft.plots import _plain_axis
    fig = Figure()
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    ys = [4.7131 + 1e-5 * k for k in range(11)]          # the Dutch roll vs CLa: varies by 2e-5
    ax.plot(range(11), ys)
    _plain_axis(ax, ys)
    fig.canvas.draw()
    assert ax.yaxis.get_major_formatter().get_offset() == ""
    lo, hi = ax.get_ylim()
    assert hi - lo >= 0.009 * 4.7131 and lo < min(ys) and hi > max(ys)


def test_closed_loop_modes_are_named_after_the_open_loop_mode_they_grew_out_of(capsys):
    """Feedback moves poles past one another: a strong yaw damper splits the dutch roll
    into fast real poles (~0.05 s) -- no 'spiral'; bank feedback couples roll and spiral into
    an oscillation, which keeps its roll/phi shape -- and the dutch roll keeps its name."""
    d = run_json(capsys, "design", "--vehicle", "aerosonde", "--loop", "yaw-damper", "--lqr")
    fast = [m for m in d["closed_loop_modes"] if m["tau_s"] is not None and m["tau_s"] < 0.1]
    assert fast and all("spiral" not in m["name"] for m in fast)
    assert {m["name"] for m in fast} == {"roll", "dutch_roll_real"}
    d = run_json(capsys, "design", "--vehicle", "learjet24", "--loop", "roll-attitude", "--lqr")
    named = {m["name"]: m for m in d["closed_loop_modes"]}
    assert set(named) == {"dutch_roll", "roll_spiral_oscillation"}
    assert named["dutch_roll"]["dominant_states"][:2] in (["r", "beta"], ["beta", "r"])
    assert named["roll_spiral_oscillation"]["dominant_states"][0] in ("p", "phi")
