"""How far the best candidate's result holds when its holdout prediction is drawn again.

Why: the impact regimes are chaotic in the parameters. On the fifth benchmark set's sag case,
pinned at the truth, a change of the sag by 1e-5 of itself took the holdout reduction from 0.56
to 0.44 and the 5 % quantile of the credited delta chi² from 13.7 to -3.3, against a threshold
of 10 (benchmarks/README.md, "How near the truth a verdict holds"). No fit resolves such a
change, so one simulated holdout is one draw of the prediction, and a verdict that passes the
rule by a hair on that draw may fail on the next. The bootstrap of the significance rule
(ranking.py) resamples the measured impacts only, with the simulations fixed, so it cannot show
this.

The check: the best candidate's fitted parameters (its own and the re-fitted base ones) times
1 + d for each d of PERTURBATIONS, the holdout bundles simulated again there, and the same rule
applied to each prediction, with the fitting bundles' features and the candidate's magnitude-0
reference held. The report gives the spread of the reduction and in how many of the points the
candidate is significant, and that decides: a best candidate significant in fewer than
MIN_SHARE of the points (the fit's own and its redraws) is not the verdict (`holds`), since one
draw of the chaos made it significant and the next would not. Then the next significant
candidate of the ranking is drawn again, and so on (`first_that_holds`): the verdict is the
first significant candidate that holds, and every candidate drawn again carries its share.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from .features import Features
from .simulation import SimulationError

if TYPE_CHECKING:
    from .candidates import CandidateResults
    from .decision import Decision

PERTURBATIONS = (1e-5, -1e-5, 2e-5, -2e-5)
MIN_SHARE = 0.8  # of the points (4 of 5): one redraw may flip, two may not
KEYS = ("reduction", "delta_chi2", "delta_chi2_signature", "delta_chi2_lower", "significant")


def perturbed(parameters: Mapping[str, float], d: float) -> dict[str, float]:
    """Every value times 1 + d. A value of 0 stays 0: a magnitude at 0 is the base law exactly,
    and moving it off 0 would switch an effect on rather than redraw the same prediction."""
    return {k: float(v) * (1.0 + d) for k, v in parameters.items()}


def _point(row: pd.Series, d: float) -> dict[str, Any]:
    out: dict[str, Any] = {"relative_change": d}
    for k in KEYS:
        v = row.get(k)
        out[k] = bool(v) if k == "significant" else (None if v is None or not np.isfinite(v) else float(v))
    return out


def verdict_stability(effect: str, parameters: Mapping[str, float],
                      predict: Callable[[Mapping[str, float]], Mapping[str, Features]],
                      rank_one: Callable[[Mapping[str, Features]], pd.Series],
                      fitted: Mapping[str, Features],
                      perturbations: Sequence[float] = PERTURBATIONS) -> dict[str, Any]:
    """The stability record of `effect` (module docstring). `parameters`: its fitted values;
    `predict(params)`: the holdout features simulated at `params` (bundles its fit acts on);
    `rank_one(features)`: the ranking row of the candidate with those features for every
    bundle; `fitted`: its features at the fit (all bundles). The first point is the fit itself
    (d = 0), ranked the same way, so its numbers are the ranking's."""
    points = [_point(rank_one(fitted), 0.0)]
    for d in perturbations:
        points.append(_point(rank_one({**fitted, **predict(perturbed(parameters, d))}), d))
    red = [p["reduction"] for p in points if p["reduction"] is not None]
    q05 = [p["delta_chi2_lower"] for p in points if p["delta_chi2_lower"] is not None]
    return {"effect": effect, "points": points,
            "significant_in": sum(p["significant"] for p in points), "of": len(points),
            "reduction_range": [min(red), max(red)] if red else None,
            "delta_chi2_lower_range": [min(q05), max(q05)] if q05 else None}


def holds(stab: Mapping[str, Any]) -> bool:
    """The best candidate stays the verdict: significant in at least MIN_SHARE of the points."""
    return stab["significant_in"] >= MIN_SHARE * stab["of"] - 1e-12


