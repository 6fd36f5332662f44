"""One real Dask LocalCluster (2 worker processes) running FMU evaluations."""

from __future__ import annotations

from impactsim.calibration.engine import FmuEngine
from impactsim.calibration.execution import Runner, Task


def test_local_cluster_matches_in_process_and_survives_a_failing_fmu_run():
    engine = FmuEngine(t_settle=0.1)
    tasks = [Task({"socket.k": 15000.0}, "medium", 0.22), Task({"socket.k": 20000.0}, "medium", 0.22),
             Task({"jaws.no_such_parameter": 1.0}, "medium", 0.22)]
    with Runner(engine, scheduler="local", workers=2, progress=False) as r:
        got = r.run(tasks)
    assert got[0].ok and got[1].ok
    assert not got[2].ok and "no_such_parameter" in got[2].error and got[2].attempts == 2
    # a stiffer socket gives higher and shorter pulses (impact contact, states 3a-3c)
    assert got[1].features["peak_mean"] > got[0].features["peak_mean"] + 5.0
    assert got[1].features["width_mean"] < got[0].features["width_mean"]
    with Runner(engine, scheduler="sync", progress=False) as r:
        ref = r.run(tasks[:1])[0]
    assert ref.peaks == got[0].peaks  # same FMU, same inputs: bit-identical in another process
