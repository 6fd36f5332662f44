"""How far, per feature: each (state, feature)'s excess gap over a bundle set's rows, before and
after, and totals that are the gaps of the whole set."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from impactsim.diagnosis.how_far import how_far


def _table(z_se: list[float]) -> pd.DataFrame:
    return pd.DataFrame({"bundle": ["d1", "d1", "h1", "h1", "h2"],
                         "state": ["3c", "4", "3c", "4", "3c"],
                         "feature": ["peak_torque", "hf_energy", "peak_torque", "hf_energy", "peak_torque"],
                         "z": z_se, "z_se": z_se})


def test_per_feature_gaps_and_totals() -> None:
    base = _table([3.0, 1.0, 4.0, 2.0, 2.0])
    before = _table([3.0, 1.0, 3.0, 2.0, 1.0])
    after = _table([1.0, 1.0, 1.0, 3.0, math.nan])
    far = how_far(base, before, after, {"diagnose": ["d1"], "holdout": ["h1", "h2"]})
    rows = {(r["set"], r["state"], r["feature"]): r for r in far["per_feature"]}
    peak = rows[("holdout", "3c", "peak_torque")]
    # G = sqrt(max(chi²/N - 1, 0)): before (9 + 1) / 2 - 1 = 4 -> 2; after only h1's row counts
    assert peak["n_rows"] == 2 and peak["gap_before"] == pytest.approx(2.0)
    assert peak["gap_after"] == pytest.approx(0.0) and peak["gap_base"] == pytest.approx(math.sqrt(9.0))
    assert rows[("holdout", "4", "hf_energy")]["gap_after"] == pytest.approx(math.sqrt(8.0))
    assert rows[("diagnose", "4", "hf_energy")]["gap_before"] == 0.0  # within noise
    # the holdout's features, largest gap before first
    hold = [r["feature"] for r in far["per_feature"] if r["set"] == "holdout"]
    assert hold == ["peak_torque", "hf_energy"]
    # totals: the whole set's rows, (9 + 4 + 1) / 3 - 1 before
    assert far["total"]["holdout"]["gap_before"] == pytest.approx(math.sqrt(14 / 3 - 1))
    assert far["total"]["holdout"]["gap_after"] == pytest.approx(math.sqrt(10 / 2 - 1))


def test_per_bundle_gaps_show_a_bundle_the_effect_leaves_alone() -> None:
    """The holdout's total pools h1, which the effect brings within noise, with h2, which it
    leaves as it was: per bundle the two are told apart."""
    before = _table([3.0, 1.0, 3.0, 2.0, 2.0])
    after = _table([1.0, 1.0, 1.0, 1.0, 2.0])
    far = how_far(before, before, after, {"diagnose": ["d1"], "holdout": ["h1", "h2"]})
    per = {(r["set"], r["bundle"]): r for r in far["per_bundle"]}
    assert set(per) == {("diagnose", "d1"), ("holdout", "h1"), ("holdout", "h2")}
    h1, h2 = per[("holdout", "h1")], per[("holdout", "h2")]
    assert h1["n_rows"] == 2 and h1["gap_before"] == pytest.approx(math.sqrt(13 / 2 - 1))
    assert h1["gap_after"] == 0.0
    assert h2["gap_before"] == h2["gap_after"] == pytest.approx(math.sqrt(3.0))
    # the total lies between: pooled, the untouched bundle keeps it above 0
    assert 0.0 < far["total"]["holdout"]["gap_after"] < far["total"]["holdout"]["gap_before"]
