"""Calibration recovers parameters of the project's own model from data it generated, passed
through the paper's measurement chain (5th-order Bessel 20 kHz, 50 kHz sampling, 1 % noise)."""

from __future__ import annotations

import pandas as pd
import yaml

from impactsim.calibration.config import CalibrationConfig
from impactsim.calibration.engine import FmuEngine
from impactsim.calibration.execution import Runner
from impactsim.calibration.reference import bundle_targets
from impactsim.calibration.steps import calibrate
from impactsim.measurement.chain import MeasurementChain

DURATION, SETTLE = 0.32, 0.12
TRUTH = {"socket.k": 16500.0, "motor.d_m": 1.27e-3}


def _bundle(path, t, y):  # noqa: ANN001, ANN202
    path.mkdir()
    pd.DataFrame({"time_s": t, "torque_Nm": y}).to_csv(path / "signals.csv", index=False)
    (path / "meta.yaml").write_text(yaml.safe_dump({
        "format": "impact-measurement/1", "rig": "hopkinson_bar", "speed": "medium",
        "motor_speed_rpm": 12000, "sample_rate_hz": 50000,
        "filter": {"kind": "bessel", "order": 5, "cutoff_hz": 20000}}))
    return path


CFG = CalibrationConfig.model_validate({
    "format": "impactsim-calibration/1",
    "runs": {"duration": DURATION},
    "parameters": {"socket.k": {"start": 15000.0, "min": 8000.0, "max": 30000.0, "step": 0.05},
                   "motor.d_m": {"start": 1.2e-3, "min": 0.8e-3, "max": 1.6e-3, "step": 0.05}},
    "steps": [{"name": "impact contact and motor line", "parameters": "all",
               "targets": ["peak_mean", "width_mean", "interval_mean"]}],
    "max_nfev": 8})
NOISE_DRAWS = (99, 1, 2, 3)


def test_recovers_two_parameters_within_their_confidence_intervals(tmp_path):
    """One simulated truth, four measured records of it (independent sensor-noise draws). A 95 %
    interval per parameter covers both true values in about 90 % of records: at least 3 of 4
    must (probability 0.95 if the intervals are honest, 0.3 if they cover half as often)."""
    chain = MeasurementChain(sample_rate_hz=50e3, noise=0.01)  # the paper's Bessel, 5th order, 20 kHz
    engine = FmuEngine(output_interval=1e-5, t_settle=SETTLE, measurement=chain)
    raw = engine.simulate(TRUTH, "medium", DURATION, None, ["measured_torque"])
    covered = []
    for draw in NOISE_DRAWS:
        t, y = chain.apply(raw["time"], raw["measured_torque"], draw)
        speed, targets = bundle_targets(_bundle(tmp_path / f"hb_medium_{draw}", t, y), t_min=SETTLE)
        assert speed == "medium" and {x.name for x in targets} >= {"peak_mean", "width_mean", "interval_mean"}
        with Runner(engine, scheduler="sync", progress=False) as runner:
            res = calibrate(CFG, targets, speed, runner)
        step = res.steps[0]
        assert step.fitted == ["socket.k", "motor.d_m"], step.pre_identifiability["notes"]
        ci = step.identifiability["ci95"]
        covered.append(all(ci[n][0] < true < ci[n][1] for n, true in TRUTH.items()))
        for name in TRUTH:
            lo, hi = ci[name]
            # the interval is informative, not the whole admissible range
            assert (hi - lo) < 0.5 * (CFG.parameters[name].max - CFG.parameters[name].min)
            # and the estimate is near the truth (the start is 7-10 % off)
            assert abs(res.values[name] / TRUTH[name] - 1) < 0.05, (name, res.values[name])
        # the start value is outside at least one interval
        assert any(not (ci[n][0] < CFG.parameters[n].start < ci[n][1]) for n in TRUTH)
    assert sum(covered) >= 3, covered
