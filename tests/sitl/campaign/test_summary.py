"""The campaign summary: Wilson intervals, landing statistics, worst flights with their
commands, and the exit status CI gates on."""
import json
import re

import numpy as np
import pytest
from scipy.stats import binomtest

from sitl.campaign.summary import render, summarise, wilson
from tests.sitl.campaign.helpers import skyloop, small_spec


@pytest.mark.parametrize("k, n", [(0, 1), (1, 1), (38, 40), (40, 40), (0, 50), (7, 13), (1999, 2000)])
def test_wilson_interval_is_scipys(k, n):
    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    assert wilson(k, n) == pytest.approx((ci.low, ci.high), abs=1e-12)


def _row(i, cell, landing, passed=True, status="flown"):
    return {"flight_id": f"f{i:03d}", "cell": cell, "seed": i, "status": status, "passed": passed,
            "exit": "completed" if status == "flown" else None, "failed_criteria": "" if passed else "landing",
            "landing_error_m": landing, "max_tilt_deg": 20.0 + i % 7, "energy_wh": 3.0 + 0.01 * i,
            "error": None if status == "flown" else "worker process died", "log": None,
            "command": f"skyloop fly --seed {i}"}


def test_summary_statistics_per_cell_and_overall():
    rng = np.random.default_rng(1)
    a = [_row(i, "A", float(v)) for i, v in enumerate(rng.rayleigh(0.3, 40))]
    b = [_row(100 + i, "B", float(v), passed=v < 1.0) for i, v in enumerate(rng.rayleigh(0.8, 40))]
    crash = [_row(200, "B", None, passed=False, status="crash")]
    rows = a + b + crash
    s = summarise(rows, {"name": "x", "flights": 81, "min_pass_rate": 0.9, "criteria": {}})
    landed = np.array([r["landing_error_m"] for r in a + b])
    o = s["overall"]
    assert o["flights"] == 81 and o["errors"] == 1 and o["passed"] == sum(r["passed"] for r in rows)
    assert o["landing_error_m"]["n"] == 80
    assert o["cep_m"] == pytest.approx(np.median(landed)) and o["r95_m"] == pytest.approx(np.percentile(landed, 95))
    assert o["landing_error_m"]["max"] == pytest.approx(landed.max())
    assert s["cells"]["A"]["pass_rate"] == 1.0 and s["cells"]["A"]["wilson_95"][1] == 1.0
    assert s["cells"]["B"]["flights"] == 41
    assert s["ok"] is (o["pass_rate"] >= 0.9)
    assert s["worst"][0]["status"] == "crash"                  # an error is the worst
    failed = [w for w in s["worst"] if w["status"] == "flown"]
    assert [w["landing_error_m"] for w in failed] == sorted((w["landing_error_m"] for w in failed), reverse=True)
    text = render(s)
    assert "95 % CI" in text and "skyloop fly --seed 200" in text and "worker process died" in text


def test_an_incomplete_campaign_is_not_ok():
    rows = [_row(i, "A", 0.1) for i in range(3)]
    assert summarise(rows, {"flights": 3, "min_pass_rate": 1.0})["ok"]
    s = summarise(rows, {"flights": 4, "min_pass_rate": 1.0})
    assert not s["ok"] and not s["complete"] and "incomplete" in render(s)


def test_the_exit_status_says_whether_every_criterion_held(tmp_path, capsys):
    strict = small_spec(tmp_path, seeds=1, winds=(0, 8), criteria='landing = "landing_error_m < 0.01"')
    code, stdout, stderr = skyloop(capsys, "campaign", str(strict), "--out", str(tmp_path / "strict"),
                                   "--workers", "2", "--no-report")
    assert code == 1, stderr
    assert "FAIL" in stdout and "skyloop fly --vehicle quad-x" in stdout
    assert re.search(r"2 flown now in [\d.]+ s on 2 workers \([\d.]+ flights/min, -?[\d.]+ % beyond the flights' "
                     r"own time, flights on \d+ % of a core\)", stdout), stdout
    summary = json.loads((tmp_path / "strict" / "summary.json").read_text())
    assert summary["overall"]["passed"] == 0 and not summary["ok"]
    assert all(w["failed_criteria"] == "landing" for w in summary["worst"])
    import pyarrow.parquet as pq
    rows = pq.read_table(tmp_path / "strict" / "flights").to_pylist()
    for r in rows:                          # failed flights keep their log (--keep-logs failed)
        code, stdout, stderr = skyloop(capsys, "info", r["log"], "--json")
        assert code == 0, stderr
        report = json.loads(stdout)["result"]["report"]
        assert report["landing_error_m"] == r["landing_error_m"] and report["exit"] == r["exit"]
