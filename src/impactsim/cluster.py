"""Where the long work runs: the calibration's evaluations and the diagnosis' candidate fits go
to a Dask cluster, one option for both (`--scheduler`): a LocalCluster of `workers` processes
on this machine (the default), a threaded LocalCluster, a running scheduler's address
(tcp://host:port, a cluster of many machines), or "sync" (in this process, no Dask).

A task whose worker dies (an FMU that crashes the process) is rescheduled once on another
worker, then reported as failed: the run goes on without it."""

from __future__ import annotations

from typing import Any

SCHEDULERS = ("local", "threads", "sync")
SCHEDULER_HELP = ("where the work runs: local (a Dask LocalCluster of --workers processes, the "
                  "default), threads (one process), sync (no Dask) or a Dask scheduler's address "
                  "(tcp://host:port)")
# a worker killed by a crashing FMU: reschedule once, then report the task as failed
ALLOWED_FAILURES = 1


class Cluster:
    """The Dask client for `scheduler` (module docstring), started on first use; `client` is
    None for "sync". A context manager: the cluster it started is closed on exit."""

    def __init__(self, scheduler: str = "local", workers: int = 2) -> None:
        self.scheduler = scheduler
        self.workers = workers
        self._client: Any = None
        self._cluster: Any = None

    @property
    def client(self) -> Any:
        if self._client is not None or self.scheduler == "sync":
            return self._client
        import dask
        from distributed import Client, LocalCluster

        dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_FAILURES})
        if self.scheduler in ("local", "threads"):
            self._cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1,
                                         processes=self.scheduler == "local", dashboard_address=":0")
            self._client = Client(self._cluster)
        else:
            self._client = Client(self.scheduler)
        return self._client

    def close(self) -> None:
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()
        self._client = self._cluster = None

    def __enter__(self) -> Cluster:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def add_cluster_options(p: Any, workers: int = 2) -> None:
    """--scheduler and --workers on a command's parser (an argparse.ArgumentParser)."""
    p.add_argument("--scheduler", default="local", help=SCHEDULER_HELP)
    p.add_argument("--workers", type=int, default=workers,
                   help=f"processes of the local cluster (default {workers})")
