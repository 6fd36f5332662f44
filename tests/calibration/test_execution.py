"""Runner: checkpoint/resume ends where an uninterrupted run ends; failures are records."""

from __future__ import annotations

import json

import pytest

from impactsim.calibration.config import CalibrationConfig
from impactsim.calibration.execution import CheckpointError, Runner, Task
from impactsim.calibration.reference import Target
from impactsim.calibration.steps import calibrate

from .fake_engine import FakeEngine

CFG = CalibrationConfig.model_validate({
    "format": "impactsim-calibration/1",
    "runs": {"duration": 0.1, "monte_carlo_runs": 3, "seed0": 5},
    "parameters": {"k": {"start": 1.0, "min": 0.2, "max": 5.0, "step": 0.05},
                   "m": {"start": 1.0, "min": 0.2, "max": 5.0, "step": 0.05}},
    "steps": [{"name": "contact", "parameters": ["k"], "targets": ["peak_mean"]},
              {"name": "joint", "parameters": "all", "targets": "all"}],
    "max_nfev": 10,
})
TARGETS = [Target(name="peak_mean", value=100 * (2.0 * 1.5) ** 0.5, sigma=0.5),
           Target(name="width_mean", value=3e-4 * (1.5 / 2.0) ** 0.5, sigma=3e-6)]


class Interrupt(Exception):
    pass


def test_resumed_calibration_ends_where_uninterrupted_does(tmp_path):
    with Runner(FakeEngine(), scheduler="sync", progress=False) as r:
        ref = calibrate(CFG, TARGETS, "medium", r)
    batches = r.batches
    assert batches > 4
    # the fake model is exact: the joint step recovers k = 2, m = 1.5
    assert ref.values["k"] == pytest.approx(2.0, rel=2e-2)
    assert ref.values["m"] == pytest.approx(1.5, rel=2e-2)

    ck = tmp_path / "ck.json"
    k_stop = batches // 2

    def stop(k, runner):  # noqa: ANN001, ANN202
        if k == k_stop:
            raise Interrupt

    eng1 = FakeEngine()
    with pytest.raises(Interrupt), Runner(eng1, checkpoint=ck, scheduler="sync", progress=False,
                                          signature="s", on_batch=stop) as r1:
        calibrate(CFG, TARGETS, "medium", r1)
    assert json.loads(ck.read_text())["batches"] == k_stop
    with pytest.raises(CheckpointError, match="--resume"):
        Runner(FakeEngine(), checkpoint=ck, scheduler="sync", signature="s")
    with pytest.raises(CheckpointError, match="different calibration setup"):
        Runner(FakeEngine(), checkpoint=ck, scheduler="sync", signature="other", resume=True)
    eng2 = FakeEngine()
    with Runner(eng2, checkpoint=ck, scheduler="sync", progress=False, signature="s", resume=True) as r2:
        res = calibrate(CFG, TARGETS, "medium", r2)
    assert res.values == ref.values
    assert res.features == ref.features
    # nothing done twice: the resumed run simulated only what the interrupted one had not
    assert len(eng1.calls) + len(eng2.calls) == r.simulated
    assert r2.batches == batches


def test_failing_evaluation_is_recorded_and_retried_once():
    eng = FakeEngine(fail_if={"k": 3.0})
    with Runner(eng, scheduler="sync", progress=False, retries=1) as r:
        out = r.run([Task({"k": 1.0}, "medium", 0.1), Task({"k": 3.0}, "medium", 0.1)])
    assert out[0].ok and out[0].features["peak_mean"] == pytest.approx(100.0, rel=0.02)
    assert not out[1].ok and "simulated FMU crash" in out[1].error and out[1].attempts == 2
    assert sum(c["k"] == 3.0 for c in eng.calls) == 2
    assert r.failures()[0]["error"].startswith("RuntimeError")


def test_threaded_dask_cluster_gives_the_sync_result():
    tasks = [Task({"k": k}, "medium", 0.1, seed=1) for k in (0.5, 1.0, 2.0)]
    with Runner(FakeEngine(), scheduler="sync", progress=False) as r:
        ref = [e.features for e in r.run(tasks)]
    with Runner(FakeEngine(fail_if={"k": 2.0}), scheduler="threads", workers=2, progress=False) as r:
        got = r.run(tasks)
    assert [e.features for e in got[:2]] == ref[:2]
    assert not got[2].ok
