"""The gap statistic and its significance (chi² of simulated vs measured feature values in units
of their standard errors).

Per (bundle, state, feature) row, with m the measured and s the simulated value:

    sigma² = se_m² + se_b² + (0.005 |m|)² + res²        z_SE = (s - m) / sigma

se_m: standard error of the measured value (std / sqrt(n) for per-cycle features, the bootstrap
standard error over impacts for per-bundle features); se_b: the same for the *base* simulation
(its finite number of impacts makes its value uncertain too). se_b is computed once, from the
base, and held fixed for every candidate: a candidate whose own simulation is erratic must not
shrink its z by it. 0.005 |m|: what the model's numerics and the chain cannot be expected to
reproduce; res: time / count resolution (features.resolution). Censored rows keep the bounded z
of localisation.py with this sigma.

    chi² = sum of z_SE² over the rows,  N rows:  gap G = sqrt(max(chi² / N - 1, 0))

G is the discrepancy in excess of sampling noise (0: the simulation agrees with the measurement
as far as the finite number of impacts can tell, G = 1: the average row is off by one standard
error beyond noise). The reduction is R = 1 - G_after / G_before.

Significance: delta chi² = chi²_before - chi²_after on the holdout bundles over the rows finite
for both, and its sampling distribution by a bootstrap over the *measured* impacts only (the
simulations are held fixed; their uncertainty is in sigma): B times every holdout bundle's
measured impact cycles are resampled with replacement and delta chi²* recomputed. Resampling the
simulated sides too would add the candidate's own noise to its chi²* but not to the point value
and bias every reduction towards 0.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from .features import Features, resolution

REL_MODEL = 0.005
SE_BOOT = 100  # bootstrap replicates of a simulated side's per-bundle standard errors


def standard_errors(f: Features, *, n_boot: int = SE_BOOT, seed: int = 1) -> pd.Series:
    """Standard error of every summary value of `f`: std / sqrt(n) for per-cycle features; for
    per-bundle features the stored bootstrap SE, or (a simulated side, computed without one) a
    bootstrap over its impacts."""
    s = f.summary
    se = (s["std"] / np.sqrt(s["n"].clip(lower=1))).where(s.kind == "cycle", s["se"]).astype(float)
    need = (s.kind == "bundle") & ~np.isfinite(se)
    if need.any() and n_boot > 1:
        rng = np.random.default_rng(seed)
        reps = np.array([f.replicate(rng) for _ in range(n_boot)]).reshape(n_boot, len(s))
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            boot = pd.Series(np.nanstd(reps, axis=0, ddof=1), index=s.index)
        se = se.where(~need, boot)
    return se


def sigmas(measured: Mapping[str, Features], base: Mapping[str, Features],
           bundles: Sequence[str] | None = None) -> dict[str, pd.Series]:
    """sigma per (state, feature) of every bundle present in `measured` (and `bundles`, if given),
    the base side's standard error taken from `base` (0 where the base lacks the row). NaN where
    the measurement has no scatter (too few values, localisation.py gives no z there either)."""
    out = {}
    for b, fm in measured.items():
        if bundles is not None and b not in bundles:
            continue
        s = fm.summary
        se_m = np.nan_to_num(standard_errors(fm).to_numpy(dtype=float))
        se_b = (np.nan_to_num(standard_errors(base[b]).reindex(s.index).to_numpy(dtype=float))
                if b in base else np.zeros(len(s)))
        m = s.value.to_numpy(dtype=float)
        res = np.array([resolution(f, fm.sample_rate_hz, int(n)) for (_, f), n in zip(s.index, s.n)])
        sig = np.sqrt(se_m ** 2 + se_b ** 2 + (REL_MODEL * np.abs(m)) ** 2 + res ** 2)
        ok = np.isfinite(s.scatter.to_numpy(dtype=float)) & (sig > 0)
        out[b] = pd.Series(np.where(ok, sig, np.nan), index=s.index)
    return out


def excess_gap(z: np.ndarray) -> float:
    """G = sqrt(max(chi² / N - 1, 0)) over the finite z; NaN if there is none."""
    z = np.asarray(z, dtype=float)
    z = z[np.isfinite(z)]
    return float(np.sqrt(max(np.mean(z * z) - 1.0, 0.0))) if z.size else float("nan")


def reduction(g0: float, g1: float) -> float:
    """1 - g1 / g0; 0 if both agree with the measurement within noise, NaN if only g1 is off."""
    if not (np.isfinite(g0) and np.isfinite(g1)):
        return float("nan")
    if g0 > 0:
        return 1.0 - g1 / g0
    return 0.0 if g1 == 0 else float("nan")


def measured_replicates(f: Features, seed: int, n_boot: int) -> np.ndarray:
    """n_boot x len(summary) bootstrap replicates of the measured feature values (impact cycles
    resampled with replacement, the same draw for every feature)."""
    rng = np.random.default_rng(seed)
    return np.array([f.replicate(rng) for _ in range(n_boot)]).reshape(n_boot, len(f.summary))


def delta_chi2(measured: Mapping[str, Features], t0: pd.DataFrame, t1: pd.DataFrame,
               reps: Mapping[str, np.ndarray], bundles: Sequence[str]) -> dict:
    """Point delta chi² = chi²(t0) - chi²(t1) over the rows of `bundles` with a finite z_se in
    both localisation tables, and its bootstrap replicates with the measured value replaced by
    `reps[bundle]` (measured_replicates) and both simulations fixed. Censored rows keep their
    bounded point z in every replicate."""
    key = ["bundle", "state", "feature"]
    cols = key + ["simulated", "sigma", "z_se", "censored"]
    j = t0[cols].merge(t1[cols], on=key, suffixes=("0", "1"))
    ok = np.isfinite(j.z_se0.astype(float)) & np.isfinite(j.z_se1.astype(float))
    j = j[j.bundle.isin(list(bundles)) & ok]
    n_boot = next(iter(reps.values())).shape[0] if reps else 0
    d_boot = np.zeros(n_boot)
    for b, g in j.groupby("bundle"):
        pos = {k: i for i, k in enumerate(measured[b].summary.index)}
        m = reps[b][:, [pos[(s, f)] for s, f in zip(g.state, g.feature)]]
        s0, s1 = g.simulated0.to_numpy(dtype=float), g.simulated1.to_numpy(dtype=float)
        sig = g.sigma0.to_numpy(dtype=float)
        point = g.z_se0.to_numpy(dtype=float) ** 2 - g.z_se1.to_numpy(dtype=float) ** 2
        d = ((s0 - m) ** 2 - (s1 - m) ** 2) / sig ** 2
        fixed = (g.censored0.astype(bool) | g.censored1.astype(bool)).to_numpy()
        d = np.where(fixed | ~np.isfinite(d), point, d)
        d_boot += d.sum(axis=1)
    chi0 = float(np.sum(j.z_se0.to_numpy(dtype=float) ** 2))
    chi1 = float(np.sum(j.z_se1.to_numpy(dtype=float) ** 2))
    return {"chi2_before": chi0, "chi2_after": chi1, "n_rows": len(j), "delta_chi2": chi0 - chi1,
            "boot": d_boot}


def leave_one_out_chi2(values: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """How honest the standard errors are, from K independent records of the same tool (rows:
    records, columns: features): chi² / N of every record against the mean of the *other* K - 1,
    z = (v - mean) / sqrt(sigma² + var / (K - 1)) with that record's own sigma and the spread of
    the others (the uncertainty of their mean). Honest sigmas give values scattered about 1
    (chi² with N degrees of freedom, over N); a sigma that misses a source of scatter between
    records gives more. Columns finite in fewer than half of the others are skipped."""
    v, s = np.asarray(values, dtype=float), np.asarray(sigma, dtype=float)
    k = v.shape[0]
    out = np.full(k, np.nan)
    for i in range(k):
        others = np.delete(v, i, axis=0)
        ok_n = np.isfinite(others).sum(axis=0)
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            mean = np.nanmean(others, axis=0)
            var = np.nanvar(others, axis=0, ddof=1)
        z = (v[i] - mean) / np.sqrt(s[i] ** 2 + var / np.maximum(ok_n, 1))
        z = z[np.isfinite(z) & (ok_n >= (k - 1) / 2)]
        out[i] = float(np.mean(z * z)) if z.size else np.nan
    return out
