"""The embedded CS solver starts a step from the instance's cached evaluation when the importer
has read outputs since the last step (solver.c): that must be exactly the step it would take
without the cache, and an input set in between must discard the cache."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from fmu_driver import get_real, open_fmu, open_logged_cs3, vrs

OUT = ["phi1", "w2", "phi3", "w3", "contact.tau", "contact.d", "Jeff"]


def _run(path: Path, version: int, *, read_every_step: bool, vary_input: bool) -> tuple[np.ndarray, int]:
    refs = vrs(path)
    out = [refs[n] for n in OUT]
    fmu = open_fmu(path, version, cs=True)
    setter = fmu.setReal if version == 2 else fmu.setFloat64
    h, contacts = 1e-5, 0
    for i in range(800):  # 8 ms: through the first impact
        if read_every_step:
            contacts += get_real(fmu, out)[OUT.index("contact.tau")] != 0.0  # fills the cache
        if vary_input:
            setter([refs["tau_in"]], [0.5 + 0.4 * math.sin(i / 37.0)])  # a new f: the cache must go
        fmu.doStep(i * h, h)
    final = np.array(get_real(fmu, out))
    fmu.terminate()
    return final, contacts


@pytest.mark.parametrize("vary_input", [False, True], ids=["constant input", "input set every step"])
def test_a_step_from_the_cached_evaluation_is_the_step_without(fmu_any: tuple[int, Path],
                                                              vary_input: bool) -> None:
    version, path = fmu_any
    cached, contacts = _run(path, version, read_every_step=True, vary_input=vary_input)
    fresh, _ = _run(path, version, read_every_step=False, vary_input=vary_input)
    assert contacts > 0  # the run went through an impact
    assert cached.tobytes() == fresh.tobytes()


def test_outputs_after_a_step_are_a_fresh_evaluation(fmu_any: tuple[int, Path]) -> None:
    """After a step the solver hands its last evaluation to the output cache where it was at the
    step's end point; setting the input to the value it has (which discards the cache) and
    reading again must give the same bits, at every step through impacts and events."""
    version, path = fmu_any
    refs = vrs(path)
    out = [refs[n] for n in OUT]
    fmu = open_fmu(path, version, cs=True)
    setter = fmu.setReal if version == 2 else fmu.setFloat64
    tau = get_real(fmu, [refs["tau_in"]])
    h, contacts = 1e-5, 0
    for i in range(800):
        fmu.doStep(i * h, h)
        kept = np.array(get_real(fmu, out))
        setter([refs["tau_in"]], tau)
        fresh = np.array(get_real(fmu, out))
        assert kept.tobytes() == fresh.tobytes(), f"step {i}"
        contacts += kept[OUT.index("contact.tau")] != 0.0
    assert contacts > 0
    fmu.terminate()


@pytest.mark.parametrize("method", [0, 1, 2], ids=["automatic", "explicit", "rosenbrock"])
def test_an_indicator_leaving_zero_slowly_is_located_where_the_states_resolve_it(fmu3: Path,
                                                                                method: int) -> None:
    """J2 starts exactly at the contact (phi2 = gap, so the indicator is exactly 0) and the
    spring pushes it in at a = 1e4 rad/s²: the penetration 0.5 a t² first shows in phi2 when it
    exceeds half an ulp of 0.01, at t = 1.3e-11 s. The event must be there, not a whole step
    later (a secant from an end at exactly 0 proposes that end again and again: before the
    bisection fallback the search crept by 1e-12 of the step and gave up at the step's end,
    2.98e-6 s, with the contact already 4.4e-8 rad deep)."""
    # spring torque 50 * (0.03 - 0.01) on J2 (1e-4)
    fmu, messages = open_logged_cs3(fmu3, {"phi1_0": 0.03}, method, states={"phi2": 0.01})
    fmu.doStep(0.0, 1e-5)
    fmu.terminate()
    fmu.freeInstance()
    events = [float(m.split("t=")[1]) for m in messages if m.startswith("state event at t=")]
    resolved = math.sqrt(2 * 0.5 * math.ulp(0.01) / 1e4)
    assert events and 0.5 * resolved <= events[0] <= 2 * resolved, (events, resolved)
