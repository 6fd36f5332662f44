"""How far the gap shrinks with an effect, feature by feature: for every C&C² state and feature,
the excess gap over the rows of a bundle set (diagnose, holdout) before and after, next to the
totals the ranking gives. "Before" is what the ranking judges against (the base re-fit control
where there is one), and the base model is given too. Same G as everywhere (stats.excess_gap
of the z_se, localisation.py), so the totals are exactly the ranking's gaps."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import pandas as pd

from .localisation import gap
from .report import _num

SETS = ("diagnose", "holdout")


def how_far(base: pd.DataFrame, before: pd.DataFrame, after: pd.DataFrame,
            sets: Mapping[str, Sequence[str]]) -> dict[str, Any]:
    """`base`, `before`, `after`: localisation tables (localise) of the base model, of the
    ranking's reference and of base + effect; `sets`: bundle names per set. Returns
    {"total": {set: {gap_base, gap_before, gap_after}}, "per_feature": [{set, state, feature,
    n_rows, gap_base, gap_before, gap_after}, ...], "per_bundle": [{set, bundle, n_rows, gap_base,
    gap_before, gap_after}, ...]}, per set the features with the largest gap before first; NaN (no
    finite row) is None. Per bundle, because an effect acts on one rig: the set's total pools a
    bundle it cannot change (a bolted-joint effect and the slow bar) with the one it can."""
    out: dict[str, Any] = {"total": {}, "per_feature": [], "per_bundle": []}
    tabs = {"base": base, "before": before, "after": after}
    for s in SETS:
        bundles = list(sets.get(s, ()))
        out["total"][s] = {f"gap_{k}": _num(gap(t, bundles)) for k, t in tabs.items()}
        for b in bundles:
            n = int(before[before.bundle == b].z_se.notna().sum())
            if n:
                out["per_bundle"].append({"set": s, "bundle": b, "n_rows": n,
                                          **{f"gap_{k}": _num(gap(t, [b])) for k, t in tabs.items()}})
        rows = []
        keys = before[before.bundle.isin(bundles)][["state", "feature"]].drop_duplicates()
        for state, feature in keys.itertuples(index=False):
            sub = {k: t[t.bundle.isin(bundles) & (t.state == state) & (t.feature == feature)]
                   for k, t in tabs.items()}
            n = int(sub["before"].z_se.notna().sum())
            if n == 0:
                continue
            rows.append({"set": s, "state": state, "feature": feature, "n_rows": n,
                         **{f"gap_{k}": _num(gap(t)) for k, t in sub.items()}})
        rows.sort(key=lambda r: -(r["gap_before"] or 0.0))
        out["per_feature"] += rows
    return out
