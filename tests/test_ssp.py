"""SSP export: the exported hammer + bar system, run by fmpy's own SSP simulator, gives the
torque pulses of our master at the same step.

fmpy.ssp.simulation.simulate_ssp is a fixed-step Jacobi master with zero-order hold that passes
on the outputs read right after each step and labels each row with the step's start time. Our
master with the same scheme (jacobi, extrapolation 0, exchange 'after_step') drives the same
FMU binaries with the same inputs, so the pulses agree to round-off (relative 1e-6 allowed),
one step apart in time. Our default exchange ('consistent') differs from it by O(step) - several
per cent at 10 us during a 0.3 ms impact - which is why the comparison is at equal scheme."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd

from impactsim.cli import main
from impactsim.config import load_system
from impactsim.master import Settings, run
from impactsim.pulses import detect_pulses
from impactsim.ssp import export_ssp, parameter_set

STEP = 1e-5


def _ours(cs, stop: float):  # noqa: ANN001, ANN202
    spec = cs.spec.model_copy(update={
        "algorithm": "jacobi", "stop_time": stop,
        "settings": Settings(step=STEP, extrapolation=0, exchange="after_step")})
    res = run(spec)
    return detect_pulses(res.time, res[cs.signals["torque"]])


def _fmpy(path: Path, stop: float):  # noqa: ANN202
    rows = simulate_ssp(str(path), stop_time=stop, step_size=STEP, parameter_set=parameter_set(path))
    # a row holds the values at the end of the step that starts at rows["time"]
    return detect_pulses(rows["time"] + STEP, rows["joint.measured_torque"])


def test_exported_bar_system_runs_in_fmpy_with_our_peaks(tmp_path: Path) -> None:
    cs = load_system(speed="medium", joint="bar")
    path = export_ssp(cs, tmp_path / "bar")
    assert path.suffix == ".ssp"
    with zipfile.ZipFile(path) as zf:
        names = set(zf.namelist())
    assert {"SystemStructure.ssd", "resources/parameters.ssv", "resources/HammerMechanism.fmu",
            "resources/HopkinsonBar.fmu"} <= names
    ssd = read_ssd(str(path))  # validates against the SSP 1.0 schema
    assert {c.name for c in ssd.system.elements} == {"hammer", "joint"}

    stop = 0.2  # the first seven impacts
    ours, theirs = _ours(cs, stop), _fmpy(path, stop)
    assert len(ours) >= 6 and len(theirs) == len(ours)
    assert (ours["peak"] > 150.0).sum() >= 5  # real impacts (the first, from rest, is ~110)
    np.testing.assert_allclose(theirs["peak"], ours["peak"], rtol=1e-6)
    np.testing.assert_allclose(theirs["t_peak"], ours["t_peak"], atol=STEP * 1.01)


def test_parameters_and_effects_reach_the_fmus_through_the_ssv(tmp_path: Path) -> None:
    """A non-default parameter and an enabled Boolean effect, written to the .ssv, act in
    fmpy exactly as in our master (the anvil torsion mode raises the peaks, README: 219 vs
    192 N.m at medium)."""
    base = load_system(joint="bar")
    cs = load_system(joint="bar", overrides={"hammer.anvil.anvil_torsion_mode": 1.0,
                                             "hammer.socket.k": 14000.0})
    path = export_ssp(cs, tmp_path / "effect.ssp")
    stop = 0.08  # two impacts
    ours, theirs, plain = _ours(cs, stop), _fmpy(path, stop), _ours(base, stop)
    np.testing.assert_allclose(theirs["peak"], ours["peak"], rtol=1e-6)
    assert abs(ours["peak"].iloc[-1] - plain["peak"].iloc[-1]) > 0.02 * plain["peak"].iloc[-1]


def test_cli_export_ssp(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "hard.ssp"
    assert main(["export-ssp", str(out), "--joint", "hard", "--speed", "fast"]) == 0
    ps = {p.name: p.value for p in parameter_set(out).parameters}
    assert ps["hammer.motor.n0_rpm"] == 16000.0
    assert ps["joint.joint.theta_target"] == pytest.approx(np.pi / 6)
    assert "joint hard" in capsys.readouterr().out
    assert main(["export-ssp", str(out), "--speed", "turbo"]) == 2
    assert "unknown SPEED preset 'turbo'" in capsys.readouterr().err
