"""Peak-statistics bundles in the diagnosis (diagnosis/peaks.py): the measured side's two
features and their standard errors, the parametric bootstrap against the sampling distribution
it stands for, the simulated side reduced to the same statistics, and the gap on them."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from impactsim.diagnosis.features import compute_features
from impactsim.diagnosis.inputs import read_inputs
from impactsim.diagnosis.localisation import localise
from impactsim.diagnosis.peaks import PeakFeatures, as_peaks, peak_features
from impactsim.diagnosis.replicates import pooled
from impactsim.diagnosis.segmentation import segment
from impactsim.diagnosis.stats import sigmas, standard_errors
from impactsim.measurement.peaks import read_peaks
from impactsim.paths import REPO

from .synth import train

TABLE1 = REPO / "data" / "paper" / "table1"
FS = 150000.0


def test_table1_medium_features_and_their_standard_errors() -> None:
    f = peak_features(read_peaks(TABLE1 / "hb_medium"))
    s = f.summary
    assert s.at[("3c", "peak_torque"), "value"] == 192.2
    assert s.at[("3c", "peak_torque"), "scatter"] == 20.6
    cv = 20.6 / 192.2
    assert s.at[("cycle", "peak_cv"), "value"] == pytest.approx(cv, rel=1e-12)
    se = standard_errors(f)
    assert se[("3c", "peak_torque")] == pytest.approx(20.6 / math.sqrt(859), rel=1e-12)
    # normal theory of a coefficient of variation: var = cv^2 / (2(n-1)) + cv^4 / n
    assert se[("cycle", "peak_cv")] == pytest.approx(math.sqrt(cv ** 2 / 1716 + cv ** 4 / 859), rel=1e-12)
    assert f.sample_rate_hz == 50e3  # the paper's DAQ on the bar, the rig's default


def test_parametric_bootstrap_is_the_sampling_distribution() -> None:
    """The replicate spread equals the standard errors the gap uses, and equals the spread of the
    statistics of repeated normal samples of the same size (drawn independently here)."""
    f = peak_features(read_peaks(TABLE1 / "hb_slow"))  # n = 366
    rng = np.random.default_rng(5)
    reps = np.array([f.replicate(rng) for _ in range(4000)])
    se = standard_errors(f).to_numpy()
    assert reps.std(axis=0, ddof=1) == pytest.approx(se, rel=0.06)
    samples = rng.normal(115.5, 10.6, size=(4000, 366))
    cv = samples.std(axis=1, ddof=1) / samples.mean(axis=1)
    assert reps[:, 1].std(ddof=1) == pytest.approx(cv.std(ddof=1), rel=0.06)
    assert reps[:, 1].mean() == pytest.approx(cv.mean(), rel=0.01)


def _simulated(peaks: np.ndarray, runs: int = 1) -> PeakFeatures:
    parts = []
    for chunk in np.array_split(peaks, runs):
        t, sig = train(n=chunk.size, fs=FS, peaks=chunk)
        parts.append(compute_features(segment(t, sig, "hopkinson_bar"), FS, n_boot=0))
    return as_peaks(pooled(parts))


def test_simulated_side_pools_every_main_peak_of_every_run() -> None:
    rng = np.random.default_rng(1)
    # three runs whose means differ: the pooled std holds the between-run spread too, as the
    # paper's statistics over its three experiments do (a mean of per-run CVs would not)
    peaks = np.concatenate([180 + 8 * rng.standard_normal(15), 200 + 8 * rng.standard_normal(15),
                            220 + 8 * rng.standard_normal(15)])
    f = _simulated(peaks, runs=3)
    assert f.n_impacts == 45
    assert f.mean == pytest.approx(peaks.mean(), rel=2e-3)
    assert f.std == pytest.approx(peaks.std(ddof=1), rel=2e-2)
    assert list(f.summary.index) == [("3c", "peak_torque"), ("cycle", "peak_cv")]


def test_gap_rows_of_a_peaks_bundle() -> None:
    measured = {"hb_medium": peak_features(read_peaks(TABLE1 / "hb_medium"))}
    rng = np.random.default_rng(2)
    sim = {"hb_medium": _simulated(230.0 + 10.0 * rng.standard_normal(40))}
    loc = localise(measured, sim, sigmas(measured, sim))
    assert len(loc) == 2 and set(loc.feature) == {"peak_torque", "peak_cv"}
    row = loc[loc.feature == "peak_torque"].iloc[0]
    assert row.z == pytest.approx((row.simulated - 192.2) / 20.6, rel=1e-12)
    assert row.z > 1.5  # 230 against 192 +- 21
    cv = loc[loc.feature == "peak_cv"].iloc[0]
    assert cv.z < -3  # about 4 % against 10.7 %: the simulation scatters far too little


def test_the_papers_table1_case_is_read(tmp_path: Path) -> None:
    inputs = read_inputs(TABLE1, progress=False)
    assert set(inputs.measured) == {"hb_slow", "hb_medium", "hb_fast"}
    assert all(isinstance(f, PeakFeatures) for f in inputs.measured.values())
    assert inputs.measured["hb_fast"].summary.at[("3c", "peak_torque"), "value"] == 209.0
    # a bundle that declares its DAQ rate keeps it
    case = tmp_path / "t1"
    shutil.copytree(TABLE1, case)
    meta = case / "hb_fast" / "meta.yaml"
    meta.write_text(meta.read_text() + "sample_rate_hz: 25000\n")
    assert read_inputs(case, progress=False).measured["hb_fast"].sample_rate_hz == 25000