def first_that_holds(order: Sequence[str], significant: Mapping[str, bool],
                     redraw: Callable[[str], Mapping[str, Any] | None]
                     ) -> tuple[str, dict[str, Mapping[str, Any] | None]]:
    """The verdict among the candidates in ranking order: the first significant one whose
    redraws hold (`redraw(name)`: its stability record, None if it could not be drawn again, in
    which case its verdict rests on the fit's draw alone), else "none"; and the records made."""
    records: dict[str, Mapping[str, Any] | None] = {}
    for name in order:
        if not significant.get(name):
            continue
        records[name] = rec = redraw(name)
        if rec is None or holds(rec):
            return name, records
    return "none", records


def stability_sentence(stab: Mapping[str, Any]) -> str:
    """The report's words for a stability record."""
    n, k = stab["of"], stab["significant_in"]
    d = max(abs(p["relative_change"]) for p in stab["points"])
    red = stab.get("reduction_range")
    if not red:
        spread = "the holdout reduction is undefined"
    elif f"{red[0]:.2f}" == f"{red[1]:.2f}":
        spread = f"the holdout reduction stays {red[0]:.2f}"
    else:
        spread = f"the holdout reduction ranges {red[0]:.2f}–{red[1]:.2f}"
    if k == n:
        holds = f"{stab['effect']} is significant in all {n} predictions"
    elif k == 0:
        holds = f"{stab['effect']} is significant in none of the {n} predictions"
    elif k >= MIN_SHARE * n - 1e-12:
        holds = (f"{stab['effect']} is significant in {k} of the {n} predictions (at least "
                 f"{MIN_SHARE:.0%} needed)")
    else:
        holds = (f"{stab['effect']} is significant in only {k} of the {n} predictions (at least "
                 f"{MIN_SHARE:.0%} needed): one draw of the chaos made it significant, so it is not "
                 "the verdict")
    return (f"Predicted again at the fitted parameters changed by up to {d:.0e} of themselves "
            f"({n - 1} runs beside the fit's own, a change far below what the fit resolves), {spread} "
            f"and {holds}.")


def redraw_verdict(d: Decision, fitted: CandidateResults, n_boot: int, progress: bool,
                   missing: list[str]) -> None:
    """first_that_holds over the ranking of `d` (changed in place): the verdict is the first
    significant candidate whose redraws hold, moved to the ranking's top; the best is drawn
    again even when nothing is significant, for the report."""
    def redraw(name: str) -> dict | None:
        try:
            return _redraw(name, fitted, n_boot, progress)
        except (SimulationError, ValueError) as e:
            missing.append(f"stability of {name} not checked: {e}")
            return None

    order = [n for n in d.ranking.effect if n in fitted.features]
    significant = dict(zip(d.ranking.effect, d.ranking.significant.astype(bool)))
    if d.verdict == "none":
        d.redraws = {order[0]: redraw(order[0])} if order else {}
    else:
        d.verdict, d.redraws = first_that_holds(order, significant, redraw)
    if d.verdict != "none":
        if d.redraws.get(d.verdict) is None:
            missing.append(f"{d.verdict} not drawn again (stability): the verdict rests on one draw")
        first = d.ranking.effect == d.verdict
        d.ranking = pd.concat([d.ranking[first], d.ranking[~first]], ignore_index=True)
    top = str(d.ranking.effect.iloc[0])
    d.stability = d.redraws.get(top)


def _redraw(name: str, fitted: CandidateResults, n_boot: int, progress: bool) -> dict:
    """verdict_stability for `name`, ranked as rank_candidates ranks it (alone: its row does
    not depend on the other candidates)."""
    from tqdm import tqdm

    from .ranking import rank_candidates

    fits, params, refs = fitted.fits, fitted.parameters, fitted.references
    bar = tqdm(total=len(PERTURBATIONS), desc=f"stability of {name}", disable=not progress)
    holdout = fits.holdout_of(name)

    def predict(p: Mapping[str, float]) -> dict[str, Features]:
        f = holdout(p)
        bar.update(1)
        return f

    def rank_one(f: Mapping[str, Features]) -> pd.Series:
        return rank_candidates(fits.measured, fits.base, {name: f}, diagnose=fits.case.diagnose,
                               holdout=fits.hold, parameters={name: params[name]}, n_boot=n_boot,
                               sigma=fits.sigma, control=fits.control["features"] if fits.control else None,
                               references={name: refs[name]} if name in refs else None,
                               calibrate=fits.case.calibrate).table.iloc[0]
    try:
        return verdict_stability(name, params[name], predict, rank_one, fitted.features[name])
    finally:
        bar.close()
