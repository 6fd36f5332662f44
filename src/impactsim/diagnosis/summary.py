"""The report's opening summary: where the gap lies, which effect explains it and how far it
shrinks, in sentences an engineer reads without knowing the method. Every number comes from
the diagnosis document or the localisation table; nothing is recomputed here, so the summary
cannot disagree with diagnosis.json."""

from __future__ import annotations

import html
import math
from collections.abc import Mapping
from typing import Any

import pandas as pd

from .effects import EFFECTS, SIGNATURES
from .features import DESCRIPTIONS
from .ranking import failed_parts
from .segmentation import STATES
from .stability import stability_sentence

STATE_NAMES = {s: label for s, (label, _) in STATES.items()}
# a time reads best in the unit that keeps its mantissa between 1 and 1000
_TIME_UNITS = ((1.0, "s"), (1e-3, "ms"), (1e-6, "µs"))
SHARE_SHOWN = 0.10  # states holding less of the gap than this are not named


def quantity(value: float, unit: str) -> str:
    """`value` with its unit, times scaled to s / ms / µs."""
    if not math.isfinite(value):
        return "–"
    if unit == "s" and value != 0:
        scale, name = next(((f, n) for f, n in _TIME_UNITS if abs(value) >= f), _TIME_UNITS[-1])
        return f"{value / scale:.3g} {name}"
    return f"{value:.3g}" + ("" if unit in ("", "-") else f" {unit}")


def state_shares(loc: pd.DataFrame) -> pd.Series:
    """Each C&C² state's share of the base model's chi² (sum of z_se² over all bundles'
    rows), largest first: where the gap lies, state by state."""
    rows = loc[loc.z_se.notna()] if "z_se" in loc.columns else loc.iloc[:0]
    if not len(rows):
        return pd.Series(dtype=float)
    chi2 = (rows.z_se ** 2).groupby(rows.state).sum()
    return (chi2 / chi2.sum()).sort_values(ascending=False)


def where_html(loc: pd.DataFrame, roles: Mapping[str, str], top: int = 3) -> str:
    """The largest discrepancies in words, and the states that hold most of the gap."""
    rows = loc[loc.z.notna()].head(top)
    if not len(rows):
        return "<p>No feature could be compared between simulation and measurement.</p>"
    items = []
    for r in rows.itertuples():
        unit, text = DESCRIPTIONS.get((r.state, r.feature), ("", ""))
        side = "above" if r.z > 0 else "below"
        items.append(
            f"<li><b>{html.escape(r.bundle)}</b> ({html.escape(roles.get(r.bundle, ''))}), "
            f"{html.escape(STATE_NAMES.get(r.state, r.state))}, <b>{html.escape(r.feature)}</b>"
            + (f" ({html.escape(text)})" if text else "")
            + f": simulated {quantity(r.simulated, unit)}, measured {quantity(r.measured, unit)}; "
              f"the simulation lies {abs(r.z):.1f} measured scatters {side} the measurement.</li>")
    shares = state_shares(loc)
    named = [f"{html.escape(STATE_NAMES.get(s, s))} {v:.0%}" for s, v in shares.items() if v >= SHARE_SHOWN]
    share = (f"<p>Share of the base model's gap (χ²) by C&C² state: {', '.join(named)}.</p>"
             if named else "")
    return f"<p>The base model is furthest from the measurement at:</p><ol>{''.join(items)}</ol>{share}"


