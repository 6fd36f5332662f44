"""ME and CS trajectories against the independent scipy reference (contact_reference.py)."""

from __future__ import annotations

from pathlib import Path

import fmpy
import numpy as np
import pytest
from contact_reference import NAMES, max_rel_error, reference


def _simulate(path: Path, fmi_type: str, stop: float, interval: float,
              start: dict[str, float] | None = None, **kw: object) -> np.ndarray:
    return fmpy.simulate_fmu(str(path), fmi_type=fmi_type, stop_time=stop,
                             output_interval=interval, start_values=start or {},
                             output=NAMES, **kw)


def _check(result: np.ndarray, params: dict[str, float] | None, bound: float,
           min_contact_samples: int = 20) -> dict[str, float]:
    ref = reference(result["time"], params)
    assert np.count_nonzero(ref["contact.tau"]) >= min_contact_samples, "must sample contacts"
    err = max_rel_error(result, ref)
    assert max(err.values()) <= bound, err
    return err


def test_cs_default_settings_match_reference(fmu_any: tuple[int, Path]) -> None:
    # five impacts in 10 ms, contact stiffness 1e5 N.m/rad on 1e-4 kg.m2
    _check(_simulate(fmu_any[1], "CoSimulation", 0.01, 2e-6), None, 1e-6)


def test_me_cvode_matches_reference(fmu_any: tuple[int, Path]) -> None:
    # CVode's own error at rtol 1e-8 is ~1e-4 after a few impacts (6e-5 at 1e-8, 8e-7 at
    # 1e-10, 5e-8 at 1e-12: it converges to the reference), so the 1e-6 check runs at 1e-12
    result = _simulate(fmu_any[1], "ModelExchange", 0.01, 2e-6, solver="CVode",
                       relative_tolerance=1e-12)
    _check(result, None, 1e-6)


def test_me_cvode_at_1e8_is_within_cvode_accuracy(fmu_any: tuple[int, Path]) -> None:
    result = _simulate(fmu_any[1], "ModelExchange", 0.01, 2e-6, solver="CVode",
                       relative_tolerance=1e-8)
    _check(result, None, 1e-3)


@pytest.mark.parametrize("kc", [1e7, 1e8])
def test_cs_stiff_contact(fmu2: Path, kc: float) -> None:
    # 1e8 N.m/rad on 1e-4 kg.m2: contact lasts ~3 us; the solver must just take small steps
    result = _simulate(fmu2, "CoSimulation", 0.0055, 2.5e-7, {"kc": kc})
    _check(result, {"kc": kc}, 1e-6, min_contact_samples=8)


def test_cs_tolerance_parameter_is_honoured(fmu2: Path) -> None:
    ref_errs = []
    for rtol in (1e-6, 1e-8, 1e-10):
        result = _simulate(fmu2, "CoSimulation", 0.01, 1e-5, {"solver.rtol": rtol})
        ref_errs.append(max(max_rel_error(result, reference(result["time"])).values()))
    assert ref_errs[0] > 10 * ref_errs[1] > 100 * ref_errs[2]


def test_cs_max_step_does_not_change_result(fmu2: Path) -> None:
    a = _simulate(fmu2, "CoSimulation", 0.006, 1e-4)
    b = _simulate(fmu2, "CoSimulation", 0.006, 1e-4, {"solver.max_step": 1e-6})
    assert max(max_rel_error(b, {n: a[n] for n in NAMES}).values()) < 1e-6
