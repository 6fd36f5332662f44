"""Features of one run: per-impact pulse statistics (the quantities measured on the rig) and
state features (hammer speed at impact, engagement at contact onset, anvil-top contact time)
that tie each feature to the C&C² state and key element it comes from."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..pulses import MAIN_FRACTION, MAIN_QUANTILE, is_main

# Features a target may name; value = the C&C² states that produce it (documentation and the
# state-focused step ordering use this).
FEATURE_STATES: dict[str, tuple[str, ...]] = {
    "peak_mean": ("3a", "3b", "3c"),
    "peak_std": ("3a", "3b", "3c"),
    "width_mean": ("3a", "3b", "3c", "4"),
    "rise_mean": ("3a", "3b", "3c"),
    "interval_mean": ("1", "2", "5", "6a", "6b"),
    "w_impact_mean": ("1", "2", "5"),
    "engagement_onset_mean": ("1", "6a", "6b"),
    "top_contact_mean": ("6a",),
    "impact_rate": ("1", "2", "5", "6a", "6b"),
}


def main_impacts(pulses: pd.DataFrame, rel: float = MAIN_FRACTION,
                 quantile: float = MAIN_QUANTILE) -> pd.DataFrame:
    """The impacts Table-1-style statistics count: the main impacts of `pulses.is_main` (the rule
    diagnosis labels 3c, so a base calibrated here and the diagnosis count the same impacts). Weak
    re-impacts (recoil 4 -> re-acceleration 5 -> partial impact 3b, typically a third of a main
    peak) and run-up taps are excluded; the interval is recomputed between main impacts. (The
    example measurement bundles' stated n_impacts and peak statistics follow this counting:
    ex_none/hb_slow alternates ~130 and ~42 N·m pulses and states n_impacts=32, mean 130.25.)"""
    if len(pulses) == 0:
        return pulses
    main = pulses[is_main(pulses["peak"].to_numpy(), rel, quantile)].copy()
    main["interval"] = main["t_peak"].diff()
    return main


def pulse_features(pulses: pd.DataFrame, duration: float | None = None) -> dict[str, float]:
    """Statistics of the main impacts, plus the share of weak pulses (re-impacts)."""
    nan = float("nan")
    n_all = len(pulses)
    pulses = main_impacts(pulses)
    n = len(pulses)
    out = {"n_impacts": float(n), "n_pulses": float(n_all),
           "weak_fraction": (n_all - n) / n_all if n_all else nan,
           "peak_mean": float(pulses["peak"].mean()) if n else nan,
           "peak_std": float(pulses["peak"].std(ddof=1)) if n > 1 else nan,
           "width_mean": float(pulses["width"].mean()) if n else nan,
           "rise_mean": float(pulses["rise_time"].mean()) if n else nan,
           "interval_mean": float(pulses["interval"].mean()) if n > 1 else nan}
    if duration:
        out["impact_rate"] = n / duration
    return out


def state_features(res: dict[str, np.ndarray], pulses: pd.DataFrame, t_settle: float) -> dict[str, float]:
    """Hammer speed just before each impact (states 1, 2, 5 deliver it), engagement at contact
    onset (3a/3b/3c follow from it) and anvil-top contact time per cycle (state 6a)."""
    t = res["time"]
    out = pulse_features(pulses, float(t[-1] - t_settle))
    nan = float("nan")
    pulses = main_impacts(pulses)
    if len(pulses) == 0:
        out.update(w_impact_mean=nan, engagement_onset_mean=nan, top_contact_mean=nan)
        return out
    idx = np.clip(np.searchsorted(t, pulses["t_start"].to_numpy()) - 1, 0, len(t) - 1)
    if "hammer_speed" in res:
        out["w_impact_mean"] = float(np.mean(res["hammer_speed"][idx]))
    if "engagement" in res:
        out["engagement_onset_mean"] = float(np.mean(res["engagement"][idx]))
    if "top_force" in res:
        keep = t >= t_settle
        on = (res["top_force"][keep] > 20.0).astype(float)
        dt = float(np.median(np.diff(t)))
        out["top_contact_mean"] = float(on.sum() * dt / max(len(pulses), 1))
    if "motor_speed" in res:
        out["motor_rpm_mean"] = float(np.mean(res["motor_speed"][t >= t_settle]) * 30.0 / np.pi)
    return out


def pooled(evaluations: list[tuple[np.ndarray, dict[str, float]]]) -> dict[str, float]:
    """Features of several runs (Monte Carlo draws) pooled: statistics over all their impacts,
    state features averaged."""
    peaks = np.concatenate([p for p, _ in evaluations]) if evaluations else np.array([])
    out: dict[str, float] = {}
    keys = set().union(*(f.keys() for _, f in evaluations)) if evaluations else set()
    for k in keys:
        vals = np.array([f.get(k, np.nan) for _, f in evaluations], float)
        out[k] = float(np.nanmean(vals)) if np.any(np.isfinite(vals)) else float("nan")
    out["n_impacts"] = float(peaks.size)
    out["peak_mean"] = float(peaks.mean()) if peaks.size else float("nan")
    out["peak_std"] = float(peaks.std(ddof=1)) if peaks.size > 1 else float("nan")
    return out
