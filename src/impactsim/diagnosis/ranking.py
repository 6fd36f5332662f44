"""Which unmodelled effect: the ranking of the fitted candidates and its significance rule.

Significance rule (`rank_candidates`, statistics in stats.py). Every row's sigma comes from the
measurement and the *base* simulation, fixed for all candidates. "Before" is the base model, or,
when base parameters are re-fitted (BASE_REFIT), the control that re-fits only those (at the
best no-effect point of its own fit and of every candidate's re-fitted values, run.py). A
candidate is credited only where its physics is expected to show: delta chi² = chi²_before -
chi²_after over the holdout rows of its SIGNATURE_ROWS (the spec's "where it should show", as
features), finite on both sides, without the rows that are structure on the calibrate bundles
and that its fit leaves there (structure.py: what the base calibration cannot bring within 2
scatter units is a law the base model lacks, and a candidate that moves such a row elsewhere but
not where it was found absorbs that law rather than showing its own), with its sampling
distribution by a bootstrap over the measured impacts only (simulations fixed; a censored row
keeps its bounded point z). A candidate is *significant* if the lower `alpha` quantile (5 %) of
that credited delta chi² is at least MIN_DELTA_CHI2 and at least MIN_FRACTION of the
before-model's chi² on those rows (the spec's "explains a significant part of the gap": a real
effect explains much of the gap where it acts, a candidate nibbling at a structural mismatch 2 %
of it), the before-model's chi² on those rows exceeds the upper `alpha` quantile of chi² with N
degrees of freedom (there is a gap beyond noise where it acts), and it does not make the holdout
as a whole worse (delta chi² over all holdout rows > 0). A candidate that re-calibrates a base
parameter with its effect on (fit.py, profile) has a freedom the control lacks: at magnitude 0
it is the control with that parameter fitted again by another objective, which on ex_none alone
won the verdict (battery_sag at sag 0, motor.d_m 0.00131 against the calibration's 0.00197).
Against that magnitude-0 point its credited delta chi² must be at least MIN_DELTA_CHI2 with a
lower `alpha` quantile above 0: the effect adds something the re-calibration does not. (The full
test there, size and fraction at the quantile, was too strict: on the project's jaw-edge case
the re-calibrated jaw damping alone explains part of the weak-impact rows, and the fitted edge
contact, within 15 % of the truth, added 27.7 with a quantile of 7.3.)

Why credit only the signature: data from another simulator or a real tool never fit the base
exactly (examples: chi²/N of 35-50 on the holdout), and any candidate with a free parameter
absorbs some of that structural mismatch somewhere, e.g. the anvil's torsion mode narrowing
the bolted joint's thread-torque pulse. Counting that as evidence names an effect for a case
without one; scaling the threshold with the misfit (the Birge ratio, tried) also hides a real
effect, whose own signal is part of the misfit. An effect that is really there improves the
rows where its physics acts.

The ranking lists significant candidates first, by their delta chi² over all holdout rows (the
holdout gap reduction), then the others by credited delta chi²; the verdict is the first
candidate if it is significant, else `none`. A runner-up is *within the margin* of
the best if the lower `alpha` quantile of the paired bootstrap difference of their chi² over
the holdout rows of both signatures together is <= 0 (`_margin`: both on the same rows); the
report flags such ambiguity. Among the best and the significant runners-up within its margin the
holdout cannot choose, so the verdict goes to the one with the lowest chi² + 2k over every bundle
on the rows of all their signatures (`_evidence`, k its fitted parameters): the fitting bundles
hold the evidence the holdout lacks. The reported gaps are the excess gap G of
stats.py over all rows and reduction = 1 - G_after / G_before.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from .effects import EFFECTS, SIGNATURE_ROWS, rows_mask, signature_mask
from .features import Features
from .localisation import gap, localise
from .stats import delta_chi2, measured_replicates, reduction, sigmas
from .structure import unexplained


@dataclass
class Ranking:
    table: pd.DataFrame  # one row per candidate, best first
    verdict: str
    rule: str
    boot: pd.DataFrame  # bootstrap reductions, one column per candidate


ALPHA = 0.05  # the lower quantile of the bootstrap a credited delta chi² must clear
MIN_DELTA_CHI2 = 10.0  # a real effect explains at least this much chi² beyond resampling ...
MIN_FRACTION = 0.1  # ... and at least this part of the chi² on its signature rows


def failed_parts(row: Mapping[str, Any], min_delta_chi2: float = MIN_DELTA_CHI2) -> list[str]:
    """The parts of the significance rule (module docstring) a ranking row fails; none: it is
    significant. The one place the rule is decided (the report's summary words its result):
    "sure" (the credited delta chi²'s lower quantile below its threshold), "gap" (the chi² where
    it should show within noise), "holdout" (worse over all holdout rows), "recalibrated" (a
    row with a magnitude-0 reference: the effect adds less than `min_delta_chi2` to it, or not
    beyond resampling chance; the size and fraction tests are against the control)."""
    def num(key: str) -> float:
        v = row.get(key)
        return np.nan if v is None else float(v)

    out = []
    if not num("delta_chi2_lower") >= num("delta_chi2_threshold"):
        out.append("sure")
    if not num("chi2_signature_before") > num("chi2_critical"):
        out.append("gap")
    if not num("delta_chi2") > 0:
        out.append("holdout")
    if row.get("delta_chi2_signature_vs_recalibrated") is not None and not (
            num("delta_chi2_signature_vs_recalibrated") >= min_delta_chi2
            and num("delta_chi2_lower_vs_recalibrated") > 0):
        out.append("recalibrated")
    return out


def rank_candidates(measured: Mapping[str, Features], base: Mapping[str, Features],
                    candidates: Mapping[str, Mapping[str, Features]], *, diagnose: Sequence[str],
                    holdout: Sequence[str], parameters: Mapping[str, Mapping[str, float]] | None = None,
                    n_boot: int = 200, alpha: float = ALPHA, min_delta_chi2: float = MIN_DELTA_CHI2,
                    min_fraction: float = MIN_FRACTION, seed: int = 0,
                    control: Mapping[str, Features] | None = None,
                    sigma: Mapping[str, pd.Series] | None = None,
                    references: Mapping[str, Mapping[str, Features]] | None = None,
                    calibrate: Sequence[str] = ()) -> Ranking:
    """Rank candidate effects by their credited holdout delta chi²; see the module docstring for
    the rule. `base` and every `candidates[name]` map bundle names (diagnose + holdout) to the
    simulated features of the base model and of the base model + that effect (fitted).
    `control`: the features of the base-re-fit-only control (BASE_REFIT); when given it replaces
    `base` as the "before" of every gap, chi² and reduction, so a candidate is credited only for
    what its own physics adds to the same re-fit freedom. `sigma`: per-row sigma (stats.sigmas);
    None: from `base` (never from a candidate or the control). `references[name]`: the features
    of a profiled candidate at magnitude 0 with its base parameter re-calibrated (fit.py); such
    a candidate must also improve on it (module docstring), so that the re-calibration, which
    the control does not have, earns it nothing (columns *_vs_recalibrated). `calibrate`: the
    calibrate bundles, whose features `base`, `control` and the candidates carry too; a
    signature row that is structure there (structure.py) and that a candidate leaves there is
    not credited to it (column structure_rows)."""
    sig = sigma if sigma is not None else sigmas(measured, base)
    ref = control if control is not None else base
    holdout = [b for b in holdout if b in measured and b in ref]
    t0 = localise(measured, ref, sig)
    gd0, gh0 = gap(t0, diagnose), gap(t0, holdout)
    # one set of measured resamples for every candidate: paired replicates
    reps = {b: measured_replicates(measured[b], seed, n_boot) for b in holdout}
    rows, boots, tables, left = [], {}, {}, {}
    for name, feats in candidates.items():
        t1 = tables[name] = localise(measured, feats, sig)
        left[name] = unexplained(t0, t1, calibrate) & SIGNATURE_ROWS.get(name, frozenset())
        gh1, gd1 = gap(t1, holdout), gap(t1, diagnose)
        total = delta_chi2(measured, t0, t1, reps, holdout)
        dc = delta_chi2(measured, t0[credited_rows(t0, name, left[name])],
                        t1[credited_rows(t1, name, left[name])], reps, holdout)
        boots[name] = dc["boot"]
        lower = float(np.quantile(dc["boot"], alpha)) if n_boot and dc["n_rows"] else np.nan
        crit = float(stats.chi2.ppf(1 - alpha, dc["n_rows"])) if dc["n_rows"] else np.inf
        threshold = max(min_delta_chi2, min_fraction * dc["chi2_before"])
        vs_ref = {}
        if references and name in references:
            tr = localise(measured, references[name], sig)
            dr = delta_chi2(measured, tr[credited_rows(tr, name, left[name])],
                            t1[credited_rows(t1, name, left[name])], reps, holdout)
            lower_r = float(np.quantile(dr["boot"], alpha)) if n_boot and dr["n_rows"] else np.nan
            vs_ref = {"delta_chi2_signature_vs_recalibrated": dr["delta_chi2"],
                      "delta_chi2_lower_vs_recalibrated": lower_r}
        eff = EFFECTS.get(name)
        rows.append({"effect": name, "key_element": eff.key_element if eff else "",
                     "parameters": dict((parameters or {}).get(name, {})),
                     "gap_diagnose_before": gd0, "gap_diagnose_after": gd1,
                     "gap_holdout_before": gh0, "gap_holdout_after": gh1, "reduction": reduction(gh0, gh1),
                     "chi2_holdout_before": total["chi2_before"], "chi2_holdout_after": total["chi2_after"],
                     "n_rows_holdout": total["n_rows"], "delta_chi2": total["delta_chi2"],
                     "n_rows_signature": dc["n_rows"], "chi2_signature_before": dc["chi2_before"],
                     "chi2_critical": crit, "delta_chi2_signature": dc["delta_chi2"],
                     "delta_chi2_lower": lower, "delta_chi2_threshold": threshold,
                     "structure_rows": row_names(left[name]), **vs_ref})
        rows[-1]["significant"] = not failed_parts(rows[-1], min_delta_chi2)
    table = pd.DataFrame(rows)
    boot = pd.DataFrame(boots)
    rule = RULE.format(alpha=alpha, min_delta_chi2=min_delta_chi2, min_fraction=min_fraction)
    if table.empty:
        return Ranking(table, "none", rule, boot)
    # significant candidates first, by their delta chi² over all holdout rows (the holdout gap
    # reduction); the others by credited delta chi². Credited values are sums over different
    # rows and do not rank two effects against each other: on the project's anvil case the
    # edge-contact fit was credited 460 on its rows and the torsion mode 404 on its, while over
    # the whole holdout they explained 423 and 988
    table["_order"] = np.where(table.significant, table.delta_chi2, table.delta_chi2_signature)
    table = table.sort_values(["significant", "_order"], ascending=[False, False],
                              na_position="last").drop(columns="_order").reset_index(drop=True)

    def close_to(best: str) -> list[bool]:
        # ambiguity is about the verdict: with none significant there is no best to be close to
        return [bool(n != best and bool(table.significant.iloc[0])
                     and _margin(measured, tables[best], tables[n], credited(best) | credited(n),
                                 reps, holdout, alpha) <= 0)
                for n in table.effect]

    def credited(name: str) -> frozenset[tuple[str, str]]:
        return SIGNATURE_ROWS.get(name, frozenset()) - left[name]

    best = str(table.effect.iloc[0])
    table["within_margin"] = close_to(best)
    tied = [best] + [n for n, s, w in zip(table.effect, table.significant, table.within_margin) if s and w]
    table["evidence_all_bundles"] = np.nan
    if len(tied) > 1:
        evidence = _evidence(tables, tied, parameters or {}, credited)
        table["evidence_all_bundles"] = [evidence.get(n, np.nan) for n in table.effect]
        winner = min(tied, key=lambda n: (evidence[n], tied.index(n)))
        if winner != best:
            first = table.effect == winner
            table = pd.concat([table[first], table[~first]]).reset_index(drop=True)
            best = winner
            table["within_margin"] = close_to(best)
    verdict = best if bool(table.significant.iloc[0]) else "none"
    return Ranking(table, verdict, rule, boot)


def credited_rows(table: pd.DataFrame, name: str, structure: frozenset[tuple[str, str]]) -> np.ndarray:
    """The rows of a localisation table a candidate is credited on: its signature without the
    structure rows it leaves on the calibrate bundles."""
    return signature_mask(table, name) & ~rows_mask(table, structure)


def row_names(rows: frozenset[tuple[str, str]]) -> list[str]:
    """(state, feature) rows as the "state/feature" names of the column structure_rows."""
    return [f"{st}/{f}" for st, f in sorted(rows)]


def row_pairs(names: Sequence[str]) -> frozenset[tuple[str, str]]:
    """The (state, feature) rows of structure_rows names (row_names' inverse)."""
    return frozenset(tuple(x.split("/", 1)) for x in names)


def _evidence(tables: Mapping[str, pd.DataFrame], tied: Sequence[str],
              parameters: Mapping[str, Mapping[str, float]],
              credited: Callable[[str], frozenset[tuple[str, str]]]) -> dict[str, float]:
    """chi² + 2 k (Akaike) of each tied candidate over every bundle (calibrate, diagnose and
    holdout), on the rows credited to any of them that are finite for each of them; k is
    the number of its fitted parameters. Why: the holdout cannot tell them apart (within the
    margin), and the fitting bundles then carry the evidence the holdout lacks. Both were fitted
    there, and the penalty levels a difference in their freedom. On the
    fourth benchmark set's TFP case the holdout put a Stribeck fit ahead (chi² 14.3 against 20.8
    on these rows) while on the diagnose bundles the Stribeck fit left 30.8 and TFP 6.4."""
    rows = frozenset().union(*(credited(n) for n in tied))
    key = ["bundle", "state", "feature"]
    z = None
    for n in tied:
        t = tables[n][rows_mask(tables[n], rows)][key + ["z_se"]].rename(columns={"z_se": n})
        z = t if z is None else z.merge(t, on=key)
    z = z[np.isfinite(z[list(tied)].astype(float)).all(axis=1)]
    return {n: float(np.sum(z[n].to_numpy(dtype=float) ** 2)) + 2.0 * len(parameters.get(n, {}))
            for n in tied}


def _margin(measured: Mapping[str, Features], t_best: pd.DataFrame, t_other: pd.DataFrame,
            rows: frozenset[tuple[str, str]], reps: Mapping[str, np.ndarray], holdout: Sequence[str],
            alpha: float) -> float:
    """Lower `alpha` quantile of chi²(other) - chi²(best) over the holdout `rows` (those credited
    to either: the union of both signatures), paired bootstrap; no rows: all. Both are judged on
    the same rows: comparing each one's own credited delta chi² let a Stribeck fit to
    friction-rising-with-preload data tie with the truth by improving the one row the two
    signatures share, while it did nothing on the truth's other rows."""
    def on(t: pd.DataFrame) -> pd.DataFrame:
        return t[rows_mask(t, rows)] if rows else t

    d = delta_chi2(measured, on(t_other), on(t_best), reps, holdout)
    return float(np.quantile(d["boot"], alpha)) if d["n_rows"] and len(d["boot"]) else np.nan


RULE = ("credited delta chi² = chi²_before - chi²_after over the holdout rows where the candidate's "
        "physics is expected to show (its signature features, listed with the ranking; z in standard "
        "errors, sigma from the base simulation), without the rows that stay more than 2 scatter units "
        "off on the calibrate bundles after the base calibration (structure the base model lacks) "
        "unless the candidate's fit accounts for them there too: within 2, or at least half way "
        "towards the measurement and no further off (structure_rows), bootstrap over "
        "the measured impacts only (impact cycles of every holdout bundle resampled with replacement, "
        "simulations fixed): a candidate is "
        "significant if the {alpha:.0%} quantile of its credited delta chi² is at least "
        "{min_delta_chi2:g} and at least {min_fraction:.0%} of chi²_before on those rows (it explains a "
        "significant part of the gap where it acts), chi²_before on those rows exceeds the {alpha:.0%} "
        "upper quantile of chi² with N (rows) degrees of freedom (a gap beyond noise where it acts) and "
        "its delta chi² over all holdout rows is positive (it does not make the holdout worse); a "
        "candidate that re-calibrates a base parameter with its effect on must also improve on itself "
        "at magnitude 0 with that parameter re-calibrated, by a credited delta chi² of at least "
        "{min_delta_chi2:g} with its {alpha:.0%} quantile above 0; "
        "significant candidates ranked by delta chi² over all holdout rows, the others after them by "
        "credited delta chi²; the verdict is the best significant one, else none, and only if it "
        "stays significant in at least 80 % of its holdout predictions drawn again at its parameters "
        "changed by a few parts in 1e5 (stability.py; the fit's own and four redraws); "
        "a runner-up is within the margin of the best if the {alpha:.0%} quantile of the paired "
        "difference of their chi² over the holdout rows of both signatures together is <= 0; among "
        "the best and the significant runners-up within its margin the verdict goes to the lowest "
        "chi² + 2 k (k fitted parameters) over every bundle (calibrate, diagnose, holdout) on the rows "
        "of all their signatures together (evidence_all_bundles)")
