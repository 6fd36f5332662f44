"""SystemSpec.stop_when: every algorithm ends at the first communication point where the
condition holds, on the two-mass oscillator whose crossing time is known exactly."""

from __future__ import annotations

import numpy as np
import pytest
from master_systems import exact_two_mass, two_mass
from pydantic import ValidationError

from impactsim.master import StopCondition, SystemSpec, run

LEVEL = 0.04  # b.phi rises from 0 towards ~0.07 in the first swing


def _first_crossing() -> float:
    t = np.linspace(0.0, 0.5, 500_001)
    phi2 = exact_two_mass(t)[:, 2]
    k = int(np.argmax(phi2 >= LEVEL))
    return float(t[k])


@pytest.mark.parametrize("algorithm,settings", [
    ("jacobi", {"step": 1e-3, "extrapolation": 1}),
    ("gauss_seidel", {"step": 1e-3}),
    ("adaptive", {"step": 1e-3, "rtol": 1e-5}),
    ("strong", {"step": 1e-3, "solver_rtol": 1e-10}),
])
def test_run_stops_at_first_point_where_condition_holds(fmus, algorithm: str,
                                                        settings: dict) -> None:
    spec = two_mass(fmus, algorithm, stop_time=1.0, **settings)
    # b.w is not among the outputs: the condition's signal is recorded anyway
    spec = spec.model_copy(update={"stop_when": StopCondition(signal="b.phi", op=">=",
                                                              value=LEVEL)})
    spec_w = spec.model_copy(update={"outputs": ["a.phi"], "stop_when": StopCondition(
        signal="b.phi", op=">=", value=LEVEL)})
    res, res_w = run(spec), run(spec_w)
    t_cross = _first_crossing()
    assert res.info["stop_reason"] == "condition"
    assert res.info["stopped_at"] == res.time[-1]
    phi = res["b.phi"]
    assert phi[-1] >= LEVEL and np.all(phi[:-1] < LEVEL)
    # the stop is the first recorded point past the true crossing: within one step of it
    h_last = res.time[-1] - res.time[-2]
    assert t_cross - 1e-4 <= res.time[-1] <= t_cross + h_last + 1e-4
    assert "b.phi" in res_w.signals and res_w.time[-1] == res.time[-1]
    assert np.array_equal(res_w["b.phi"], phi)


def test_condition_never_met_runs_to_stop_time(fmus) -> None:
    spec = two_mass(fmus, "jacobi", stop_time=0.2, step=1e-3).model_copy(
        update={"stop_when": StopCondition(signal="b.phi", op=">", value=1.0)})
    res = run(spec)
    assert res.info["stop_reason"] == "stop_time"
    assert res.info["stopped_at"] == pytest.approx(0.2)
    assert res.macro_steps == 200


def test_less_than_and_macro_step_count(fmus) -> None:
    # a.phi starts at 0.1 and swings down: '<' ends the run on the way down
    spec = two_mass(fmus, "jacobi", stop_time=1.0, step=1e-3).model_copy(
        update={"stop_when": StopCondition(signal="a.phi", op="<", value=0.0)})
    res = run(spec)
    assert res["a.phi"][-1] < 0.0 <= res["a.phi"][-2]
    assert res.macro_steps == len(res.time) - 1


def test_stop_condition_on_unknown_instance_is_rejected(fmus) -> None:
    with pytest.raises(ValidationError, match="stop_when signal 'joint.preload'"):
        SystemSpec.model_validate(
            {**two_mass(fmus, "jacobi").model_dump(),
             "stop_when": {"signal": "joint.preload", "op": ">=", "value": 25000.0}})
    with pytest.raises(ValidationError):
        StopCondition(signal="preload", op=">=", value=1.0)
    with pytest.raises(ValidationError):
        StopCondition(signal="b.phi", op="==", value=1.0)
