"""Features of a peak-statistics bundle (`impact-peaks/1`: mean, standard deviation and count of
the torque maxima, e.g. the paper's Table 1) in the diagnosis' feature table.

Such a bundle has two features, named as those of a signal bundle so both compare alike:
- (3c, peak_torque), per cycle: the mean of the maxima, its scatter the cycle-to-cycle standard
  deviation, its standard error std / sqrt(n);
- (cycle, peak_cv), per bundle: std / mean, its standard error from the normal sampling theory
  of a coefficient of variation, var = cv² / (2 (n - 1)) + cv⁴ / n.
Both scatters are floored like a signal bundle's (features.MIN_REL_SCATTER). The impacts
themselves are not there to resample, so the measured side's bootstrap replicate is parametric:
the mean drawn from N(mean, std² / n) and the variance from std² chi²(n - 1) / (n - 1), the
sampling distribution of normal maxima. The simulated side of such a bundle is computed from
its signals like any other and then reduced to the same two statistics over all its main peaks
(`as_peaks`): the gap compares exactly what the bundle holds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..measurement.peaks import PeaksBundle
from .features import MIN_REL_SCATTER, Features


@dataclass
class PeakFeatures(Features):
    """A peak-statistics bundle's features; `replicate` is the parametric bootstrap."""
    mean: float = math.nan
    std: float = math.nan
    n_impacts: int = 0

    def replicate(self, rng: np.random.Generator) -> np.ndarray:
        n = self.n_impacts
        if n < 2:
            return np.full(len(self.summary), np.nan)
        mean = self.mean + self.std / math.sqrt(n) * rng.standard_normal()
        std = self.std * math.sqrt(rng.chisquare(n - 1) / (n - 1))
        values = {("3c", "peak_torque"): mean, ("cycle", "peak_cv"): std / mean}
        return np.array([values[k] for k in self.summary.index])


def cv_standard_error(cv: float, n: int) -> float:
    return math.sqrt(cv * cv / (2.0 * (n - 1)) + cv ** 4 / n)


def _from_stats(mean: float, std: float, n: int, sample_rate_hz: float) -> PeakFeatures:
    cv = std / mean if n > 1 and mean > 0 else math.nan
    se_cv = cv_standard_error(cv, n) if n > 1 else math.nan
    rows = [{"state": "3c", "feature": "peak_torque", "kind": "cycle", "value": mean, "std": std,
             "se": std / math.sqrt(n) if n > 1 else math.nan, "n": n,
             "scatter": max(std, MIN_REL_SCATTER * mean) if n > 2 else math.nan, "censored": False},
            {"state": "cycle", "feature": "peak_cv", "kind": "bundle", "value": cv, "std": math.nan,
             "se": se_cv, "n": n, "scatter": max(se_cv, MIN_REL_SCATTER * cv) if n > 2 else math.nan,
             "censored": False}]
    summary = pd.DataFrame(rows).set_index(["state", "feature"])
    return PeakFeatures(samples=pd.DataFrame(columns=["state", "feature", "cycle", "value"]),
                        cycles=pd.DataFrame(), summary=summary, sample_rate_hz=sample_rate_hz,
                        mean=mean, std=std, n_impacts=n)


def peak_features(bundle: PeaksBundle) -> PeakFeatures:
    """The measured features of a peak-statistics bundle."""
    st = bundle.peaks
    return _from_stats(st.mean, st.std, st.n_impacts, float(bundle.meta.sample_rate_hz))


def as_peaks(features: Features) -> PeakFeatures:
    """A simulated bundle's features reduced to what a peak-statistics bundle holds: mean,
    standard deviation and count of all its main peaks (of every replicate run, pooled as the
    paper pooled its three experiments)."""
    s = features.samples
    v = s.value[(s.state == "3c") & (s.feature == "peak_torque")].to_numpy(dtype=float) if len(s) \
        else np.array([])
    mean = float(v.mean()) if v.size else math.nan
    std = float(v.std(ddof=1)) if v.size > 1 else math.nan
    return _from_stats(mean, std, int(v.size), features.sample_rate_hz)
