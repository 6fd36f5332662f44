"""The candidate fits on a Dask cluster of two worker processes (cluster.py): each fit runs in
a worker, arrives checkpointed in the caller, and a fit whose worker crashes (as an FMU that
takes its process down) fails alone, named, while the others finish."""

from __future__ import annotations

import os
import signal
import sys
import time
from pathlib import Path

import cloudpickle
import pytest

from impactsim.cluster import Cluster
from impactsim.diagnosis.candidates import CandidateFits
from impactsim.diagnosis.checkpoint import Checkpoint
from impactsim.measurement.case import Case

CRASHES = "battery_sag"


class _Fits(CandidateFits):
    """The stage as it is, with a fit that reports where it ran instead of simulating, and one
    that kills its process."""

    def fit_one(self, name: str):  # noqa: ANN201 - a (name, Fitted) pair
        if name == CRASHES:
            os.kill(os.getpid(), signal.SIGSEGV)
        time.sleep(1.0)  # long enough for both workers to take one
        return name, ({}, {"pid": float(os.getpid())}, {}, None)


class _Timed(CandidateFits):
    def fit_one(self, name: str):  # noqa: ANN201
        started = time.monotonic()  # one clock for all processes
        time.sleep(0.05)
        return name, ({}, {"started": started}, {}, None)


class _Unfitted(CandidateFits):
    def fit_one(self, name: str):  # noqa: ANN201
        raise AssertionError(f"{name} fitted again although it was checkpointed")


def _fits(cls: type, ckpt: Checkpoint) -> CandidateFits:
    case = Case("c", Path("."), calibrate=["a"], diagnose=[], holdout=[])
    return cls(case, {"a": None}, {}, {}, {}, {}, {}, simulate=None, ckpt=ckpt,
               max_evaluations=1, refit={}, progress=False)


@pytest.mark.skipif(sys.platform == "win32", reason="SIGSEGV")
def test_candidates_run_in_two_worker_processes_and_a_crash_fails_only_its_own(tmp_path) -> None:
    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers cannot import tests/
    ckpt = Checkpoint(tmp_path / "ck", "sig", resume=False)
    # the first two in flight together (one per worker), the crash last
    names = ["socket_backlash", "jaw_edge_contact", "stribeck_thread", CRASHES]
    with Cluster("local", workers=2) as cluster:
        out = _fits(_Fits, ckpt).fit_all(names, cluster)
    assert list(out) == names
    assert isinstance(out[CRASHES], str) and "worker died" in out[CRASHES]
    pids = {out[n][1]["pid"] for n in names if n != CRASHES}
    assert len(pids) >= 2 and os.getpid() not in pids  # in the workers, both of them
    # every finished fit was checkpointed by the caller: a resumed run fits none of them again
    again = _fits(_Unfitted, Checkpoint(tmp_path / "ck", "sig", resume=True)).fit_all(
        [n for n in names if n != CRASHES], Cluster("sync"))
    assert again == {n: out[n] for n in names if n != CRASHES}
    # ... and the crashed one is tried again (a dead worker is not the fit's result)
    assert ckpt.load(f"candidate_{CRASHES}") is None


def test_candidate_fits_start_in_the_given_order(tmp_path) -> None:
    """The diagnosis hands the costliest fits to the cluster first; with one worker the start
    order is the whole schedule."""
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    names = ["socket_backlash", "battery_sag", "anvil_torsion_mode", "thread_friction_preload",
             "head_misalignment", "a", "b", "c", "d", "e", "f"]
    with Cluster("local", workers=1) as cluster:
        out = _fits(_Timed, Checkpoint(tmp_path / "ck", "sig", resume=False)).fit_all(names, cluster)
    assert sorted(names, key=lambda n: out[n][1]["started"]) == names


def _case_on_a_worker(folder: str) -> dict:
    """A benchmark case as a task: its candidate fits go to the cluster the task runs on."""
    with Cluster("local", workers=2) as cluster:
        out = _fits(_Fits, Checkpoint(Path(folder), "sig", resume=False)).fit_all(
            ["socket_backlash", "jaw_edge_contact"], cluster)
    return {"pid": os.getpid(), "fits": {n: v[1]["pid"] for n, v in out.items()}}


def test_a_case_running_on_the_cluster_fits_its_candidates_on_the_same_cluster(tmp_path) -> None:
    """Cases on a two-process LocalCluster (bench_diagnosis --scheduler), each fitting its
    candidates there too: no cluster inside a worker, the case's task waits outside the
    worker's thread pool, so two cases and their four fits share the two workers."""
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    with Cluster("local", workers=2) as cluster:
        futs = [cluster.client.submit(_case_on_a_worker, str(tmp_path / f"ck{i}"), pure=False)
                for i in range(2)]
        done = [f.result(timeout=120) for f in futs]
        pids = set(cluster.client.run(os.getpid).values())
    used = {d["pid"] for d in done} | {p for d in done for p in d["fits"].values()}
    assert len(pids) == 2 and used <= pids  # the cluster's two processes, no cluster inside
    assert all(set(d["fits"]) == {"socket_backlash", "jaw_edge_contact"} for d in done)
