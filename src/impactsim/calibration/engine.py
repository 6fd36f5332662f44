"""Simulation engine for calibration: one evaluation = one short run at one speed, reduced to
the per-impact pulse table and a few state features.

The engine is a small interface (`Engine`) so that the combined reference FMU and the
co-simulation master can be swapped; `FmuEngine` runs one combined FMU (tool + rig, default
`HammerOnBar.fmu`) through `cs_recording`, the default. Speeds of both: benchmarks/README.md
("one engine").
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import pandas as pd

from ..config.presets import speed_levels
from ..cs_recording import extracted, record_cs
from ..paths import FMUS
from ..pulses import detect_pulses
from .features import MeasurementChain, main_impacts, state_features

HAMMER_OUTPUTS = ["measured_torque", "motor_speed", "hammer_speed", "anvil_speed", "hammer_travel",
                  "engagement", "top_force", "spring_force"]


class EngineError(RuntimeError):
    """An evaluation that failed (FMU error, non-finite output); message names FMU and parameters."""


class Engine(Protocol):
    def evaluate(self, params: dict[str, float], speed: str, duration: float,
                 seed: int | None) -> tuple[pd.DataFrame, dict[str, float]]: ...


def fmu_parameters(fmu: Path) -> dict[str, float | bool]:
    """Tunable/fixed parameters of an FMU with their start values."""
    _, md = extracted(Path(fmu))
    out: dict[str, float | bool] = {}
    for v in md.modelVariables:
        if v.causality == "parameter" and v.variability in ("fixed", "tunable") and v.start is not None:
            out[v.name] = (str(v.start).lower() == "true") if v.type == "Boolean" else float(v.start)
    return out


@dataclass
class FmuEngine:
    """Co-Simulation of one combined FMU (tool + rig) through fmpy.

    `seed_parameter`: FMU parameter that seeds the model's own per-cycle scatter draws (if the
    FMU has one); `measurement`: the chain (filter, sampling, noise) the measured data went
    through, applied to the simulated torque so both sides are detected alike."""
    fmu: Path = FMUS / "HammerOnBar.fmu"
    t_settle: float = 0.15
    output_interval: float = 2e-5
    rtol: float | None = 1e-8
    seed_parameter: str | None = None
    torque_output: str = "measured_torque"
    measurement: MeasurementChain | None = None
    fixed: dict[str, float] = field(default_factory=dict)

    def parameters(self) -> dict[str, float | bool]:
        return fmu_parameters(Path(self.fmu))

    def check(self, names: list[str]) -> None:
        known = self.parameters()
        bad = [n for n in names if n not in known]
        if bad:
            raise EngineError(f"{self.fmu}: no parameter(s) {bad}; the FMU has e.g. "
                              f"{sorted(known)[:8]} ... (see modelica/README.md)")

    def simulate(self, params: dict[str, float], speed: str, duration: float,
                 seed: int | None, outputs: list[str]) -> dict[str, np.ndarray]:
        levels = speed_levels()
        if speed not in levels:
            raise EngineError(f"unknown speed '{speed}', expected one of {list(levels)}")
        path, md = extracted(Path(self.fmu))
        start: dict[str, Any] = {"motor.n0_rpm": levels[speed], **self.fixed, **params}
        if self.rtol is not None:
            start["solver.rtol"] = self.rtol
        if seed is not None and self.seed_parameter:
            start[self.seed_parameter] = int(seed) if isinstance(seed, int) else seed
        try:
            res = record_cs(path, md, stop_time=duration, output_interval=self.output_interval,
                            start_values=start, outputs=outputs)
        except Exception as e:  # RecordingError, or fmpy's plain Exception while setting up
            raise EngineError(f"{Path(self.fmu).name} at speed={speed}, params={params}: {e}") from e
        for name in outputs:
            if not np.all(np.isfinite(res[name])):
                raise EngineError(f"{Path(self.fmu).name}: non-finite '{name}' with params={params}")
        return res

    def evaluate(self, params: dict[str, float], speed: str, duration: float,
                 seed: int | None) -> tuple[pd.DataFrame, dict[str, float]]:
        """All pulses (column `main`: counted as an impact, see features.main_impacts) and the
        features of the run."""
        outs = [self.torque_output] + [o for o in HAMMER_OUTPUTS if o != self.torque_output]
        res = self.simulate(params, speed, duration, seed, outs)
        t, tau = res["time"], res[self.torque_output]
        if self.measurement is not None:
            rng = np.random.default_rng(7919 if seed is None else seed + 7919)  # reproducible noise
            t, tau = self.measurement.apply(t, tau, rng)
        pulses = detect_pulses(t, tau, t_min=self.t_settle)
        pulses["main"] = pulses.index.isin(main_impacts(pulses).index)
        feats = state_features(res, pulses, self.t_settle)
        return pulses, feats
