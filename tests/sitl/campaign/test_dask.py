"""The Dask scheduler gives the same rows as the local one: on a real LocalCluster, and on
a `dask scheduler` + `dask worker` pair started as processes, as on other hosts."""
import json
import socket
import subprocess
import sys
import time

import pytest

from sitl.campaign import run
from tests.paths import ROOT
from tests.recordings import run_cli
from tests.sitl.campaign.helpers import metrics, small_spec



@pytest.fixture(scope="module")
def local_rows(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("local")
    return run(small_spec(tmp, seeds=1), tmp / "out", workers=2).to_pylist()


def test_a_local_cluster_gives_the_same_rows(local_rows, tmp_path):
    rows = run(small_spec(tmp_path, seeds=1), tmp_path / "out", workers=2, scheduler="dask").to_pylist()
    assert len(rows) == 2 and metrics(rows) == metrics(local_rows)
    assert all(r["status"] == "flown" for r in rows)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_for_workers(address: str, n: int, timeout_s: float = 90.0) -> None:
    from dask.distributed import Client
    with Client(address, timeout=timeout_s) as client:
        client.wait_for_workers(n, timeout=timeout_s)


def test_a_scheduler_and_workers_started_by_hand_give_the_same_rows(local_rows, tmp_path):
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = [sys.executable, "-m", "dask"]
    procs = [subprocess.Popen(dask + ["scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        time.sleep(1.0)
        procs.append(subprocess.Popen(dask + ["worker", address, "--nworkers", "2", "--nthreads", "1",
                                              "--no-dashboard"], cwd=ROOT,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        _wait_for_workers(address, 2)
        proc = run_cli("campaign", str(small_spec(tmp_path, seeds=1)), "--out", str(tmp_path / "out"),
                       "--address", address, "--no-report", "--json", timeout=300)
        assert proc.returncode == 0, proc.stderr
        assert json.loads(proc.stdout)["overall"]["flights"] == 2
        import pyarrow.parquet as pq
        rows = pq.read_table(tmp_path / "out" / "flights").to_pylist()
        assert metrics(rows) == metrics(local_rows)
        assert len({r["worker"] for r in rows} - {r["worker"] for r in local_rows}) >= 1
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()


def test_no_scheduler_at_the_address_is_a_clear_error(tmp_path):
    proc = run_cli("campaign", str(small_spec(tmp_path, seeds=1)), "--out", str(tmp_path / "out"),
                   "--address", f"tcp://127.0.0.1:{_free_port()}", "--no-report")
    assert proc.returncode == 2 and "no Dask scheduler at" in proc.stderr
    assert not (tmp_path / "out").exists()
