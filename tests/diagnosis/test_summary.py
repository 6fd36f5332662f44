"""The report's summary in words: it names the rule's failed parts exactly when the ranking
finds a candidate not significant, shows values in readable units, and puts the gap in the
states that hold it."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from impactsim.diagnosis.ranking import rank_candidates
from impactsim.diagnosis.summary import quantity, state_shares, summary_html, where_html, why_not

from .sides import side

KW = dict(diagnose=["d1"], holdout=["h1", "h2"], n_boot=100)


@pytest.mark.parametrize("value,unit,text", [
    (1.714e-5, "s", "17.1 µs"), (0.0263, "s", "26.3 ms"), (2.5, "s", "2.5 s"), (3e-9, "s", "0.003 µs"),
    (179.4, "N·m", "179 N·m"), (0.07, "-", "0.07"), (math.nan, "s", "–"),
])
def test_quantities_read_in_their_unit(value, unit, text) -> None:
    assert quantity(value, unit) == text


def test_why_not_agrees_with_the_ranking(sides) -> None:
    """Over rankings where candidates pass and fail each part of the rule (a true effect, wrong
    ones, a weak one, a re-calibration that explains it all), a candidate gets reasons exactly
    when the ranking calls it not significant."""
    runs = [
        rank_candidates(sides["meas_sag"], sides["base"], {"battery_sag": sides["sag"], "anvil_torsion_mode":
                        sides["ring"], "hand_reaction": sides["tiny"]}, **KW),
        rank_candidates(sides["meas_plain"], sides["base"], {"battery_sag": sides["sag"],
                        "anvil_torsion_mode": sides["ring"]}, **KW),
        rank_candidates(side(0.0, 25.0, 900), sides["base"],
                        {"anvil_torsion_mode": side(0.0, 2.5, 500)}, **KW),
        rank_candidates(sides["meas_sag"], sides["base"], {"battery_sag": sides["sag"]},
                        references={"battery_sag": side(0.5, 0.0, 700)}, **KW),
    ]
    rows = [r for run in runs for r in run.table.to_dict("records")]
    assert any(r["significant"] for r in rows) and sum(not r["significant"] for r in rows) >= 3
    for r in rows:
        assert (why_not(r) == []) == r["significant"], (r["effect"], why_not(r))
    # the re-calibrated sag fails on its own re-calibration only
    recal = runs[3].table.iloc[0].to_dict()
    assert [w.split(" (")[0] for w in why_not(recal)] == [
        "it adds too little to its own re-calibrated base without the effect"]


LOC = pd.DataFrame({
    "bundle": ["bj_fast", "hb_slow", "hb_slow", "bj_fast"], "state": ["3c", "4", "3c", "cycle"],
    "feature": ["rise_time", "undershoot", "peak_torque", "peak_cv"],
    "measured": [1.71e-5, -12.0, 180.0, 0.1], "simulated": [3.13e-5, -6.7, 178.0, 0.1],
    "z": [4.26, 2.1, -0.5, math.nan], "z_se": [3.0, 4.0, -1.0, math.nan]})


def test_the_gap_is_placed_in_states_by_their_chi2() -> None:
    s = state_shares(LOC)
    assert list(s.index) == ["4", "3c"]  # 16 against 9 + 1; the row without z counts nowhere
    assert s["4"] == pytest.approx(16 / 26) and s.sum() == pytest.approx(1.0)


def test_where_names_the_largest_discrepancy_with_its_values() -> None:
    text = where_html(LOC, {"bj_fast": "holdout"}, top=1)
    assert "<b>bj_fast</b> (holdout), main impact (3c), <b>rise_time</b>" in text
    assert "simulated 31.3 µs, measured 17.1 µs" in text and "4.3 measured scatters above" in text
    assert "undershoot" not in text.split("</ol>")[0]
    assert "abatement after the pulse (4) 62%, main impact (3c) 38%" in text


def test_a_verdict_is_summarised_with_its_holdout_reduction(sides) -> None:
    r = rank_candidates(sides["meas_sag"], sides["base"], {"battery_sag": sides["sag"]}, **KW)
    row = r.table.iloc[0]
    doc = {"verdict": r.verdict, "ranking": [dict(row, parameters={"motor.sag_V_per_kJ": 12.5},
                                                  within_margin=False)]}
    text = summary_html(doc, LOC, {})
    assert r.verdict == "battery_sag"
    assert f"shrinks from {row.gap_holdout_before:.3g} to" in text and f"by {row.reduction:.0%}" in text
    assert "motor.sag_V_per_kJ = 12.5" in text and "No other candidate" in text


def test_a_summary_without_holdout_gaps_still_reads(sides) -> None:
    """A case whose holdout bundles could not be read has no holdout gap (None in the
    document): the summary says so instead of failing the report."""
    r = rank_candidates(sides["meas_sag"], sides["base"], {"battery_sag": sides["sag"]}, **KW)
    row = dict(r.table.iloc[0], parameters={}, within_margin=False, gap_holdout_before=None,
               gap_holdout_after=None, reduction=None)
    for verdict in ("battery_sag", "none"):
        text = summary_html({"verdict": verdict, "ranking": [row]}, LOC, {})
        assert "shrinks from – to –" in text or "gap – → –" in text
