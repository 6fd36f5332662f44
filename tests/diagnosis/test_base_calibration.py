"""The diagnosis' base calibration on the project's own model: a control case whose base
parameters differ from the FMU defaults. The calibrator must use the calibrate bundle only (the
holdout bundle is removed from disk and poisoned in memory while it runs) and must bring the
calibrate-set gap down."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from impactsim.diagnosis.base_calibration import BaseCalibrator
from impactsim.diagnosis.generator import generate_case
from impactsim.diagnosis.run import diagnose
from impactsim.measurement.case import Case

TRUTH = {"socket.k": 22000.0, "motor.d_m": 0.0017}


class Poisoned:
    def __getattr__(self, name: str) -> object:
        raise AssertionError(f"the base calibration touched a non-calibrate bundle (.{name})")


def test_calibrator_uses_only_calibrate_bundles_and_lowers_their_gap(tmp_path: Path) -> None:
    case_dir = generate_case(tmp_path / "c", None, parameters=TRUTH, seed=5, duration_scale=0.45,
                             bundles=["hb_medium", "hb_slow"])
    calls = []

    def guarded(case: Case, simulate: object) -> object:
        hidden = tmp_path / "hidden"
        others = [n for n in case.names() if n not in case.calibrate]
        assert others == ["hb_slow"]
        saved = {n: case.bundles[n] for n in others}
        for n in others:
            shutil.move(case.path / n, hidden / n)
            case.bundles[n] = Poisoned()
        try:
            cal = BaseCalibrator(workers=2)(case, simulate)
        finally:
            for n in others:
                shutil.move(hidden / n, case.path / n)
                case.bundles[n] = saved[n]
        calls.append(cal)
        return cal

    on = diagnose(case_dir, tmp_path / "on", calibrator=guarded, fit=False, progress=False)
    off = diagnose(case_dir, tmp_path / "off", calibrator=None, fit=False, progress=False)
    cal = calls[0]
    d_on, d_off = (json.loads(o.json_path.read_text()) for o in (on, off))
    assert d_on["baseline"]["calibrated_on"] == ["hb_medium"] and d_off["baseline"]["calibrated_on"] == []
    assert d_on["baseline"]["parameters"] == pytest.approx(cal.parameters)
    assert d_off["baseline"]["parameters"] == {}
    # the socket stiffness sets the peak at a given hammer speed: it must move towards the truth
    assert "socket.k" in cal.parameters and cal.parameters["socket.k"] > 17000.0
    assert cal.cost(cal.after) < 0.5 * cal.cost(cal.before)
    # the diagnosis' own gap (all state features, not only the calibration targets) falls too
    assert d_on["baseline"]["gap"]["calibrate"] < 0.8 * d_off["baseline"]["gap"]["calibrate"]
    assert "Base calibration" in on.html_path.read_text()
    # state by state: the timing step fits the spring relaxation and re-acceleration (1, 5) on
    # the impact interval, the contact step the impact states (3a-3c) on peak and width; each
    # step's parameters are either fitted, with an interval around their value, or named kept
    steps = {s["step"]: s for s in d_on["baseline"]["calibration"]["states"]}
    contact = steps["impact contact"]
    assert contact["states"] == ["3a", "3b", "3c"] and contact["targets"] == ["peak_mean", "width_mean"]
    assert "socket.k" in contact["fitted"]
    lo, hi = contact["ci95"]["socket.k"]
    assert lo < cal.parameters["socket.k"] < hi
    assert steps["spring relaxation and re-acceleration"]["states"] == ["1", "5"]
    assert "State by state" in on.html_path.read_text()
