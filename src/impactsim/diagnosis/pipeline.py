"""Glue: measured bundle or simulated signals -> segmentation -> features, identical rules for
both sides (simulated signals pass the bundle's measurement chain first)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..measurement import Bundle, measurement_chain
from ..measurement.bundle import BundleMeta
from ..measurement.peaks import PeaksMeta
from .features import Features, compute_features
from .peaks import as_peaks
from .replicates import pooled
from .segmentation import Segmentation, segment

SIGNALS = ("torque_Nm", "preload_N", "thread_torque_Nm", "reaction_torque_Nm")
# measured only where the rig had the sensor: the simulated side has it only where the bundle does
OPTIONAL_SIGNALS = ("reaction_torque_Nm",)


def bundle_features(bundle: Bundle, *, seed: int = 0) -> tuple[Segmentation, Features]:
    d = bundle.data
    sig = {c: d[c].to_numpy() for c in SIGNALS if c in d.columns}
    seg = segment(d.time_s.to_numpy(), sig, bundle.meta.rig)
    return seg, compute_features(seg, bundle.meta.sample_rate_hz, seed=seed)


def simulated_features(t: np.ndarray, signals: Mapping[str, np.ndarray], meta: BundleMeta | PeaksMeta, *,
                       noise: float | Mapping[str, float] = 0.0, seed: int = 0,
                       noise_abs: Mapping[str, float] | None = None) -> tuple[Segmentation, Features]:
    """Simulated signals named like the bundle columns (torque_Nm, preload_N, thread_torque_Nm, and
    reaction_torque_Nm where the bundle declares it), passed through the measurement chain of the
    bundle `meta` (its rate and filter), then cut and measured with the same rules as the
    measured bundle."""
    declared = getattr(meta, "columns", None) or {}
    sig = {k: np.asarray(v, dtype=float) for k, v in signals.items()
           if k in SIGNALS and (k not in OPTIONAL_SIGNALS or k in declared)}
    ts, out = measurement_chain(t, sig, meta.sample_rate_hz,
                                filter=meta.filter.model_dump() if meta.filter else None,
                                noise=noise, seed=seed, noise_abs=noise_abs)
    seg = segment(ts, out, meta.rig)
    # the simulated side's own standard errors are never a normaliser: skip their bootstrap
    return seg, compute_features(seg, meta.sample_rate_hz, seed=seed, n_boot=0)


def simulated_bundle(result: tuple | list, meta: BundleMeta | PeaksMeta, *, seed: int = 0,
                     noise_abs: Mapping[str, float] | None = None) -> tuple[Segmentation, Features]:
    """simulated_features of one bundle's simulation result: a (time, signals) pair, or the list
    of them of its replicate runs (replicates.py), whose features are pooled; the segmentation
    is then the first run's. For a peak-statistics bundle, the statistics of all the main peaks
    (peaks.as_peaks)."""
    runs = result if isinstance(result, list) else [result]
    done = [simulated_features(t, sig, meta, seed=seed, noise_abs=noise_abs) for t, sig in runs]
    feats = pooled([f for _, f in done])
    return done[0][0], as_peaks(feats) if isinstance(meta, PeaksMeta) else feats
