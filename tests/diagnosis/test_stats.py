"""The gap statistic in standard errors (sigma from the base, never from a candidate), the
measured-only bootstrap of delta chi² and the check of the standard errors against independent
records."""

from __future__ import annotations

import numpy as np
import pytest

from impactsim.diagnosis.localisation import localise
from impactsim.diagnosis.ranking import rank_candidates
from impactsim.diagnosis.stats import (
    REL_MODEL,
    delta_chi2,
    leave_one_out_chi2,
    measured_replicates,
    sigmas,
    standard_errors,
)

from .sides import side

HOLD = ["h1", "h2"]


@pytest.fixture(scope="module")
def s() -> dict:
    return {"meas_sag": side(0.5, 0.0, 100), "meas_plain": side(0.0, 0.0, 200), "base": side(0.0, 0.0, 300),
            "sag": side(0.5, 0.0, 400), "twin": side(0.0, 0.0, 800)}


def _peak(t, b: str = "h1"):
    return t[(t.bundle == b) & (t.state == "3c") & (t.feature == "peak_torque")].iloc[0]


def test_sigma_is_measured_and_base_standard_error_not_the_candidates(s) -> None:
    meas, base = s["meas_sag"], s["base"]
    # an erratic candidate: large impact-to-impact scatter of its own
    erratic = side(0.5, 0.0, 400)
    for f in erratic.values():
        f.summary.loc[("3c", "peak_torque"), "std"] *= 20.0
    sig = sigmas(meas, base)
    m, b = meas["h1"].summary, base["h1"].summary
    key = ("3c", "peak_torque")
    se_m, se_b = m.at[key, "std"] / np.sqrt(m.at[key, "n"]), b.at[key, "std"] / np.sqrt(b.at[key, "n"])
    want = np.sqrt(se_m ** 2 + se_b ** 2 + (REL_MODEL * m.at[key, "value"]) ** 2)
    assert sig["h1"][key] == pytest.approx(want, rel=1e-12)
    # the candidate's own scatter would have shrunk its z by a factor of several
    assert sigmas(meas, erratic)["h1"][key] > 5 * want
    row = _peak(localise(meas, erratic, sig))
    assert row.z_se == pytest.approx((row.simulated - row.measured) / want, rel=1e-12)
    # rank_candidates takes sigma from `base` by default, not from the candidate
    r = rank_candidates(meas, base, {"battery_sag": erratic}, diagnose=["d1"], holdout=HOLD, n_boot=20)
    t1 = localise(meas, erratic, sig)
    t1 = t1[t1.bundle.isin(HOLD)]
    assert r.table.chi2_holdout_after.iloc[0] == pytest.approx(float(np.nansum(t1.z_se ** 2)), rel=1e-9)


def test_per_bundle_standard_error_of_a_simulated_side_is_bootstrapped() -> None:
    f = side(0.0, 0.0, 300)["h1"]  # a simulated side carries no bootstrap se of its own
    f.summary.loc[f.summary.kind == "bundle", "se"] = np.nan
    se = standard_errors(f)
    trend = se[("cycle", "peak_trend")]
    assert np.isfinite(trend) and trend > 0
    assert se[("3c", "peak_torque")] == pytest.approx(
        f.summary.at[("3c", "peak_torque"), "std"] / np.sqrt(f.summary.at[("3c", "peak_torque"), "n"]))


def test_measured_only_bootstrap_is_unbiased(s) -> None:
    meas, base = s["meas_plain"], s["base"]
    sig = sigmas(meas, base)
    t0 = localise(meas, base, sig)
    reps = {b: measured_replicates(meas[b], 0, 200) for b in HOLD}
    # a candidate equal to the base explains nothing, in every replicate
    same = delta_chi2(meas, t0, localise(meas, base, sig), reps, HOLD)
    assert same["delta_chi2"] == 0 and np.all(same["boot"] == 0)
    # another realisation of the same model: no real improvement, not significant
    twin = delta_chi2(meas, t0, localise(meas, s["twin"], sig), reps, HOLD)
    assert np.quantile(twin["boot"], 0.05) < 10
    # a true effect: the replicates centre on the point value (the old resampling of the simulated
    # sides too pulled every reduction towards 0)
    sag = s["meas_sag"]
    sig = sigmas(sag, base)
    reps = {b: measured_replicates(sag[b], 0, 200) for b in HOLD}
    d = delta_chi2(sag, localise(sag, base, sig), localise(sag, s["sag"], sig), reps, HOLD)
    spread = np.std(d["boot"])
    assert d["delta_chi2"] > 100 and abs(np.median(d["boot"]) - d["delta_chi2"]) < 0.5 * spread


def test_true_effect_is_significant_and_a_twin_of_the_base_is_not(s) -> None:
    r = rank_candidates(s["meas_sag"], s["base"], {"battery_sag": s["sag"], "hand_reaction": s["twin"]},
                        diagnose=["d1"], holdout=HOLD, n_boot=200)
    top = r.table.iloc[0]
    assert r.verdict == "battery_sag" and top.delta_chi2_lower >= 10
    assert top.chi2_holdout_before > top.chi2_critical and top.reduction > 0.5
    other = r.table.set_index("effect").loc["hand_reaction"]
    assert not other.significant and not other.within_margin
    # measurement without the effect: the base already agrees, nothing is significant
    r = rank_candidates(s["meas_plain"], s["base"], {"battery_sag": s["sag"], "hand_reaction": s["twin"]},
                        diagnose=["d1"], holdout=HOLD, n_boot=200)
    assert r.verdict == "none" and not r.table.significant.any()


def test_leave_one_out_chi2_is_one_for_honest_errors_and_grows_with_a_missed_scatter() -> None:
    rng = np.random.default_rng(4)
    k, n = 200, 20
    sd = rng.uniform(0.5, 3.0, n)  # every feature its own scale
    honest = rng.normal(10.0, sd, (k, n))
    sigma = np.tile(sd, (k, 1))
    assert abs(np.mean(leave_one_out_chi2(honest, sigma)) - 1.0) < 0.1
    # sigmas half the real ones: chi² / N = 1 / (1/4 + 1/(K-1)) ~ 3.9
    assert 3.5 < np.mean(leave_one_out_chi2(honest, sigma / 2)) < 4.4
    # a scatter between records that a record's own errors cannot see (one offset per record,
    # shared by its features, as a draw of the jaw-contact phases shifts all the pulse means)
    shifted = honest + rng.normal(0.0, 1.0, (k, 1)) * sd
    assert 1.7 < np.mean(leave_one_out_chi2(shifted, sigma)) < 2.3
