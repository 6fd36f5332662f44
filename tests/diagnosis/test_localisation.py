"""Localisation: z is the discrepancy in units of measured scatter, sorted by severity; the chain is
applied alike to simulated signals."""

from __future__ import annotations

import numpy as np
import pytest

from impactsim.diagnosis.features import compute_features
from impactsim.diagnosis.localisation import gap, heatmap, localise
from impactsim.diagnosis.segmentation import segment
from impactsim.measurement import measurement_chain

from .synth import train

FS = 50000.0


def features(peaks: np.ndarray, seed: int = 0, **kw):
    t, sig = train(n=peaks.size, peaks=peaks, fs=2e5, **kw)
    ts, out = measurement_chain(t, sig, FS, noise=0.01, seed=seed)
    return compute_features(segment(ts, out, "hopkinson_bar"), FS)


def test_identical_is_zero_shifted_peak_is_one_scatter(tmp_path) -> None:
    rng = np.random.default_rng(2)
    peaks = 200.0 + 10.0 * rng.standard_normal(20)
    meas = features(peaks)
    same = localise({"b": meas}, {"b": features(peaks)})  # same noise seed: identical
    assert gap(same) == pytest.approx(0.0, abs=1e-9)
    std = meas.summary.at[("3c", "peak_torque"), "std"]
    shifted = localise({"b": meas}, {"b": features(peaks + std)})
    row = shifted[(shifted.state == "3c") & (shifted.feature == "peak_torque")].iloc[0]
    assert row.z == pytest.approx(1.0, rel=0.01)
    assert list(np.abs(shifted.z.dropna())) == sorted(np.abs(shifted.z.dropna()), reverse=True)
    png = heatmap(shifted, tmp_path / "h.png")
    assert png.stat().st_size > 5000 and png.read_bytes()[:4] == b"\x89PNG"


def test_ringing_is_located_after_the_pulse() -> None:
    rng = np.random.default_rng(3)
    peaks = 200.0 + 10.0 * rng.standard_normal(20)
    loc = localise({"b": features(peaks)}, {"b": features(peaks, seed=1, ring=30.0)})
    top = loc.iloc[0]
    assert top.state == "4" and top.feature in ("hf_energy", "abatement_rms") and top.z > 5
    assert gap(loc) > 1.0
