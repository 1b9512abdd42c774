"""The HTML report and `skyloop campaign report DIR`, rebuilt from the Parquet alone."""
import json
import re

from sitl.campaign.report import write_report
from sitl.campaign.results import read_manifest
from sitl.campaign.summary import summarise
from tests.sitl.campaign.helpers import skyloop


def _images(page: str) -> int:
    return len(re.findall(r'<img alt="[^"]+" src="data:image/png;base64,', page))


def test_campaign_report_rebuilds_summary_and_html_from_the_parquet(small_campaign, capsys):
    out, rows = small_campaign.out, small_campaign.rows
    assert not (out / "summary.json").exists()          # the library call writes rows only
    expected = summarise(rows, read_manifest(out))
    code, stdout, stderr = skyloop(capsys, "campaign", "report", str(out), "--json")
    assert code == (0 if expected["ok"] else 1), stderr
    assert json.loads(stdout) == json.loads(json.dumps(expected))
    assert json.loads((out / "summary.json").read_text()) == json.loads(stdout)
    page = (out / "report.html").read_text()
    assert _images(page) == 4                       # pass rates, scatter, histograms, worst flight
    for r in rows:
        assert r["cell"] in page
    worst = next(w for w in expected["worst"] if w["status"] == "flown")
    assert worst["command"] in page and "did not repeat" not in page


def test_the_report_shows_error_rows_and_a_missing_directory_is_an_error(small_campaign, tmp_path, capsys):
    rows = small_campaign.rows
    broken = dict(rows[0], flight_id="ffffffff-00000", status="crash", error="worker process died (exit code -9)",
                  exit=None, landing_error_m=None, landing_n_m=None, landing_e_m=None, max_tilt_deg=None,
                  energy_wh=None, passed=False, failed_criteria="crash")
    summary = summarise(rows + [broken], {"name": "x", "flights": 3})
    page = write_report(tmp_path, rows + [broken], summary, cwd=None).read_text()
    assert "worker process died (exit code -9)" in page and _images(page) == 3
    code, _, stderr = skyloop(capsys, "campaign", "report", str(tmp_path / "nothing"))
    assert code == 2 and "not a campaign directory" in stderr
