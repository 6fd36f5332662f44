"""A short validation run of both protocols through the bar FMU (one parameter, short runs):
the medium-only calibration reproduces the medium row of Table 1, and no leave-one-out
calibration sees the level it predicts."""

from __future__ import annotations

import json

import pytest

from impactsim.calibration.config import CalibrationConfig
from impactsim.calibration.reference import SPEEDS, load_table1
from impactsim.calibration.validate import table_text, validate

CFG = CalibrationConfig.model_validate({
    "format": "impactsim-calibration/1",
    "runs": {"duration": 0.3, "monte_carlo_runs": 1},
    "parameters": {"socket.k": {"start": 15000.0, "min": 6000.0, "max": 40000.0, "step": 0.1}},
    "steps": [{"name": "impact contact", "parameters": ["socket.k"], "targets": ["peak_mean"]}],
    "max_nfev": 4})


def test_both_protocols(tmp_path) -> None:  # noqa: ANN001
    summary = validate(CFG, out=tmp_path, scheduler="threads", workers=2, prediction_runs=2,
                       progress=False, bolted=False)
    table = load_table1()
    medium = summary["speeds"]["medium"]
    assert summary["calibrated_on"] == ["medium"]
    assert medium["simulated"]["mean"] == pytest.approx(table.speeds["medium"].mean, rel=0.02)
    loo = summary["leave_one_out"]
    assert set(loo) == set(SPEEDS)
    for held, cmp in loo.items():
        assert held not in cmp["calibrated_on"] and len(cmp["calibrated_on"]) == 2
        record = json.loads((tmp_path / f"calibration_without_{held}.json").read_text())
        assert {t["speed"] for t in record["targets"]} == set(SPEEDS) - {held}
        assert cmp["tolerance"] == {"mean": 0.05, "std": 0.25}
    assert (tmp_path / "levels.png").stat().st_size > 10_000
    text = table_text(summary)
    assert "calibrated on medium only" in text and "from a calibration on the other two" in text
