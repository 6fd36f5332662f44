"""The adaptive loop in C (master/cosim_loop.c) against its specification, the Python loop of
adaptive.py over the same FlatCoupler: every recorded sample, step size and error estimate bit
for bit, with FMI 2 and FMI 3 FMUs, a stop condition, and a failing FMU named as before."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from impactsim.config import REPO_ROOT, load_system
from impactsim.master import CoSimulationError, Result, run
from impactsim.master.cosim_loop import _loop


def _both(spec) -> tuple[Result, Result]:  # noqa: ANN001
    st = spec.settings
    py = run(spec.model_copy(update={"settings": st.model_copy(update={"compiled": False})}))
    c = run(spec.model_copy(update={"settings": st.model_copy(update={"compiled": True})}))
    return py, c


def _assert_identical(a: Result, b: Result) -> None:
    assert a.macro_steps == b.macro_steps and a.rejected_steps == b.rejected_steps
    np.testing.assert_array_equal(a.time, b.time)
    np.testing.assert_array_equal(a.step_sizes, b.step_sizes)
    np.testing.assert_array_equal(a.error_estimates, b.error_estimates)
    assert set(a.signals) == set(b.signals)
    for k in a.signals:
        np.testing.assert_array_equal(a.signals[k], b.signals[k], err_msg=k)
    assert a.info == b.info


def test_gcc_builds_the_loop() -> None:
    assert _loop() is not None  # gcc is part of the toolchain: the C loop must be in use


def test_bar_run_is_bit_for_bit_the_python_loop() -> None:
    cs = load_system(joint="bar")
    # the recorded signals include locals read from the FMU (jaws.e), not only exchanged ones
    spec = cs.spec.model_copy(update={"stop_time": 0.06, "outputs": [*cs.spec.outputs, "hammer.jaws.e"]})
    py, c = _both(spec)
    _assert_identical(py, c)
    assert py.rejected_steps > 10 and py[cs.signals["torque"]].max() > 100  # impacts, rollbacks
    assert py.info["stability_caps"] > 0  # the stability guard took part


def test_stop_condition_and_fmi3_are_bit_for_bit(tmp_path: Path) -> None:
    text = (REPO_ROOT / "configs" / "system.yaml").read_text()
    text = text.replace("hammer: fmus/HammerMechanism.fmu", "hammer: fmus/HammerMechanism_fmi3.fmu")
    text = text.replace("fmu: fmus/BoltedJoint.fmu", "fmu: fmus/BoltedJoint_fmi3.fmu")
    (tmp_path / "cc2.yaml").write_text((REPO_ROOT / "configs" / "cc2.yaml").read_text())
    (tmp_path / "system.yaml").write_text(text)
    cs = load_system(tmp_path / "system.yaml", joint="bolted")
    assert cs.infos["hammer"].fmi_version.startswith("3")
    # stop early: preload 2 kN is reached after the first impacts
    spec = cs.spec.model_copy(update={"stop_when": cs.spec.stop_when.model_copy(update={"value": 2000.0})})
    py, c = _both(spec)
    _assert_identical(py, c)
    assert c.info["stop_reason"] == "condition" and c[cs.signals["preload"]][-1] >= 2000.0
    # a stop 5 ms after the preload first reaches 2 kN: the first point past that, in both loops
    later = spec.model_copy(update={"stop_when": spec.stop_when.model_copy(update={"after": 5e-3})})
    py, c = _both(later)
    _assert_identical(py, c)
    preload = c[cs.signals["preload"]]
    held = c.time[np.flatnonzero(preload >= 2000.0)[0]]
    assert c.time[-1] >= held + 5e-3 > c.time[-2] and c.info["stopped_at"] == c.time[-1]


def test_a_failing_fmu_is_named_with_its_call_and_time() -> None:
    cs = load_system(joint="bar", overrides={"hammer.jaws.h": 0.0})
    spec = cs.spec.model_copy(update={"stop_time": 0.05})
    messages = []
    for compiled in (False, True):
        with pytest.raises(CoSimulationError) as e:
            run(spec.model_copy(update={"settings": spec.settings.model_copy(update={"compiled": compiled})}))
        messages.append(str(e.value))
    assert messages[0] == messages[1] and "FMU 'hammer'" in messages[0] and "doStep" in messages[0]
