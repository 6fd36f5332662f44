"""The gap statistic in standard errors (sigma from the base, never from a candidate), the
measured-only bootstrap of delta chi², the check of the standard errors against independent
records, and the bounded grid search of the fits."""

from __future__ import annotations

import numpy as np
import pytest

from impactsim.diagnosis.localisation import localise
from impactsim.diagnosis.ranking import rank_candidates
from impactsim.diagnosis.search import NEAR, grid_search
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


@pytest.mark.parametrize("m", [0.07, 0.33, 0.58, 0.96])
def test_grid_search_finds_the_minimum_of_a_smooth_objective(m: float) -> None:
    calls = []

    def f(x: np.ndarray) -> float:  # smooth, not a parabola, flat far from the minimum
        calls.append(float(x[0]))
        return float(1.0 - np.exp(-((x[0] - m) / 0.3) ** 2) + 0.2 * (x[0] - m) ** 4)

    x, v, n = grid_search(f, [0.2], 6)
    grid = calls[:5]
    assert n == len(calls) <= 6 and grid == pytest.approx([0, 0.25, 0.5, 0.75, 1.0])
    best_grid = grid[int(np.argmin([f(np.array([g])) for g in grid]))]
    assert abs(x[0] - m) < 0.25 and abs(x[0] - m) <= abs(best_grid - m) + 1e-12
    x, _, n = grid_search(f, [0.2], 12)
    assert abs(x[0] - m) < 0.03 and n <= 12


def test_grid_search_two_parameters_within_budget_and_pinned_start() -> None:
    seen = []

    def f(x: np.ndarray) -> float:
        seen.append(tuple(x))
        return float((x[0] - 0.7) ** 2 + 0.5 * (x[1] - 0.2) ** 2)

    x, v, n = grid_search(f, [0.1, 0.5], 8)
    assert n == len(seen) == 8 and abs(x[0] - 0.7) <= 0.125 and abs(x[1] - 0.2) < 0.2
    seen.clear()
    grid_search(f, [0.37, 0.5], 5, pinned=[True, False])
    assert seen[0][0] == pytest.approx(0.37) or any(p[0] == pytest.approx(0.37) for p in seen[:5])


def test_grid_search_follows_a_diagonal_valley() -> None:
    """Two parameters that trade one against the other: the minimum (0.62, 0.35) lies in a valley
    along (1, 1), 60x steeper across it. One-parameter steps from the grid's best point zigzag
    and end 0.18-0.2 away with 12 or 18 evaluations; the quadratic surrogate step of the plane
    lands on it."""
    def f(x: np.ndarray) -> float:
        a, b = x[0] - 0.62, x[1] - 0.35
        return float((a + b) ** 2 + 60 * (a - b) ** 2 + 0.5 * a ** 4)

    for budget in (12, 18):
        x, v, n = grid_search(f, [0.2, 0.5], budget)
        assert n <= budget and np.linalg.norm(x - [0.62, 0.35]) < 0.01 and v < 1e-3


def test_grid_search_refines_a_square_root_scale_in_the_value() -> None:
    """A magnitude on a square-root scale (value = u²) whose chi² is quadratic in the value, steep
    beyond the minimum (v* = 0.16, u* = 0.4): the grid's best is u = 0.5 between a worse and a
    much worse neighbour. A parabola in u puts the vertex near the grid point; in the value it
    lands on the minimum. The same budget without `power` ends further away."""
    def f(x: np.ndarray) -> float:
        return float(1.0 + 400.0 * (x[0] ** 2 - 0.16) ** 2)

    x2, v2, n2 = grid_search(f, [0.2], 7, power=[2.0])
    x1, v1, _ = grid_search(f, [0.2], 7)
    assert n2 <= 7 and abs(x2[0] - 0.4) < 0.01 and v2 < 1.01
    assert abs(x1[0] - 0.4) > 2 * abs(x2[0] - 0.4)


def test_grid_search_probes_a_held_coordinate_close_by() -> None:
    """A second, not gridded coordinate (a base parameter at the control's optimum 0.5) is probed
    NEAR either side once the gridded one has converged, not a quarter range: a quarter range
    away the chi² is 100x worse."""
    seen = []

    def f(x: np.ndarray) -> float:
        seen.append(tuple(x))
        return float((x[0] - 0.3) ** 2 + 1000 * (x[1] - 0.5) ** 2)

    grid_search(f, [0.2, 0.5], 16, pinned=[False, True], grid_dims=1)
    held = {round(p[1], 6) for p in seen}
    assert {0.5 - NEAR, 0.5 + NEAR} <= held and max(abs(h - 0.5) for h in held) <= NEAR + 1e-9
    assert all(p[1] == 0.5 for p in seen[:5])  # the gridded coordinate first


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