def why_not(r: Mapping[str, Any]) -> list[str]:
    """The parts of the significance rule a candidate fails (ranking.failed_parts), in words."""
    def num(key: str) -> float:
        v = r.get(key)
        return float("nan") if v is None else float(v)

    words = {
        "sure": f"its credited improvement is not sure enough (5 % bootstrap quantile of Δχ² "
                f"{num('delta_chi2_lower'):.3g}, needed ≥ {num('delta_chi2_threshold'):.3g})",
        "gap": f"where it should show, the measurement is within noise of the model (χ² "
               f"{num('chi2_signature_before'):.3g} on {num('n_rows_signature'):.0f} rows, noise level "
               f"{num('chi2_critical'):.3g})",
        "holdout": f"it makes the held-out bundles as a whole worse (Δχ² {num('delta_chi2'):.3g})",
        "recalibrated": f"it adds too little to its own re-calibrated base without the effect (Δχ² "
                        f"{num('delta_chi2_signature_vs_recalibrated'):.3g}, 5 % quantile "
                        f"{num('delta_chi2_lower_vs_recalibrated'):.3g})",
    }
    return [words[part] for part in failed_parts(r)]


def _structure_rows(r: Mapping[str, Any]) -> str:
    """The rows a candidate is not credited on (ranking: structure_rows), and why, in words."""
    return ("on " + ", ".join(html.escape(x) for x in r["structure_rows"])
            + ": structure on the calibrate bundles (more than 2 scatter units off after the base "
            "calibration) that its fit leaves there")


def _params(p: Mapping[str, float | None]) -> str:
    return ", ".join(f"{k} = {v:.4g}" for k, v in p.items() if v is not None) or "no parameters"


def _gap(g: float | None) -> str:
    """A gap as the document has it: None where a bundle set had no comparable row."""
    if g is None:
        return "–"
    return "0 (as close as the measured scatter can tell)" if g == 0 else f"{g:.3g}"


def _before(doc: Mapping[str, Any]) -> str:
    if "control" not in doc:
        return ""
    return (" Before means the base model with the same re-fitted rig parameters ("
            + html.escape(", ".join(doc["control"]["parameters"])) + ") but without the effect.")


def _stability(doc: Mapping[str, Any]) -> str:
    # report.validate has made sure that a stability record is the first candidate's
    stab = doc.get("stability")
    return f"<p>{html.escape(stability_sentence(stab))}</p>" if stab else ""


def which_html(doc: Mapping[str, Any]) -> str:
    """The verdict's evidence: what the effect was fitted to, how far the held-out gap shrinks,
    how sure that is; with no verdict, the closest candidate and why it falls short."""
    blind = [r["effect"] for r in doc.get("ranking") or [] if r.get("identifiable") is False]
    blind_text = (f"<p>Not identifiable from these signals (not fitted, never the verdict): "
                  f"{html.escape(', '.join(blind))}; the reasons are below.</p>" if blind else "")
    ranking = [r for r in doc.get("ranking") or [] if r.get("identifiable") is not False]
    if not ranking:
        return blind_text or "<p>No candidate effect was evaluated.</p>"
    return _which_fitted(doc, ranking) + blind_text


