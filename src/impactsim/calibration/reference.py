"""Reference data: the paper's Table 1 (summary statistics per speed) and measurement bundles.

Both become `Target`s for calibration: a value, a standard uncertainty (what a residual is divided
by) and, for bounds such as the paper's "pulse duration less than 0.5 ms", a one-sided kind.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Literal

import numpy as np
import pandas as pd
from pydantic import BaseModel, Field

from ..config.errors import ConfigError as SchemaError
from ..config.schema import load_yaml_model
from ..measurement import read_bundle
from ..measurement.chain import MeasurementChain, noise_floor
from ..measurement.peaks import is_peaks_bundle, read_peaks
from ..paths import CONFIGS
from ..pulses import detect_pulses
from .features import main_impacts

TABLE1 = CONFIGS / "table1.yaml"
SPEEDS = ("slow", "medium", "fast")


class ReferenceError(ValueError):
    """Unreadable reference file or bundle; the message names file, key/row and expectation."""


class SpeedRow(BaseModel):
    motor_speed_rpm: float = Field(gt=0)
    n_impacts: int = Field(gt=1)
    mean: float = Field(gt=0)
    std: float = Field(gt=0)


class PulseDuration(BaseModel):
    upper_bound_s: float = Field(gt=0)
    quote: str
    section: str


class Table1(BaseModel):
    format: Literal["impactsim-reference/1"]
    source: dict[str, str]
    quantity: str
    unit: str
    speeds: dict[str, SpeedRow]
    pulse_duration: PulseDuration


class Target(BaseModel):
    """One calibration target: feature `name` should equal `value` within `sigma`.

    kind "upper": only values above `value` are penalised (a bound, not a measurement)."""
    name: str
    value: float
    sigma: float = Field(gt=0)
    kind: Literal["value", "upper"] = "value"

    def residual(self, simulated: float) -> float:
        if not math.isfinite(simulated):
            return float("nan")
        r = (simulated - self.value) / self.sigma
        return max(r, 0.0) if self.kind == "upper" else r


def load_table1(path: Path = TABLE1) -> Table1:
    try:
        table = load_yaml_model(Path(path), Table1)
    except SchemaError as e:
        raise ReferenceError(str(e)) from None
    missing = [s for s in SPEEDS if s not in table.speeds]
    if missing:
        raise ReferenceError(f"{path}: key 'speeds' lacks {missing}; expected slow, medium, fast")
    return table


def table1_targets(speed: str, table: Table1 | None = None, *, use_width: bool = True) -> list[Target]:
    """Targets of one speed from Table 1: mean and std of the peaks with their sampling
    uncertainties (std/sqrt(n), std/sqrt(2(n-1))), and the pulse-duration bound."""
    table = table or load_table1()
    if speed not in table.speeds:
        raise ReferenceError(f"{TABLE1}: no row for speed '{speed}' (have {sorted(table.speeds)})")
    row = table.speeds[speed]
    targets = peak_targets(row.mean, row.std, row.n_impacts)
    if use_width:
        targets.append(Target(name="width_mean", value=table.pulse_duration.upper_bound_s,
                              sigma=0.05 * table.pulse_duration.upper_bound_s, kind="upper"))
    return targets


def read_signals(bundle: Path) -> tuple[dict, pd.DataFrame]:
    """meta.yaml (as a dict) and the known signals of a measurement bundle, read by the
    project's one bundle reader (`impactsim.measurement.read_bundle`, MeasurementError on bad
    input)."""
    b = read_bundle(Path(bundle))
    return b.meta.model_dump(), b.data


def bundle_chain(bundle: Path) -> MeasurementChain | None:
    """The measurement chain the bundle's torque went through, for the simulated torque: its
    sample rate and filter, and its own noise floor (measurement.noise_floor of torque_Nm).
    None for a peak-statistics bundle (its maxima are compared, not a signal)."""
    if is_peaks_bundle(Path(bundle)):
        return None
    b = read_bundle(Path(bundle))
    return MeasurementChain(sample_rate_hz=float(b.meta.sample_rate_hz),
                            filter=b.meta.filter.model_dump() if b.meta.filter else None,
                            noise_abs=noise_floor(b.data["torque_Nm"].to_numpy(float)))


def bundle_pulses(bundle: Path, *, t_min: float = 0.0) -> tuple[dict, pd.DataFrame]:
    meta, data = read_signals(bundle)
    t = data["time_s"].to_numpy(float)
    return meta, detect_pulses(t, data["torque_Nm"].to_numpy(float), t_min=t_min)


def peak_targets(mean: float, std: float, n: int) -> list[Target]:
    """Peak mean and std of n maxima with their sampling uncertainties (std/sqrt(n),
    std/sqrt(2(n-1))): a Table 1 row, or a peak-statistics bundle."""
    return [Target(name="peak_mean", value=mean, sigma=std / math.sqrt(n)),
            Target(name="peak_std", value=std, sigma=std / math.sqrt(2.0 * (n - 1)))]


def bundle_targets(bundle: Path, *, t_min: float = 0.0) -> tuple[str, list[Target]]:
    """Targets from the per-impact features of a measured torque: mean/std of peaks, mean
    width and mean impact interval, each with its sampling uncertainty; from a peak-statistics
    bundle, its peak mean and std."""
    if is_peaks_bundle(Path(bundle)):
        b = read_peaks(bundle)
        return b.meta.speed, peak_targets(b.peaks.mean, b.peaks.std, b.peaks.n_impacts)
    meta, p = bundle_pulses(bundle, t_min=t_min)
    p = main_impacts(p)
    if len(p) < 3:
        raise ReferenceError(f"{bundle}: only {len(p)} impacts in torque_Nm after t={t_min} s; need >= 3")
    n = len(p)
    targets = []
    for feat, col in (("peak_mean", "peak"), ("width_mean", "width"), ("interval_mean", "interval")):
        x = p[col].dropna().to_numpy()
        if x.size < 2:
            continue
        targets.append(Target(name=feat, value=float(x.mean()),
                              sigma=max(float(x.std(ddof=1)) / math.sqrt(x.size), 1e-3 * abs(x.mean()))))
    s = float(p["peak"].std(ddof=1))
    targets.append(Target(name="peak_std", value=s, sigma=max(s / math.sqrt(2.0 * (n - 1)), 1e-3)))
    return str(meta["speed"]), targets


def summary(peaks: np.ndarray) -> dict[str, float]:
    peaks = np.asarray(peaks, float)
    return {"n": int(peaks.size), "mean": float(peaks.mean()) if peaks.size else float("nan"),
            "std": float(peaks.std(ddof=1)) if peaks.size > 1 else float("nan")}
