"""The CS solver's stiff steps (runtime/rosenbrock.c) and the automatic choice between them and
Dormand-Prince (solver.c: choose_method, `solver.method` 0), against the independent scipy
reference of the contact oscillator."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from contact_reference import NAMES, max_rel_error, reference
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave
from fmu_driver import open_logged_cs3, vrs

AUTOMATIC, EXPLICIT, ROSENBROCK = 0, 1, 2


def _run(path: Path, params: dict[str, float], method: int, stop: float, interval: float
         ) -> tuple[dict[str, np.ndarray], list[str]]:
    """FMI 3 CS run sampled every `interval`; returns the samples and the logged messages."""
    refs = vrs(path)
    fmu, messages = open_logged_cs3(path, params, method)
    n = int(round(stop / interval))
    rows = []
    for i in range(n + 1):
        rows.append(fmu.getFloat64([refs[k] for k in NAMES]))
        if i < n:
            fmu.doStep(i * interval, interval)
    fmu.terminate()
    fmu.freeInstance()
    data = np.array(rows)
    out = {k: data[:, j] for j, k in enumerate(NAMES)}
    out["time"] = interval * np.arange(n + 1)
    return out, messages


def _error(res: dict[str, np.ndarray], params: dict[str, float]) -> float:
    ref = reference(res["time"], params)
    assert np.count_nonzero(ref["contact.tau"]) >= 5, "must sample contacts"
    return max(max_rel_error(res, ref).values())


def test_rosenbrock_steps_alone_match_the_reference(fmu3: Path) -> None:
    # five impacts in 10 ms at the default rtol 1e-10: RODAS4 on its own, events included
    res, _ = _run(fmu3, {}, ROSENBROCK, 0.01, 2e-6)
    assert _error(res, {}) <= 1e-6


def test_a_problem_that_is_not_stiff_stays_explicit_bit_for_bit(fmu3: Path) -> None:
    auto, messages = _run(fmu3, {}, AUTOMATIC, 0.01, 2e-6)
    explicit, _ = _run(fmu3, {}, EXPLICIT, 0.01, 2e-6)
    assert not [m for m in messages if "stiff" in m]
    for name in NAMES:
        assert auto[name].tobytes() == explicit[name].tobytes(), name


@pytest.mark.parametrize("params", [{"d3": 300.0}, {"d3": 3000.0}, {"zeta_c": 200.0}],
                         ids=["ground damper -1e6/s", "ground damper -1e7/s", "contact damper"])
def test_automatic_choice_goes_stiff_and_stays_accurate(fmu3: Path, params: dict[str, float]) -> None:
    # a damper on J3 (eigenvalue -d3/J3) or an overdamped contact: Dormand-Prince's steps are
    # stability-limited at the 100 us output interval, so the automatic choice takes RODAS4
    # there and must stay as accurate as the explicit method alone
    auto, messages = _run(fmu3, params, AUTOMATIC, 0.02, 1e-4)
    explicit, _ = _run(fmu3, params, EXPLICIT, 0.02, 1e-4)
    assert any("Rosenbrock steps" in m for m in messages), messages
    assert _error(auto, params) <= max(1e-6, 2.0 * _error(explicit, params))


def test_method_out_of_range_is_refused(fmu3: Path) -> None:
    md = read_model_description(str(fmu3))
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(fmu3)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bad")
    fmu.instantiate()
    with pytest.raises(Exception, match="3"):  # fmpy raises on fmi3Error with the status code
        fmu.setInt32([vrs(fmu3)["solver.method"]], [3])
    fmu.freeInstance()