def _which_fitted(doc: Mapping[str, Any], ranking: list[Mapping[str, Any]]) -> str:
    hold = "held-out bundles (never fitted)"
    best = ranking[0]
    v = doc["verdict"]
    if v != "none":
        e = EFFECTS[v]
        red = best.get("reduction")
        parts = [f"<p>With <b>{html.escape(v)}</b> (key element {html.escape(e.key_element)}; expected "
                 f"to show as {html.escape(SIGNATURES.get(v, '?'))}) added and fitted "
                 f"({html.escape(_params(best['parameters']))}), "
                 f"the gap on the {hold} shrinks from {_gap(best['gap_holdout_before'])} to "
                 f"{_gap(best['gap_holdout_after'])}" + (f", by {red:.0%}" if red is not None else "")
                 + f" (on the diagnose bundles, where it was fitted: {_gap(best['gap_diagnose_before'])} to "
                 f"{_gap(best['gap_diagnose_after'])}).{_before(doc)}</p>"]
        if best.get("delta_chi2_lower") is not None:
            parts.append(f"<p>Where this effect should show, it removes Δχ² = "
                         f"{best['delta_chi2_signature']:.3g} of the gap; in 95 % of bootstrap resamples of "
                         f"the measured impacts at least {best['delta_chi2_lower']:.3g} (needed: "
                         f"{best['delta_chi2_threshold']:.3g}).</p>")
        if best.get("structure_rows"):
            parts.append(f"<p>Not credited {_structure_rows(best)}.</p>")
        far = doc.get("how_far") or {}
        if far.get("effect") == v:
            moved = sorted((r for r in far["per_feature"] if r["set"] == "holdout"
                            and None not in (r["gap_before"], r["gap_after"])),
                           key=lambda r: r["gap_after"] - r["gap_before"])[:3]
            moved = [r for r in moved if r["gap_after"] < r["gap_before"]]
            if moved:
                parts.append("<p>On the held-out bundles it closes most of the gap in: " + "; ".join(
                    f"{html.escape(STATE_NAMES.get(r['state'], r['state']))} {html.escape(r['feature'])} "
                    f"({r['gap_before']:.3g} → {r['gap_after']:.3g})" for r in moved) + ".</p>")
            per = [r for r in far.get("per_bundle") or [] if r["set"] == "holdout"
                   and None not in (r["gap_before"], r["gap_after"])]
            if len(per) > 1:
                parts.append("<p>Per held-out bundle: " + "; ".join(
                    f"{html.escape(r['bundle'])} {_gap(r['gap_before'])} → {_gap(r['gap_after'])}"
                    + (" (unchanged)" if r["gap_before"] == r["gap_after"] > 0 else "") for r in per)
                    + ".</p>")
        parts.append(_stability(doc))
        close = [r for r in ranking[1:] if r.get("within_margin")]
        parts.append("<p>" + (f"Not to be told apart from it on the {hold}: "
                              f"{html.escape(', '.join(r['effect'] for r in close))}."
                              if close else "No other candidate comes within the significance margin.")
                     + "</p>")
        tied = [r for r in [best, *close] if r.get("evidence_all_bundles") is not None]
        if len(tied) > 1:
            parts.append("<p>Among these the verdict goes to the one that explains every bundle best where "
                         "their physics shows (χ² + 2 per fitted parameter, on the rows of all their "
                         "signatures): " + "; ".join(f"{html.escape(r['effect'])} "
                                                     f"{r['evidence_all_bundles']:.3g}" for r in tied)
                         + ".</p>")
        return "".join(parts)
    parts = [f"<p>No candidate effect explains a significant part of the gap on the {hold}. "
             f"Closest: <b>{html.escape(best['effect'])}</b> (gap {_gap(best['gap_holdout_before'])} → "
             f"{_gap(best['gap_holdout_after'])})"]
    reasons = why_not(best)
    if best.get("structure_rows"):
        reasons.append(f"it is not credited {_structure_rows(best)}, so what it moves there "
                       "elsewhere is the base model's missing law, not this effect")
    if not reasons and best.get("of"):
        reasons = [f"it passes the rule on its fit's own holdout prediction, but only in "
                   f"{best['significant_in']} of {best['of']} predictions drawn again (below)"]
    parts.append(": " + "; ".join(reasons) + ".</p>" if reasons else ".</p>")
    parts.append(_stability(doc))
    parts.append("<p>What remains is then a difference none of the candidates is: the model's structure "
                 "against the tool's, or an effect outside the vocabulary; the table of discrepancies "
                 "below says where it is.</p>")
    return "".join(parts)


def summary_html(doc: Mapping[str, Any], loc: pd.DataFrame, roles: Mapping[str, str]) -> str:
    """Where, which and how far in a few sentences, for the top of report.html."""
    out = ["<h3>Where the gap lies</h3>", where_html(loc, roles) if len(loc) else
           "<p>No localisation (see what is missing above).</p>"]
    if doc.get("ranking"):
        out += ["<h3>Which effect, and how far the gap shrinks</h3>", which_html(doc)]
    return "".join(out)
