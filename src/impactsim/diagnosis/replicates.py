"""Simulated bundles as the mean of several replicate runs with the jaw-contact scatter on.

Why: a noise-free simulation sits on the boundaries of the impact regimes (a weak pre-impact or
none), so its features, and the chi² of a fit, jump between neighbouring parameter values that
the measured scatter smears (README, "Why the effects the calibration can absorb are fragile").
The models carry the scatter sources of a real tool (per-passage log-normal factors on the jaw
contact's stiffness, damping and top friction, `Components.mo`, driven by three harmonics of
random phase). With them on, and the same phases at every parameter value (common random
numbers), a simulated feature is a mean over impacts of varying regimes, and the mean over K
replicates with different phases averages as many more impacts.

The replicates of a bundle are separate runs of the bundle's duration, not one longer run: a
feature that drifts over a record (a battery sag's falling peaks) keeps the measured record's
window, and so does the start-up of the first impacts.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from .features import Features
from .simulation import BundleRun

SCATTER_PARAMETERS = ("jaws.scatter_k", "jaws.scatter_c", "jaws.scatter_mu")
PHASES = tuple(f"jaws.scatter_phase{i}" for i in (1, 2, 3))


def options_error(jaw_scatter: float, replicates: int) -> str | None:
    """What is wrong with a --jaw-scatter / --replicates pair (None: nothing), for every command
    that takes them."""
    if jaw_scatter < 0 or replicates < 1:
        return "--jaw-scatter must be >= 0 and --replicates >= 1"
    if replicates > 1 and jaw_scatter == 0:
        # without scatter every replicate run is the same run: K times the cost for nothing
        return ("--replicates > 1 needs --jaw-scatter > 0 (without the scatter the replicate runs are "
                "identical)")
    return None


def draw_phases(rng: np.random.Generator) -> dict[str, float]:
    """The three harmonics' phases of one record of the jaw scatter, uniform on 0..2 pi."""
    return {p: float(rng.uniform(0, 2 * np.pi)) for p in PHASES}


def scatter_draws(amplitude: float, count: int, seed: int) -> tuple[dict[str, float], ...]:
    """`count` sets of jaw-contact scatter parameters: the log-normal sigma `amplitude` on the
    stiffness, damping and top friction of every jaw passage, and the harmonics' phases drawn
    uniformly from `seed` (one set per replicate run)."""
    if amplitude < 0 or count < 1:
        raise ValueError(f"jaw scatter: expected amplitude >= 0 and count >= 1, got {amplitude}, {count}")
    rng = np.random.default_rng(seed)
    return tuple({**{p: float(amplitude) for p in SCATTER_PARAMETERS}, **draw_phases(rng)}
                 for _ in range(count))


@dataclass
class PooledFeatures(Features):
    """The features of K replicate runs of one bundle: every summary value is the mean of the
    replicates' values; a bootstrap replicate resamples each run's impacts on its own and takes
    the same mean, so standard errors are those of that mean (about 1/sqrt(K) of one run's)."""
    parts: list[Features] = field(default_factory=list)

    def replicate(self, rng: np.random.Generator) -> np.ndarray:
        keys = list(self.summary.index)
        reps = []
        for f in self.parts:
            pos = {k: i for i, k in enumerate(f.summary.index)}
            r = f.replicate(rng)
            reps.append([r[pos[k]] if k in pos else np.nan for k in keys])
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return np.nanmean(np.array(reps, dtype=float), axis=0)


def pooled(parts: Sequence[Features]) -> Features:
    """One Features of the replicate runs `parts` (a single run is returned as it is). Per-cycle
    samples and cycle tables are concatenated with the cycles renumbered run after run (figures
    show all impacts); the summary value of a row is the mean over the runs that have it, n the
    total of its values, std the spread of all of them (the per-cycle standard error std/sqrt(n)
    is then the pooled mean's)."""
    parts = list(parts)
    if not parts:
        raise ValueError("pooled: no replicate features")
    if len(parts) == 1:
        return parts[0]
    samples, cycles, offset = [], [], 0
    for f in parts:
        has = "cycle" in f.cycles  # a run without a single impact has an empty, column-less table
        samples.append(f.samples.assign(cycle=f.samples.cycle + offset))
        cycles.append(f.cycles.assign(cycle=f.cycles.cycle + offset) if has else f.cycles)
        last = [f.samples.cycle.max() if len(f.samples) else 0,
                f.cycles.cycle.max() if has and len(f.cycles) else 0]
        offset += int(max(last)) + 1
    s_all = pd.concat(samples, ignore_index=True)
    keys = list(dict.fromkeys(k for f in parts for k in f.summary.index))
    rows = []
    for k in keys:
        have = [f.summary.loc[k] for f in parts if k in f.summary.index]
        vals = np.array([float(r.value) for r in have])
        kind = have[0].kind
        n = int(sum(int(r.n) for r in have))
        if kind == "cycle":
            v = s_all.value[(s_all.state == k[0]) & (s_all.feature == k[1])].to_numpy(dtype=float)
            std = float(np.std(v, ddof=1)) if v.size > 1 else np.nan
        else:
            std = np.nan
        se = np.array([float(r.se) for r in have])
        scatter = np.array([float(r.scatter) for r in have])
        rows.append({"state": k[0], "feature": k[1], "kind": kind, "value": float(np.mean(vals)),
                     "std": std, "se": float(np.sqrt(np.mean(se ** 2) / se.size))
                     if np.all(np.isfinite(se)) else np.nan, "n": n,
                     "scatter": float(np.nanmean(scatter)) if np.isfinite(scatter).any() else np.nan,
                     "censored": any(bool(r.censored) for r in have)})
    summary = pd.DataFrame(rows).set_index(["state", "feature"])
    return PooledFeatures(samples=s_all, cycles=pd.concat(cycles, ignore_index=True), summary=summary,
                          sample_rate_hz=parts[0].sample_rate_hz, parts=parts)


def replicated(runs: Mapping[str, BundleRun], rigs: Mapping[str, int], amplitude: float, seed: int
               ) -> dict[str, BundleRun]:
    """`runs` with the jaw scatter of `amplitude` on and, on the rigs of `rigs`, that many
    replicate runs per bundle (1 elsewhere), the phases drawn per bundle from `seed` and then
    fixed for every simulation of the diagnosis."""
    out = {}
    for i, (name, run) in enumerate(runs.items()):
        draws = scatter_draws(amplitude, max(1, int(rigs.get(run.rig, 1))), seed + 7919 * i)
        out[name] = replace(run, replicates=draws)
    return out
