"""Replicate runs with the jaw scatter on: pooled features are the mean of the runs and as
uncertain as that mean; the FMU's runs differ by their phases only and repeat exactly."""

from __future__ import annotations

import numpy as np
import pytest

from impactsim.diagnosis.features import compute_features
from impactsim.diagnosis.replicates import pooled, scatter_draws
from impactsim.diagnosis.segmentation import segment
from impactsim.diagnosis.stats import standard_errors

from .synth import train

FS = 50000.0


def _run(seed: int, n: int = 30):
    rng = np.random.default_rng(seed)
    peaks = 200.0 * (1 - 0.3 * np.arange(n) * 0.025) + 12.0 * rng.standard_normal(n)
    t, sig = train(n=n, peaks=peaks, fs=FS)
    return compute_features(segment(t, sig, "hopkinson_bar"), FS, n_boot=0)


def test_pooled_features_are_the_mean_of_the_runs_with_the_mean_s_standard_error() -> None:
    runs = [(None, _run(s)) for s in range(4)]
    p = pooled([f for _, f in runs])
    s = p.summary
    each = [f.summary.loc[("3c", "peak_torque")] for _, f in runs]
    assert s.at[("3c", "peak_torque"), "value"] == pytest.approx(np.mean([r.value for r in each]), rel=1e-9)
    n = sum(int(r.n) for r in each)
    assert s.at[("3c", "peak_torque"), "n"] == n >= 100
    # per-bundle value: the mean of the runs' (each the relative slope, about -0.3 /s)
    slopes = [f.summary.at[("cycle", "peak_trend"), "value"] for _, f in runs]
    assert s.at[("cycle", "peak_trend"), "value"] == pytest.approx(np.mean(slopes), rel=1e-9)
    # standard errors: a bootstrap over every run's impacts on its own, i.e. those of the mean of
    # 4 runs, half of one run's (rms over the runs)
    row = list(s.index).index(("cycle", "peak_trend"))
    one = [standard_errors(f, n_boot=300).to_numpy(dtype=float)[row] for _, f in runs]
    four = standard_errors(p, n_boot=300).to_numpy(dtype=float)
    assert four[row] == pytest.approx(np.sqrt(np.mean(np.square(one))) / 2, rel=0.25)
    pk = list(s.index).index(("3c", "peak_torque"))
    one_pk = [standard_errors(f).to_numpy(dtype=float)[pk] for _, f in runs]
    assert four[pk] == pytest.approx(np.sqrt(np.mean(np.square(one_pk))) / 2, rel=0.1)
    # cycles renumbered run after run: the figures' per-impact tables keep every impact
    assert p.cycles.cycle.is_unique and len(p.cycles) == sum(len(f.cycles) for _, f in runs)


def test_a_single_run_is_not_pooled() -> None:
    f = _run(0)
    assert pooled([f]) is f
    with pytest.raises(ValueError, match="no replicate"):
        pooled([])


def test_scatter_draws_repeat_from_their_seed_and_differ_between_replicates() -> None:
    a, b = scatter_draws(0.2, 3, seed=5), scatter_draws(0.2, 3, seed=5)
    assert a == b and len({d["jaws.scatter_phase1"] for d in a}) == 3
    assert all(d["jaws.scatter_k"] == 0.2 and 0 <= d["jaws.scatter_phase2"] < 2 * np.pi for d in a)
    with pytest.raises(ValueError, match="amplitude >= 0"):
        scatter_draws(-0.1, 3, seed=0)


def test_replicate_runs_of_the_fmu_scatter_and_repeat_exactly() -> None:
    """Three runs of the bar with the jaw scatter on: their impact peaks differ (each run its own
    phases), a second call with the same parameters gives the same signals (common random
    numbers, so a fit compares parameter values on the same scatter), and without scatter the
    three would be one."""
    from impactsim.diagnosis.replicates import replicated
    from impactsim.diagnosis.simulation import BundleRun, FmuSimulator

    runs = {"hb": BundleRun("hopkinson_bar", "medium", 0.1)}
    sim = FmuSimulator(replicated(runs, {"hopkinson_bar": 3}, 0.3, seed=1))
    first, again = sim({}), sim({})
    assert isinstance(first["hb"], list) and len(first["hb"]) == 3
    peaks = [float(np.max(sig["torque_Nm"])) for _, sig in first["hb"]]
    assert np.ptp(peaks) > 0.01 * np.mean(peaks)
    for (_, x), (_, y) in zip(first["hb"], again["hb"]):
        assert np.array_equal(x["torque_Nm"], y["torque_Nm"])
    plain = FmuSimulator(replicated(runs, {"hopkinson_bar": 3}, 0.0, seed=1))({})
    assert np.array_equal(plain["hb"][0][1]["torque_Nm"], plain["hb"][2][1]["torque_Nm"])
