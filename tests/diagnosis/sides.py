"""Synthetic feature sides for the fit and ranking tests: three bar bundles (one diagnose, two
holdout) of impact trains whose peaks sag over the run or ring after each pulse."""

from __future__ import annotations

import numpy as np

from impactsim.diagnosis.features import compute_features
from impactsim.diagnosis.segmentation import segment

from .synth import train

FS = 50000.0
BUNDLES = {"d1": 0.025, "h1": 0.03, "h2": 0.02}  # impact interval per bundle (speed level)


def sag_peaks(n: int, interval: float, sag: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return 200.0 * (1 - sag * np.arange(n) * interval) + 8.0 * rng.standard_normal(n)


def side(sag: float, ring: float, seed: int) -> dict:
    out = {}
    for i, (b, dt) in enumerate(BUNDLES.items()):
        n = int(0.4 / dt)
        t, sig = train(n=n, interval=dt, fs=FS, peaks=sag_peaks(n, dt, sag, seed + i), ring=ring)
        sig["torque_Nm"] = sig["torque_Nm"] + np.random.default_rng(seed + 10 + i).normal(0, 1.5, t.size)
        out[b] = compute_features(segment(t, sig, "hopkinson_bar"), FS, seed=seed)
    return out
