"""Calibration on measurement bundles with a small budget (the diagnosis' base calibration): the
reduced configuration, the choice of bundle and what the engine's recording does to the pulses
it measures (the calibration's run is covered by tests/diagnosis/test_base_calibration.py)."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import numpy as np
import pytest

from impactsim.calibration.bundles import (
    DEFAULT_PARAMETERS,
    bundle_engine,
    calibrate_bundles,
    choose_bundle,
    diagnosis_config,
)
from impactsim.calibration.reference import ReferenceError, bundle_targets


def test_reduced_config_orders_timing_before_contact_and_has_no_monte_carlo() -> None:
    cfg = diagnosis_config(max_nfev=2, duration=0.3)
    assert list(cfg.parameters) == list(DEFAULT_PARAMETERS)
    steps = {s.name: s for s in cfg.steps}
    assert [s.name for s in cfg.steps] == ["spring relaxation and re-acceleration", "impact contact"]
    assert steps["impact contact"].parameters == ["socket.k", "jaws.c"]
    assert steps["spring relaxation and re-acceleration"].parameters == ["spring.F0", "motor.d_m"]
    assert not any(s.monte_carlo for s in cfg.steps) and cfg.scatter_draws == {}
    assert cfg.max_nfev == 2 and cfg.runs.duration == 0.3
    # motor.d_m's start is the model's value, so an unfitted run is the base model
    assert cfg.parameters["motor.d_m"].start == 0.0012
    assert [s.name for s in diagnosis_config(refine=True).steps][-1] == "joint refinement"


def test_unknown_parameter_is_named() -> None:
    with pytest.raises(KeyError, match="jaws.nonsense"):
        diagnosis_config(["socket.k", "jaws.nonsense"])


def test_bundle_choice_prefers_medium_bar_and_names_the_rest(examples: Path) -> None:
    ex = examples / "ex_none"
    pick, notes = choose_bundle({n: ex / n for n in ("hb_slow", "bj_medium", "hb_medium")})
    assert pick == "hb_medium"
    assert any(n.startswith("bj_medium: rig 'bolted_joint' is not used") for n in notes)
    assert any(n.startswith("hb_slow: not used") for n in notes)


def test_no_bar_bundle_is_a_clear_error(examples: Path) -> None:
    with pytest.raises(ReferenceError, match="no Hopkinson-bar bundle among \\['bj_fast'\\]"):
        calibrate_bundles({"bj_fast": examples / "ex_none" / "bj_fast"})


def test_targets_of_the_example_bundle_match_its_documented_facts(examples: Path, tmp_path: Path) -> None:
    """README of the examples: ex_none/hb_medium has 38 impacts, peak mean 183.03 N*m over the
    whole record; after the 0.15 s run-up the calibration sees slightly fewer, similar peaks."""
    b = tmp_path / "hb_medium"
    shutil.copytree(examples / "ex_none" / "hb_medium", b)
    speed, targets = bundle_targets(b, t_min=0.0)
    t = {x.name: x for x in targets}
    assert speed == "medium" and t["peak_mean"].value == pytest.approx(183.03, abs=0.05)
    assert t["peak_std"].value == pytest.approx(18.18, abs=0.05)


def test_the_engine_records_finely_enough_for_the_bundle_chain(examples: Path) -> None:
    """The chain interpolates linearly between the recorded points, so what it measures must not
    depend on the recording: the pulses of the calibration's engine (one run, through the bar
    bundle's chain) are those of the same run recorded every 1 us, to a fraction of a standard
    error of the mean; recorded at the DAQ's 20 us the rise is more than 1.5 of them off."""
    eng = bundle_engine(diagnosis_config(), examples / "ex_none" / "hb_medium")

    def pulses(output_interval: float) -> dict[str, np.ndarray]:
        e = dataclasses.replace(eng, output_interval=output_interval)
        p, _ = e.evaluate({}, "medium", 0.3, None)
        p = p[p["main"]]
        return {c: p[c].to_numpy() for c in ("peak", "width", "rise_time", "impulse")}

    fine, used, daq = pulses(1e-6), pulses(eng.output_interval), pulses(2e-5)
    assert len(fine["peak"]) >= 5 and all(len(used[c]) == len(fine[c]) for c in fine)
    se = {c: fine[c].std(ddof=1) / np.sqrt(len(fine[c])) for c in fine}
    off = {c: abs(used[c].mean() - fine[c].mean()) / se[c] for c in fine}
    assert max(off.values()) < 0.3, off
    assert abs(daq["rise_time"].mean() - fine["rise_time"].mean()) / se["rise_time"] > 1.5
