"""The embedded CS solver starts a step from the instance's cached evaluation when the importer
has read outputs since the last step (solver.c): that must be exactly the step it would take
without the cache, and an input set in between must discard the cache."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from fmu_driver import get_real, open_fmu, vrs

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
