"""Post-flight figures that do not mislead: yaw across +-180 deg is continuous (no 360 deg
jump, no false 360 deg error), one mode is one colour and its name is not written where
it does not fit, the track says "mission" only with one, and the HTML report has no empty
tables and no raw 16-digit numbers."""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

from autopilot import Mode
from tests.recordings import record
from tools.logs.analyze import analyze
from tools.logs.plots import attitude_traces, mode_bars, near_branch, plot_all, track_title
from tools.logs.reader import FlightLog
from tools.logs.report import write_report
from tools.logs.series import mode_segments, series


@pytest.fixture(scope="module")
def guided_log(tmp_path_factory):
    """GUIDED takeoff, LAND, disarmed on the ground: no mission; LAND spans the disarm."""
    def script(sim):
        sim.wait_ready(60)
        ap = sim.autopilot
        ap.set_mode(Mode.GUIDED)
        ap.arm()
        ap.takeoff(8)
        sim.run_for(10)
        ap.set_mode(Mode.LAND)
        sim.run_until(lambda s: not s.autopilot.armed, 60)
        sim.run_for(3)
    return record(tmp_path_factory.mktemp("guided") / "guided.mcap", 4, script)


def test_near_branch_puts_a_heading_within_half_a_turn_of_the_reference():
    t = np.linspace(0, 1, 5)
    ref = np.radians([170, 185, 200, 360, 540])               # continuous (unwrapped)
    wrapped = np.radians([170, -175, -160, 0, 180])           # the same headings in +-180
    assert np.allclose(near_branch(t, wrapped, t, ref), ref)


def test_yaw_across_180_deg_is_continuous_and_its_error_small(square_log):
    s = series(FlightLog(square_log))
    t_sp, sp, t_est, est, t_tr, truth = attitude_traces(s, 2)
    raw = s.truth["euler_rad"][:, 2]
    assert np.abs(np.diff(raw)).max() > math.radians(300)     # the recording wraps at +-180 deg
    assert np.abs(np.diff(truth)).max() < math.radians(10)    # the plotted truth does not
    for t, y in ((t_sp, sp), (t_est, est)):
        gap = np.abs(y - np.interp(t, t_tr, truth))
        assert gap.max() <= math.pi
        assert np.percentile(gap, 99) < math.radians(20)        # no +180 vs -180 "error" for seconds


def test_one_mode_is_one_colour_and_a_short_mode_has_no_label_on_its_bar(guided_log, square_log):
    flights = [FlightLog(guided_log), FlightLog(square_log)]
    segments = [mode_segments(f, series(f).t0_us) for f in flights]
    assert [n for _, _, n, _ in segments[0]].count("LAND") == 2       # armed, then disarmed
    bars, colour = mode_bars(segments)
    assert [b[2] for b in bars[0]] == ["STABILIZE", "GUIDED", "LAND"]
    assert len(set(colour.values())) == len(colour) and "C3" not in colour.values()   # red is "armed"
    assert all(b[3] for b in bars[0])           # each of these runs for seconds: all labelled
    # a mode of a second in a 100 s strip has no room for its name; the long ones do
    strip = [[(0.0, 40.0, "STABILIZE", False), (40.0, 41.0, "GUIDED", True), (41.0, 100.0, "LAND", True)]]
    labelled = {b[2]: b[3] for b in mode_bars(strip)[0][0]}
    assert labelled == {"STABILIZE": True, "GUIDED": False, "LAND": True}


def test_track_title_mentions_a_mission_only_with_one(guided_log, square_log):
    g, q = FlightLog(guided_log), FlightLog(square_log)
    assert "mission" not in track_title([series(g)], [g])
    assert "with mission waypoints" in track_title([series(q)], [q])


def test_html_report_has_no_empty_tables_and_no_long_numbers(guided_log, tmp_path):
    flight = FlightLog(guided_log)
    figures = plot_all([flight], tmp_path)
    doc = write_report([flight], figures, [analyze(flight)], tmp_path / "report.html").read_text()
    text = re.sub(r'src="data:[^"]*"', "", doc)
    assert "<pre>" not in text and "&quot;" not in text                       # no JSON dump
    assert not re.search(r"\d\.\d{8,}", text)                                 # no 16-digit floats
    for table in re.findall(r"<table>.*?</table>", text, re.S):
        assert "<td>" in table                                               # no header-only table
    assert "none: no attitude or altitude command step" in text
    assert "none: no mission was flown in AUTO" in text
    assert "horizontal rms (m)" in text
