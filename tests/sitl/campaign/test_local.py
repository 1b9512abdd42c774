"""The local scheduler: flights in worker processes, one Parquet part per task, resume,
a dead worker or a hung flight as an error row, Ctrl-C and SIGKILL lose nothing."""
import json
import os
import shlex
import signal
import subprocess
import sys
import threading
import time

import pyarrow.parquet as pq
import pytest

import sitl.campaign.local as local
import sitl.campaign.tasks as tasks
from sitl.campaign import run
from sitl.campaign.flights import COLUMNS, run_flight
from sitl.campaign.runner import execute
from skyloop.errors import CampaignError
from tests.paths import ROOT
from tests.sitl.campaign.helpers import metrics, skyloop, small_spec


def test_rows_hold_every_column_and_reproduce_with_their_command(small_campaign, capsys, monkeypatch):
    out, rows = small_campaign.out, small_campaign.rows
    assert len(rows) == 2 and all(r["status"] == "flown" and r["passed"] for r in rows)
    table = pq.read_table(out / "flights")
    assert table.schema.names == list(COLUMNS) and table.num_rows == 2
    assert len(list((out / "flights").glob("part-*.parquet"))) == 2          # one per task
    assert {r["worker"] for r in rows} and len({r["worker"] for r in rows}) == 2
    windy = next(r for r in rows if r["wind_speed_m_s"] > 0)
    words = shlex.split(windy["command"])
    assert words[:2] == ["skyloop", "fly"]
    monkeypatch.chdir(ROOT)
    code, stdout, _ = skyloop(capsys, *words[1:], "--no-log", "--json")
    report = json.loads(stdout)
    assert code == 0
    for key in ("landing_error_m", "max_tilt_deg", "energy_wh", "flight_time_s", "exit"):
        assert report[key] == windy[key], key


def test_a_campaign_reruns_identically_and_resume_of_a_finished_one_flies_nothing(small_campaign, tmp_path):
    again = run(small_campaign.spec, tmp_path / "again", workers=1).to_pylist()
    assert len(again) == 2 and len({r["worker"] for r in again}) == 1
    assert metrics(again) == metrics(small_campaign.rows)
    outcome = execute(small_campaign.spec, tmp_path / "again", workers=1, resume=True)
    assert outcome.flown == 0 and outcome.table.num_rows == 2


def test_an_output_directory_is_not_overwritten_nor_resumed_with_another_spec(small_campaign, tmp_path):
    out = small_campaign.out
    with pytest.raises(CampaignError, match="--resume to finish it"):
        execute(small_campaign.spec, out)
    with pytest.raises(CampaignError, match="differ"):
        execute(small_spec(tmp_path, seeds=3), out, resume=True)


@pytest.mark.parametrize("n, workers", [(216, 2), (216, 1), (37, 4), (5, 2), (1, 2)])
def test_tasks_shrink_to_single_flights_at_the_end(n, workers):
    flights = list(range(n))
    sizes = [len(t.flights) for t in tasks.batches(flights, workers, "x")]
    assert [f for t in tasks.batches(flights, workers, "x") for f in t.flights] == flights   # each once, in order
    assert sizes == sorted(sizes, reverse=True) and max(sizes) <= tasks.MAX_BATCH
    assert sizes[-min(workers, len(sizes)):] == [1] * min(workers, len(sizes))   # the last one per worker: 1 flight
    assert len(sizes) <= 4 * workers * tasks.TASKS_PER_WORKER + n // tasks.MAX_BATCH


def _crash_on(crash: str, hang: str):
    real = run_flight

    def patched(flight, options):
        if flight.flight_id == crash:
            os._exit(7)
        if flight.flight_id == hang:
            time.sleep(3600)
        return real(flight, options)
    return patched


