"""The Dask scheduler gives the same rows as the local one: on a real LocalCluster, and on
a `dask scheduler` + `dask worker` pair started as processes, as on other hosts."""
import json
import socket
import subprocess
import sys

import pyarrow.parquet as pq

from sitl.campaign import run
from tests.paths import ROOT
from tests.sitl.campaign.helpers import metrics, skyloop


def test_a_local_cluster_gives_the_same_rows(small_campaign, tmp_path):
    rows = run(small_campaign.spec, tmp_path / "out", workers=2, scheduler="dask").to_pylist()
    assert len(rows) == 2 and metrics(rows) == metrics(small_campaign.rows)
    assert all(r["status"] == "flown" for r in rows)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_for_workers(address: str, n: int, timeout_s: float = 90.0) -> None:
    from dask.distributed import Client
    with Client(address, timeout=timeout_s) as client:
        client.wait_for_workers(n, timeout=timeout_s)


def test_a_scheduler_and_workers_started_by_hand_give_the_same_rows(small_campaign, tmp_path, capsys):
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = [sys.executable, "-m", "dask"]
    procs = [subprocess.Popen(dask + ["scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        procs.append(subprocess.Popen(dask + ["worker", address, "--nworkers", "2", "--nthreads", "1",
                                              "--no-dashboard"], cwd=ROOT,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        _wait_for_workers(address, 2)
        code, stdout, stderr = skyloop(capsys, "campaign", str(small_campaign.spec), "--out", str(tmp_path / "out"),
                                       "--address", address, "--no-report", "--json")
        assert code == 0, stderr
        assert json.loads(stdout)["overall"]["flights"] == 2
        rows = pq.read_table(tmp_path / "out" / "flights").to_pylist()
        assert metrics(rows) == metrics(small_campaign.rows)
        assert len({r["worker"] for r in rows} - {r["worker"] for r in small_campaign.rows}) >= 1
    finally:
        for p in reversed(procs):         # the workers, then the scheduler: a worker whose
            p.terminate()                 # scheduler has gone retries it for seconds on its way out
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()


def test_no_scheduler_at_the_address_is_a_clear_error(small_campaign, tmp_path, capsys):
    code, _, stderr = skyloop(capsys, "campaign", str(small_campaign.spec), "--out", str(tmp_path / "out"),
                              "--address", f"tcp://127.0.0.1:{_free_port()}", "--no-report")
    assert code == 2 and "no Dask scheduler at" in stderr
    assert not (tmp_path / "out").exists()
