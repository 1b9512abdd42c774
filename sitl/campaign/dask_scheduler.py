"""The Dask scheduler: the same tasks on a Dask distributed cluster -- a LocalCluster of
single-threaded worker processes when no address is given, or an existing scheduler
(``dask scheduler`` with ``dask worker`` processes on other hosts) at ``--address``.
Needs the optional extra ``pip install -e ".[dask]"``.

Each task is one ``client.submit`` of :func:`sitl.campaign.tasks.run_batch` (plain data
in, rows out: nothing compiled crosses the wire; each worker loads the kernels from its
own cache); results are taken ``as_completed`` and written by the driver.  Dask retries a
task whose worker died on another worker; a task that keeps killing workers
(``KilledWorker``) is split into single flights, and a single flight that does is an error
row.  The flight wall-clock limit is the in-flight one (worker threads cannot be killed).
A worker needs this project importable (the same checkout or install) and the mission
files at the same paths.
"""
from __future__ import annotations

import logging
import socket

from sitl.campaign.flights import FlightOptions, error_row
from sitl.campaign.tasks import Task, run_batch
from skyloop.errors import CampaignError

log = logging.getLogger(__name__)
CONNECT_TIMEOUT_S = 30.0
PROBE_TIMEOUT_S = 5.0


def _probe(address: str) -> None:
    """A quick TCP connect to a ``tcp://HOST:PORT`` scheduler, so a wrong address fails at
    once and before the output directory is made (the client would wait its timeout)."""
    scheme, _, rest = address.rpartition("://")
    if scheme not in ("", "tcp"):
        return
    host, _, port = rest.rpartition(":")
    try:
        with socket.create_connection((host.strip("[]") or "127.0.0.1", int(port)), timeout=PROBE_TIMEOUT_S):
            pass
    except ValueError:
        raise CampaignError(f"--address {address!r}: expected tcp://HOST:PORT") from None
    except OSError as exc:
        raise CampaignError(f"no Dask scheduler at {address}: {exc.strerror or exc}") from None


class DaskScheduler:
    name = "dask"

    def __init__(self, workers: int, address: str | None = None) -> None:
        self.workers, self.address = max(1, int(workers)), address
        if address:
            _probe(address)

    def _client(self):
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise CampaignError("--scheduler dask needs Dask: pip install -e \".[dask]\"") from None
        if self.address:
            try:
                client = Client(self.address, timeout=CONNECT_TIMEOUT_S)
            except (OSError, TimeoutError) as exc:
                raise CampaignError(f"no Dask scheduler at {self.address}: {exc}") from None
            self.workers = len(client.scheduler_info().get("workers", {})) or self.workers
            return client, None
        # dashboard_address=None does not disable the dashboard (dask/distributed#8136): a
        # random port on loopback, as distributed's own tests do, so 8787 never collides
        cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                               dashboard_address=":0", host="127.0.0.1")
        return Client(cluster), cluster

    def run(self, tasks: list[Task], options: FlightOptions, sink) -> None:
        from dask.distributed import KilledWorker, as_completed
        client, cluster = self._client()
        futures: dict = {}
        try:
            for task in tasks:
                futures[self._submit(client, task, options)] = task
            queue = as_completed(list(futures))
            for fut in queue:
                task = futures.pop(fut)
                try:
                    rows = fut.result()
                except KilledWorker as exc:
                    if len(task.flights) > 1:
                        for i, flight in enumerate(task.flights):
                            single = Task(f"{task.task_id}s{i:02d}", [flight])
                            new = self._submit(client, single, options)
                            futures[new] = single
                            queue.add(new)
                        continue
                    rows = [error_row(task.flights[0], options, "crash", f"its Dask workers died: {exc}")]
                except Exception as exc:           # run_batch catches a flight's errors: this is the cluster's
                    log.warning("task %s failed on the cluster: %s", task.task_id, exc)
                    rows = [error_row(f, options, "error", f"Dask task failed: {exc!r}") for f in task.flights]
                sink.rows_arrived(rows)
                sink.task_done(task, rows)
        except KeyboardInterrupt:
            client.cancel(list(futures))
            raise
        finally:
            client.close()
            if cluster is not None:
                cluster.close()

    @staticmethod
    def _submit(client, task: Task, options: FlightOptions):
        return client.submit(run_batch, task.flights, options, key=f"skyloop-flights-{task.task_id}", pure=False)
