"""tools.flights.hover_hold: the hover-hold figure over seeds is the test helper's figure."""
import json

import numpy as np

from tests.autopilot.helpers import airborne, record
from tools.flights.hover_hold import hold_once, main, summarise


def test_hold_once_is_the_closed_loop_tests_measure():
    row = hold_once("quad-x", 3, 5.0, {})
    sim = airborne("quad-x", seed=3)
    p0 = sim.aircraft.position_ned
    _, pos, _ = record(sim, 5.0, every=4)
    assert row["max_m"] == np.max(np.linalg.norm(pos - p0, axis=1))
    assert row["horizontal_max_m"] <= row["max_m"] and row["vertical_max_m"] <= row["max_m"]


def test_summary_and_json(capsys):
    rows = [{"max_m": 0.1, "horizontal_max_m": 0.1, "vertical_max_m": 0.0},
            {"max_m": 0.3, "horizontal_max_m": 0.2, "vertical_max_m": 0.2}]
    s = summarise(rows, 0.2)
    assert (s["within_limit"], s["max_m"]) == (1, 0.3) and abs(s["mean_m"] - 0.2) < 1e-12
    assert main(["--seeds", "1", "--seconds", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["summary"]["seeds"] == 1 and out["seeds"][0]["seed"] == 0
