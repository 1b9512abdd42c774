"""info, plot (PNGs + HTML), analyze (a step injected in a test flight), bad input, and
`skyloop fly` recording by default."""
from __future__ import annotations

import base64
import json
import math
import re

import numpy as np
import pytest
from matplotlib.image import imread
from mcap.writer import Writer

from skyloop.cli import main
from tests.paths import SQUARE
from tests.recordings import run_cli
from tools.logs.reader import FlightLog

FIGURES = {"attitude", "rates", "altitude", "track", "velocity", "motors", "battery", "wind",
           "estimator", "modes"}


def cli(capsys, *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_info_summarises_channels_events_and_completeness(capsys, square_log):
    code, out, err = cli(capsys, "info", str(square_log))
    assert code == 0 and "complete recording" in out and "TRUNCATED" not in out
    assert re.search(r"/truth\s+skyloop/Truth\s+\d+\s+100\.0", out)
    assert "Arming motors" in out and "Mission complete" in out and "result: completed" in out
    code, out, _ = cli(capsys, "info", str(square_log), "--json")
    s = json.loads(out)
    log = FlightLog(square_log)
    assert s["duration_s"] == pytest.approx(log.duration_s, abs=1e-3) and s["vehicle"] == "quad-x"
    counts = {c["topic"]: c["messages"] for c in s["channels"]}
    assert counts["/truth"] == len(log.table("/truth")) and counts["/mavlink/out"] == len(log.packets("out"))
    kinds = [e["kind"] for e in s["events"]]
    assert kinds.index("armed") < kinds.index("takeoff") < kinds.index("mission_done")


def test_plot_writes_every_figure_and_an_html_report_overlaying_two_flights(capsys, square_log, scripted, tmp_path):
    out = tmp_path / "plots"
    code, stdout, err = cli(capsys, "plot", str(square_log), str(scripted.path), "--out", str(out), "--html")
    assert code == 0, err
    pngs = {p.stem: p for p in out.glob("*.png")}
    assert set(pngs) == FIGURES
    for name, path in pngs.items():
        img = imread(path)
        assert img.ndim == 3 and img.shape[0] > 300 and img.shape[1] > 600, name
        assert img[..., :3].std() > 0.05, name                  # not a blank canvas
    html = (out / "report.html").read_text()
    embedded = re.findall(r'src="data:image/png;base64,([^"]+)"', html)
    assert len(embedded) == len(FIGURES)
    assert all(base64.b64decode(e)[:8] == b"\x89PNG\r\n\x1a\n" for e in embedded)
    assert "square.mcap" in html and "scripted.mcap" in html and "Step responses" in html


def test_analyze_finds_the_injected_roll_step_with_its_true_rise_and_overshoot(capsys, scripted):
    code, out, err = cli(capsys, "analyze", str(scripted.path), "--json")
    assert code == 0, err
    a = json.loads(out)
    rolls = [s for s in a["steps"] if s["axis"] == "roll"]
    up = min(rolls, key=lambda s: abs(s["t_s"] - scripted.step_t_s))
    assert abs(up["t_s"] - scripted.step_t_s) <= 0.03
    assert up["to"] == pytest.approx(math.degrees(scripted.step_rad), abs=1e-6)
    # the same metrics from the test's own 400 Hz record of the true roll angle
    t = np.array(scripted.fine_t_s)
    roll = np.array(scripted.fine_roll)
    sel = (t >= up["t_s"]) & (t <= up["t_s"] + up["window_s"])
    t, roll = t[sel], roll[sel]
    y0, target = roll[0], scripted.step_rad
    frac = (roll - y0) / (target - y0)
    rise = t[np.argmax(frac >= 0.9)] - t[np.argmax(frac >= 0.1)]
    overshoot = max(0.0, frac.max() - 1.0) * 100.0
    assert up["rise_time_s"] == pytest.approx(rise, abs=0.015)
    assert up["overshoot_pct"] == pytest.approx(overshoot, abs=1.5)
    assert 0.05 < up["rise_time_s"] < 1.0 and up["settling_time_s"] is not None
    back = [s for s in rolls if s["t_s"] > up["t_s"] + 1.0]
    assert back and back[0]["to"] == pytest.approx(0.0, abs=1e-9)     # the stick released: a step back
    assert a["estimator"]["samples"] > 1000 and a["estimator"]["horizontal_rms_m"] < 2.0
    assert a["battery"]["used_mah"] > 0 and a["flight_time"]["armed_s"] > 10


def test_analyze_tracking_per_mission_leg(capsys, square_log):
    code, out, _ = cli(capsys, "analyze", str(square_log), "--json")
    a = json.loads(out)
    legs = {leg["seq"]: leg for leg in a["tracking"]}
    assert {2, 3, 4, 5} <= set(legs)
    for seq in (2, 3, 4, 5):
        assert 0 < legs[seq]["horizontal_rms_m"] <= legs[seq]["horizontal_max_m"] < 2.0
        assert legs[seq]["altitude_max_m"] < 2.0
    code, text, _ = cli(capsys, "analyze", str(square_log))
    assert "leg to item 3" in text and "battery: used" in text


def test_analyze_reports_the_filters_innovations_and_test_ratios(capsys, square_log):
    """A calm square: the GPS and baro innovations are small but not zero (noise), and
    no test ratio reaches its gate (sqrt ratio 1) -- what EKF_STATUS_REPORT showed."""
    code, out, _ = cli(capsys, "analyze", str(square_log), "--json")
    e = json.loads(out)["estimator"]
    inn, tr = e["innovation_rms"], e["test_ratio"]
    assert 0.005 < inn["velocity_m_s"] < 0.5 and 0.01 < inn["position_m"] < 1.5 and 0.01 < inn["height_m"] < 1.0
    for name in ("velocity", "position", "height", "compass"):
        assert 0.0 < tr[name]["p95"] <= tr[name]["max"] < 1.0, (name, tr[name])
    code, text, _ = cli(capsys, "analyze", str(square_log))
    assert "filter: innovation rms velocity" in text and "test ratios p95/max velocity" in text


def _foreign_mcap(path):
    with open(path, "wb") as fh:
        w = Writer(fh)
        w.start()
        proto = w.register_schema("acme.Camera", "protobuf", b"\x0a\x00")
        cam = w.register_channel("/camera", "protobuf", proto)
        js = w.register_channel("/notes", "json", w.register_schema("note", "jsonschema", b"{}"))
        for i in range(5):
            w.add_message(cam, i * 1000, b"\x08\x01", i * 1000)
            w.add_message(js, i * 1000, b'{"n": 1}', i * 1000)
        w.finish()


def test_bad_input_is_a_clear_error_never_a_traceback(capsys, tmp_path):
    (tmp_path / "text.mcap").write_text("this is not a flight log\n")
    (tmp_path / "empty.mcap").write_bytes(b"")
    _foreign_mcap(tmp_path / "foreign.mcap")
    cases = [(("info", "text.mcap"), "not an MCAP file"), (("plot", "empty.mcap"), "empty"),
             (("analyze", "missing.mcap"), "cannot read"), (("replay", "text.mcap"), "not an MCAP file"),
             (("export", "empty.mcap", "--tlog", "x.tlog"), "empty"),
             (("plot", "foreign.mcap", "--out", str(tmp_path / "p")), "not a skyloop flight recording"),
             (("analyze", "foreign.mcap"), "not a skyloop flight recording"),
             (("replay", "foreign.mcap"), "no outgoing MAVLink packets"),
             (("export", "foreign.mcap", "--tlog", str(tmp_path / "f.tlog")), "no MAVLink packets")]
    for args, message in cases:
        args = (args[0], str(tmp_path / args[1]), *args[2:])
        code, out, err = cli(capsys, *args)
        assert code == 2 and message in err, (args, err)
        assert "Traceback" not in err + out
    code, out, err = cli(capsys, "info", str(tmp_path / "foreign.mcap"))
    assert code == 0 and "/camera" in out and "not decoded by skyloop" in out
    code, out, err = cli(capsys, "export", str(tmp_path / "foreign.mcap"), "--csv", str(tmp_path / "csv"))
    assert code == 0 and (tmp_path / "csv" / "notes.csv").exists()
    proc = run_cli("info", str(tmp_path / "text.mcap"))           # the real process: exit code 2
    assert proc.returncode == 2 and "Traceback" not in proc.stderr


def test_fly_records_by_default_and_not_with_no_log(tmp_path):
    proc = run_cli("fly", "--mission", str(SQUARE), "--json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    logs = list((tmp_path / "flights").glob("*-quad-x.mcap"))
    assert len(logs) == 1 and re.fullmatch(r"\d{8}T\d{6}Z-quad-x", logs[0].stem)
    report = json.loads(proc.stdout)
    assert report["ok"] and set(report) >= {"items", "landing_error_m", "flight_time_s"}
    log = FlightLog(logs[0])
    assert not log.truncated and json.loads(log.metadata["result"]["report"]) == report
    assert "mission.waypoints" in log.attachments and "vehicle/quad-x.toml" in log.attachments
    assert json.loads(log.metadata["skyloop"]["command_line"])[1:3] == ["fly", "--mission"]
    other = tmp_path / "quiet"
    other.mkdir()
    proc = run_cli("fly", "--mission", str(SQUARE), "--no-log", cwd=other)
    assert proc.returncode == 0 and not list(other.rglob("*.mcap"))
    assert "flight log" not in proc.stdout


def test_fly_that_never_starts_leaves_no_log(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = cli(capsys, "fly", "--vehicle", "no-such-frame", "--mission", str(SQUARE))
    assert code == 2 and "unknown vehicle" in err
    assert not list(tmp_path.rglob("*.mcap"))


def test_leg_altitude_is_tracked_relative_to_home_not_to_the_gps_datum(capsys, square_log):
    """The EKF origin's height is one GPS fix's (EKF3), so the estimate sits off the true
    altitude by that fix's vertical error (seed 5: ~0.18 m) from before takeoff on -- the
    new user's 'height bias on the ground'.  The mission flies heights above home, so the
    legs' altitude error leaves that offset out and shows the controller's tracking."""
    from tools.logs.analyze import home_height_offset_m
    offset = home_height_offset_m(FlightLog(square_log))
    assert 0.1 < abs(offset) < 1.0
    code, out, _ = cli(capsys, "analyze", str(square_log), "--json")
    legs = {leg["seq"]: leg for leg in json.loads(out)["tracking"]}
    for seq in (3, 4, 5):                                     # the level legs of the square
        assert legs[seq]["altitude_rms_m"] < 0.15, legs[seq]