def test_a_dead_worker_or_a_hung_flight_is_an_error_row_and_the_campaign_goes_on(tmp_path, monkeypatch):
    if local._context().get_start_method() != "fork":
        pytest.skip("the patched worker needs fork")
    # the limit a flight must stay under, the hung one's wait: the full suite at load ~10 took
    # a 0.65 s-of-CPU hop past 4 s of wall time (killed as hung)
    spec = small_spec(tmp_path, seeds=5, winds=(0,), wall_timeout_s=10.0)
    from sitl.campaign.grid import flights
    from sitl.campaign.spec import load_spec
    ids = [f.flight_id for f in flights(load_spec(spec))]
    crash, hang = ids[1], ids[3]          # each in the middle of its batch: a flight before and after
    monkeypatch.setattr(local, "run_flight", _crash_on(crash, hang))
    monkeypatch.setattr(local, "HARD_TIMEOUT_GRACE_S", 0.0)
    monkeypatch.setattr(local, "HARD_TIMEOUT_FACTOR", 1.0)
    monkeypatch.setattr(tasks, "TASKS_PER_WORKER", 1)           # one task of five flights
    outcome = execute(spec, tmp_path / "out", workers=1)
    rows = {r["flight_id"]: r for r in outcome.table.to_pylist()}
    assert len(rows) == 5
    died, hung = rows.pop(crash), rows.pop(hang)
    assert died["status"] == "crash" and not died["passed"] and "exit code 7" in died["error"]
    assert hung["status"] == "timeout" and not hung["passed"] and "worker killed" in hung["error"]
    assert all(r["status"] == "flown" and r["passed"] for r in rows.values())
    parts = sorted((tmp_path / "out" / "flights").glob("part-*"))
    # the task cut by the crash, the rest cut by the hang, the rest of that
    assert [pq.read_table(p).column("flight_id").to_pylist() for p in parts] == [ids[:2], ids[2:4], ids[4:]]


def test_a_flight_past_its_wall_clock_limit_is_a_timeout_row(tmp_path):
    outcome = execute(small_spec(tmp_path, seeds=1, winds=(0,), wall_timeout_s=0.3), tmp_path / "out", workers=1)
    (row,) = outcome.table.to_pylist()
    assert row["status"] == "timeout" and "0.3 s exceeded" in row["error"] and not row["passed"]


def _start(spec, out, *extra) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "skyloop", "campaign", str(spec), "--out", str(out),
                             "--workers", "1", *extra], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_parts(out, n: int, proc, timeout_s: float = 120.0) -> None:
    end = time.monotonic() + timeout_s
    while len(list((out / "flights").glob("part-*.parquet"))) < n:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < end, "no task finished"
        time.sleep(0.02)


def _kept(out) -> int:
    return pq.read_table(out / "flights").num_rows


def test_an_interrupted_campaign_resumes_with_no_flight_lost_or_repeated(tmp_path, capsys):
    spec = small_spec(tmp_path, seeds=4, winds=(0,))             # 4 one-flight tasks on 1 worker
    out = tmp_path / "out"
    proc = _start(spec, out)
    _wait_for_parts(out, 1, proc)
    proc.send_signal(signal.SIGINT)                              # Ctrl-C
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "interrupted" in err and "--resume" in err
    first = _kept(out)
    assert 0 < first < 4
    summary = json.loads((out / "summary.json").read_text())    # written in full after the stop
    assert summary["overall"]["flights"] == first and not summary["complete"]
    assert "</html>" in (out / "report.html").read_text()
    proc = _start(spec, out, "--resume", "--no-report")
    _wait_for_parts(out, first + 1, proc)
    proc.kill()                                                  # SIGKILL of the driver
    proc.communicate(timeout=60)          # returns only once its workers are gone too
    second = _kept(out)
    assert first < second < 4
    code, stdout, stderr = skyloop(capsys, "campaign", str(spec), "--out", str(out), "--resume", "--no-report",
                                   "--json")
    assert code == 0, stderr
    summary = json.loads(stdout)
    assert summary["complete"] and summary["overall"]["flights"] == 4
    ids = pq.read_table(out / "flights").column("flight_id").to_pylist()
    assert len(ids) == len(set(ids)) == 4


def test_sigterm_stops_a_campaign_as_ctrl_c_does(tmp_path):
    seen = []

    def late(*_):                                     # a signal after the campaign is harmless
        seen.append("late")
    previous = signal.signal(signal.SIGTERM, late)
    out = tmp_path / "out"
    sent = []

    def kill_after_the_first_flight():
        while not list((out / "flights").glob("part-*.parquet")):
            time.sleep(0.01)
        sent.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGTERM)
    try:
        threading.Thread(target=kill_after_the_first_flight, daemon=True).start()
        outcome = execute(small_spec(tmp_path, seeds=3, winds=(0,)), out, workers=1)
        stopped_s = time.monotonic() - sent[0]
        assert outcome.interrupted and outcome.stop_signal == signal.SIGTERM and 0 < outcome.table.num_rows < 3
        assert stopped_s < 0.5            # the worker in mid-flight is killed, not waited for
        assert signal.getsignal(signal.SIGTERM) is late and not seen     # the handler is put back
    finally:
        signal.signal(signal.SIGTERM, previous)
