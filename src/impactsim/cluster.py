"""Where the long work runs: the calibration's evaluations and the diagnosis' candidate fits go
to a Dask cluster, one option for both (`--scheduler`): a LocalCluster of `workers` processes
on this machine (the default), a threaded LocalCluster, a running scheduler's address
(tcp://host:port, a cluster of many machines), or "sync" (in this process, no Dask).

A task whose worker dies (an FMU that crashes the process) is rescheduled once on another
worker, then reported as failed: the run goes on without it. Work started inside a task of a
cluster (a benchmark case on a worker, whose candidate fits are tasks again) goes to that same
cluster, the waiting task having left its worker's thread pool meanwhile (Dask's
`worker_client`), whatever `scheduler` says but "sync"."""

from __future__ import annotations

from typing import Any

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
        self._seceded: Any = None  # inside a worker: the worker_client context

    @property
    def client(self) -> Any:
        if self._client is not None or self.scheduler == "sync":
            return self._client
        import dask
        from distributed import Client, LocalCluster, worker_client

        if _in_worker():
            self._seceded = worker_client()
            self._client = self._seceded.__enter__()
            return self._client

        dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_FAILURES})
        if self.scheduler in ("local", "threads"):
            self._cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1,
                                         processes=self.scheduler == "local", dashboard_address=":0")
            self._client = Client(self._cluster)
        else:
            self._client = Client(self.scheduler)
        return self._client

    def close(self) -> None:
        if self._seceded is not None:
            self._seceded.__exit__(None, None, None)
            self._client = self._seceded = None
            return
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()
        self._client = self._cluster = None

    def __enter__(self) -> Cluster:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _in_worker() -> bool:
    """Whether this runs inside a task on a Dask worker."""
    try:
        from distributed import get_worker
    except ImportError:
        return False
    try:
        get_worker()
    except ValueError:
        return False
    return True


def add_cluster_options(p: Any, workers: int = 2) -> None:
    """--scheduler and --workers on a command's parser (an argparse.ArgumentParser)."""
    p.add_argument("--scheduler", default="local", help=SCHEDULER_HELP)
    p.add_argument("--workers", type=int, default=workers,
                   help=f"processes of the local cluster (default {workers})")
