"""Calibration over several power levels at once (steps.calibrate_levels, problem.Levels).

A parameter that shapes how the peaks follow the power level (here the exponent `a` of the
peak's speed dependence) has no effect at one level: one level's targets cannot determine it and
the calibration says so; two levels determine it, and one parameter set fits both."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
import pytest

from impactsim.calibration.config import CalibrationConfig
from impactsim.calibration.execution import Runner
from impactsim.calibration.reference import Target
from impactsim.calibration.steps import calibrate, calibrate_levels

RPM = {"slow": 10000.0, "medium": 12000.0, "fast": 16000.0}
TRUTH = {"k": 1.6, "a": 2.2}


def _peak(k: float, a: float, speed: str) -> float:
    return 100.0 * np.sqrt(k) * (RPM[speed] / RPM["medium"]) ** a


@dataclass
class LevelEngine:
    """peak = 100 sqrt(k) (n / 12000 rpm)^a, width = 3e-4 / sqrt(k): k from peak and width at any
    level, `a` only from how the peak changes between levels."""

    def parameters(self) -> dict[str, float]:
        return {"k": 1.0, "a": 1.0}

    def evaluate(self, params, speed, duration, seed):  # noqa: ANN001, ANN201
        p = {**self.parameters(), **params}
        n = 10
        peak = np.full(n, _peak(p["k"], p["a"], speed))
        width = np.full(n, 3e-4 / np.sqrt(p["k"]))
        t = np.arange(n) * 0.025
        df = pd.DataFrame({"t_start": t, "t_peak": t, "t_end": t + width, "peak": peak, "width": width,
                           "rise_time": width / 3, "impulse": peak * width / 2,
                           "interval": np.r_[np.nan, np.diff(t)]})
        return df, {"n_impacts": float(n), "peak_mean": float(peak.mean()), "width_mean": float(width.mean())}


CFG = CalibrationConfig.model_validate({
    "format": "impactsim-calibration/1",
    "runs": {"duration": 0.25},
    "parameters": {"k": {"start": 1.5, "min": 0.2, "max": 5.0, "step": 0.02},
                   "a": {"start": 2.0, "min": 0.2, "max": 5.0, "step": 0.02}},
    "steps": [{"name": "contact and level law", "parameters": "all", "targets": ["peak_mean", "width_mean"]}],
    "max_nfev": 20})


def _targets(speed: str) -> list[Target]:
    return [Target(name="peak_mean", value=_peak(TRUTH["k"], TRUTH["a"], speed), sigma=2.0),
            Target(name="width_mean", value=3e-4 / np.sqrt(TRUTH["k"]), sigma=3e-6)]


def test_one_level_cannot_determine_the_level_exponent() -> None:
    with Runner(LevelEngine(), scheduler="sync", progress=False) as r:
        res = calibrate(CFG, _targets("medium"), "medium", r)
    step = res.steps[0]
    assert step.kept == ["a"] and step.fitted == ["k"]
    assert res.values["a"] == 2.0  # kept at its start, not fitted silently
    assert res.values["k"] == pytest.approx(TRUTH["k"], rel=1e-3)


def test_two_levels_determine_it_and_one_set_fits_both() -> None:
    with Runner(LevelEngine(), scheduler="sync", progress=False) as r:
        res = calibrate_levels(CFG, {"slow": _targets("slow"), "fast": _targets("fast")}, r)
    step = res.steps[0]
    assert sorted(step.fitted) == ["a", "k"], step.pre_identifiability["notes"]
    assert res.values["a"] == pytest.approx(TRUTH["a"], rel=1e-3)
    assert res.values["k"] == pytest.approx(TRUTH["k"], rel=1e-3)
    # the features are per level, and the medium level it never saw is predicted
    assert set(res.features) == {"slow", "fast"}
    assert res.features["fast"]["peak_mean"] == pytest.approx(_peak(**TRUTH, speed="fast"), rel=1e-3)
    ci = step.identifiability["ci95"]["a"]
    assert ci[0] < TRUTH["a"] < ci[1] and ci[1] - ci[0] < 0.5
    assert res.speed == "slow+fast"


@dataclass
class RegimeEngine:
    """peak = 150 + 20 (x - 1.2)² ((x + 0.5)² + 0.05) N·m, x = ln k: the target 150 is met only at
    k = e^1.2; a second basin near k = e^-0.47 stops short of it by 2.8 target sigmas (a local
    least squares started left of it ends there)."""

    def parameters(self) -> dict[str, float]:
        return {"k": 1.0}

    def evaluate(self, params, speed, duration, seed):  # noqa: ANN001, ANN201
        x = np.log(params.get("k", 1.0))
        peak = np.full(10, 150.0 + 20.0 * (x - 1.2) ** 2 * ((x + 0.5) ** 2 + 0.05))
        t = np.arange(10) * 0.025
        df = pd.DataFrame({"t_start": t, "t_peak": t, "t_end": t + 3e-4, "peak": peak, "width": 3e-4,
                           "rise_time": 1e-4, "impulse": peak * 1.5e-4,
                           "interval": np.r_[np.nan, np.diff(t)]})
        return df, {"n_impacts": 10.0, "peak_mean": float(peak.mean())}


def _regime_cfg(search: str) -> CalibrationConfig:
    return CalibrationConfig.model_validate({
        "format": "impactsim-calibration/1", "runs": {"duration": 0.25},
        "parameters": {"k": {"start": float(np.exp(-0.8)), "min": 0.2, "max": 5.0, "step": 0.02}},
        "steps": [{"name": "level response", "parameters": ["k"], "targets": ["peak_mean"],
                   "search": search, "generations": 4, "popsize": 5}],
        "max_nfev": 20})


@pytest.mark.parametrize("search", ["local", "global"])
def test_a_global_step_leaves_a_wrong_basin_a_local_one_cannot(search: str) -> None:
    targets = [Target(name="peak_mean", value=150.0, sigma=1.0)]
    with Runner(RegimeEngine(), scheduler="sync", progress=False) as r:
        res = calibrate(_regime_cfg(search), targets, "medium", r)
    step = res.steps[0]
    residual = abs(res.features["peak_mean"] - 150.0)
    if search == "local":
        assert residual > 2.5 and np.log(res.values["k"]) == pytest.approx(-0.47, abs=0.02)
    else:
        assert residual < 0.05 and np.log(res.values["k"]) == pytest.approx(1.2, abs=0.01)
        assert step.fit["global"]["evaluations"] == 25  # 5 members x (4 generations + 1)
