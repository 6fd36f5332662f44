"""The diagnosis report: `diagnosis.json` (`impact-diagnosis/1`, ../shared/specs/diagnosis.md),
checked field by field before it is written (atomically), and a self-contained `report.html`."""

from __future__ import annotations

import base64
import html
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from ..atomic import write_bytes
from .effects import EFFECTS

FORMAT = "impact-diagnosis/1"
STATES = {"1", "2", "3a", "3b", "3c", "4", "5", "6a", "6b", "cycle", "tightening"}
SETS = ("calibrate", "diagnose", "holdout")
RANK_EXTRA = ("chi2_holdout_before", "chi2_holdout_after", "n_rows_holdout", "delta_chi2", "n_rows_signature",
              "chi2_signature_before", "delta_chi2_signature", "delta_chi2_lower", "delta_chi2_threshold",
              "chi2_critical", "delta_chi2_signature_vs_recalibrated", "delta_chi2_lower_vs_recalibrated",
              "significant", "within_margin", "evidence_all_bundles")
GAP_DEFINITION = (
    "gap of a bundle set = sqrt(max(chi²/N - 1, 0)), chi² = sum over its N (bundle, state, feature) "
    "rows of z_se², z_se = (simulated - measured) / sigma, sigma² = se_measured² + se_base² + "
    "(0.005 measured)² + resolution²: the standard errors of the measured value and of the base "
    "simulation's value (std / sqrt(n) for per-impact features, the bootstrap standard error over "
    "impacts for per-bundle features such as trends and time to 25 kN; the base's, never a "
    "candidate's, so every candidate is judged with the same sigma), a 0.5 % model tolerance and "
    "half a sample period for times / one event for counts. 0 means: the simulation agrees with the "
    "measurement as far as the finite number of impacts can tell; 1: each row is off by about one "
    "standard error beyond sampling noise. The localisation's z (and the heat map) is in units of "
    "the measured scatter instead (cycle-to-cycle standard deviation, floored at 2 % of the value): "
    "|z| = 1 is as far off as one impact scatters from the next. Time and impacts to 25 kN of a "
    "record that ends below 25 kN are censored: only a bound B is known (the value exceeds it). "
    "Measured censored: z = min(0, (simulated - B) / scale) (a simulation reaching 25 kN earlier is "
    "at least that far off, one that does not is consistent); simulation censored: z = max(0, (B - "
    "measured) / scale); censored on both sides: no z. These bounded z count in the gap with their "
    "sign.")


class ReportError(ValueError):
    """A diagnosis document that does not follow the spec; the message lists every problem."""


def _num(x: Any) -> float | None:
    """JSON has no NaN: a missing number is null."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _plain(obj: Any) -> Any:
    """`obj` as plain JSON values: numpy numbers as floats, NaN and infinities as null."""
    return json.loads(json.dumps(obj, default=float), parse_constant=lambda c: None)


def build_document(case: str, *, calibrated_on: Sequence[str], parameters: Mapping[str, float],
                   gaps: Mapping[str, float], localization: pd.DataFrame, ranking: pd.DataFrame | None,
                   verdict: str, rule: str, missing: Sequence[str] = (),
                   calibration: Mapping[str, Any] | None = None,
                   control: Mapping[str, Any] | None = None,
                   how_far: Mapping[str, Any] | None = None,
                   stability: Mapping[str, Any] | None = None,
                   redraws: Mapping[str, Mapping[str, Any] | None] | None = None,
                   left_out: Mapping[str, str] | None = None,
                   identifiability: Mapping[str, Mapping[str, Any]] | None = None,
                   engine: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The `impact-diagnosis/1` document. Besides the spec's fields it carries `engine` (what
    simulated: its kind and every file it read with its SHA-256),
    `significance_rule`, `gap_definition`, `status` ("complete"/"partial") and `missing`
    (what could not be done), so a partial report says what is missing, `how_far`: the
    best candidate's gap before and after per feature and bundle set (how_far.py), and
    `stability`: the best candidate's result with its holdout prediction drawn again
    (stability.py), and `left_out`: the unreadable bundles the user chose to leave out
    (`--skip-bad-bundles`), bundle -> why (the report is then partial). `identifiability`:
    identifiability.py's record per candidate checked; every ranking entry says whether it was
    identifiable, and the candidates that were not (never fitted) follow the fitted ones with
    their reason, their gaps the "before" ones and reduction 0."""
    loc = localization[localization.z.notna()] if len(localization) else localization
    doc: dict[str, Any] = {
        "format": FORMAT,
        "case": case,
        "baseline": {
            "calibrated_on": list(calibrated_on),
            "parameters": {k: _num(v) for k, v in parameters.items()},
            "gap": {s: _num(gaps.get(s)) for s in SETS},
        },
        # beyond the spec: z_se, the same discrepancy in standard errors (GAP_DEFINITION)
        "localization": [{"bundle": r.bundle, "state": r.state, "feature": r.feature, "z": _num(r.z),
                          **({"z_se": _num(r.z_se)} if hasattr(r, "z_se") else {})}
                         for r in loc.itertuples()],
        "ranking": [],
        "verdict": verdict,
        "significance_rule": rule,
        "gap_definition": GAP_DEFINITION,
        "status": "partial" if missing or left_out else "complete",
        "missing": list(missing),
        "left_out": dict(left_out or {}),
    }
    if engine:
        doc["engine"] = _plain(engine)
    if calibration:
        # beyond the spec: what the base calibration kept and how far it moved its targets
        doc["baseline"]["calibration"] = _plain(calibration)
    if control:
        # beyond the spec: the base-re-fit-only control that every ranking row's "before" is
        doc["control"] = {"name": "base_refit",
                          "description": "base parameters of the non-calibrate rigs re-fitted on "
                                         "calibrate + diagnose without any effect; every candidate "
                                         "re-fits the same ones, its gap_*_before and reduction are "
                                         "relative to this control",
                          "parameters": {k: _num(v) for k, v in control["parameters"].items()},
                          "gap": {s: _num(control["gap"].get(s)) for s in SETS}}
    if how_far:
        # beyond the spec: "how far", per feature and in total (issue: in the JSON too)
        doc["how_far"] = _plain(how_far)
    if stability:
        # beyond the spec: how far the best candidate's result holds under the regimes' chaos
        doc["stability"] = _plain(stability)
    if ranking is not None:
        for r in ranking.itertuples():
            doc["ranking"].append({
                "effect": r.effect, "key_element": r.key_element,
                "parameters": {k: _num(v) for k, v in dict(r.parameters).items()},
                "gap_diagnose_before": _num(r.gap_diagnose_before),
                "gap_diagnose_after": _num(r.gap_diagnose_after),
                "gap_holdout_before": _num(r.gap_holdout_before),
                "gap_holdout_after": _num(r.gap_holdout_after),
                "reduction": _num(r.reduction),
                # beyond the spec: the significance statistics (ranking.RULE)
                **{k: (_num(getattr(r, k)) if k != "significant" and k != "within_margin"
                       else bool(getattr(r, k)))
                   for k in RANK_EXTRA if hasattr(r, k)},
                **({"structure_rows": list(r.structure_rows)} if hasattr(r, "structure_rows") else {}),
                "identifiable": True})
    # the spec's per-candidate share of redraws in which it stayed significant (every candidate
    # drawn again: the first, and each significant one tried before the verdict)
    shares = {k: v for k, v in (redraws or {}).items() if v}
    if stability:
        shares.setdefault(stability["effect"], stability)
    for entry in doc["ranking"]:
        rec = shares.get(entry["effect"])
        if rec:
            entry.update(significant_in=int(rec["significant_in"]), of=int(rec["of"]))
    before = control["gap"] if control else gaps
    for name, rec in (identifiability or {}).items():
        if not rec["identifiable"]:
            doc["ranking"].append({
                "effect": name, "key_element": EFFECTS[name].key_element, "parameters": {},
                **{f"gap_{s}_{when}": _num(before.get(s)) for s in ("diagnose", "holdout")
                   for when in ("before", "after")},
                "reduction": 0.0, "significant": False, "identifiable": False, "reason": rec["reason"],
                "largest_shift": _plain(rec["largest"])})
    return doc


def validate(doc: Mapping[str, Any]) -> None:
    """Check every field the spec lists; raises ReportError naming all problems."""
    bad: list[str] = []

    def need(obj: Any, key: str, typ: type | tuple[type, ...], where: str, nullable: bool = False) -> Any:
        if not isinstance(obj, Mapping) or key not in obj:
            bad.append(f"{where}.{key}: missing")
            return None
        v = obj[key]
        if v is None and nullable:
            return None
        if not isinstance(v, typ) or isinstance(v, bool) and typ is not bool:
            bad.append(f"{where}.{key}: expected {typ}, got {type(v).__name__}")
            return None
        return v

    num = (int, float)
    if doc.get("format") != FORMAT:
        bad.append(f"format: expected {FORMAT!r}, got {doc.get('format')!r}")
    need(doc, "case", str, "")
    base = need(doc, "baseline", dict, "")
    if base is not None:
        need(base, "calibrated_on", list, "baseline")
        params = need(base, "parameters", dict, "baseline")
        for k, v in (params or {}).items():
            if v is not None and not isinstance(v, num):
                bad.append(f"baseline.parameters.{k}: expected a number")
        g = need(base, "gap", dict, "baseline")
        for s in SETS:
            if g is not None:
                v = need(g, s, num, "baseline.gap", nullable=True)
                if v is not None and v < 0:
                    bad.append(f"baseline.gap.{s}: negative")
    loc = need(doc, "localization", list, "") or []
    last = math.inf
    for i, e in enumerate(loc):
        w = f"localization[{i}]"
        need(e, "bundle", str, w)
        need(e, "feature", str, w)
        st = need(e, "state", str, w)
        if st is not None and st not in STATES:
            bad.append(f"{w}.state: {st!r} is not a C&C² state name or cycle/tightening")
        z = need(e, "z", num, w)
        if z is not None:
            if abs(z) > last + 1e-12:
                bad.append(f"{w}: not sorted by severity (|z| {abs(z):.3g} after {last:.3g})")
            last = abs(z)
    rank = need(doc, "ranking", list, "") or []
    names = []
    for i, e in enumerate(rank):
        w = f"ranking[{i}]"
        name = need(e, "effect", str, w)
        names.append(name)
        if name is not None and name not in EFFECTS:
            bad.append(f"{w}.effect: {name!r} is not in the effect vocabulary")
        ke = need(e, "key_element", str, w)
        if name in EFFECTS and ke != EFFECTS[name].key_element:
            bad.append(f"{w}.key_element: {ke!r}, expected {EFFECTS[name].key_element!r}")
        need(e, "parameters", dict, w)
        vals = {k: need(e, k, num, w, nullable=True) for k in
                ("gap_diagnose_before", "gap_diagnose_after", "gap_holdout_before", "gap_holdout_after",
                 "reduction")}
        ident = e.get("identifiable") if isinstance(e, Mapping) else None
        if ident is not None and not isinstance(ident, bool):
            bad.append(f"{w}.identifiable: expected true or false")
        if ident is False and not e.get("reason"):
            bad.append(f"{w}: not identifiable without a reason")
        if ident is False and i == 0 and doc.get("verdict") == name:
            bad.append(f"{w}: a candidate that is not identifiable is the verdict")
        hb, ha, red = vals["gap_holdout_before"], vals["gap_holdout_after"], vals["reduction"]
        if None not in (hb, ha, red) and hb > 0 and abs(red - (1 - ha / hb)) > 1e-9:
            bad.append(f"{w}.reduction: {red} != 1 - gap_holdout_after / gap_holdout_before")
    far = doc.get("how_far")
    if far is not None:
        if not isinstance(far, Mapping) or far.get("effect") not in names:
            bad.append("how_far.effect: not a candidate of the ranking")
        else:
            for part in ("per_feature", "per_bundle"):
                for i, r in enumerate(far.get(part) or []):
                    for k in ("gap_base", "gap_before", "gap_after"):
                        v = need(r, k, num, f"how_far.{part}[{i}]", nullable=True)
                        if v is not None and v < 0:
                            bad.append(f"how_far.{part}[{i}].{k}: negative")
    stab = doc.get("stability")
    if stab is not None:
        if not isinstance(stab, Mapping) or not names or stab.get("effect") != names[0]:
            bad.append("stability.effect: not the first candidate of the ranking")
        else:
            pts = need(stab, "points", list, "stability") or []
            for i, r in enumerate(pts):
                need(r, "relative_change", num, f"stability.points[{i}]")
                need(r, "reduction", num, f"stability.points[{i}]", nullable=True)
                need(r, "significant", bool, f"stability.points[{i}]")
            k = need(stab, "significant_in", int, "stability")
            if k is not None and k != sum(bool(r.get("significant")) for r in pts):
                bad.append("stability.significant_in: not the number of significant points")
    verdict = need(doc, "verdict", str, "")
    if verdict is not None and verdict != "none":
        if verdict not in EFFECTS:
            bad.append(f"verdict: {verdict!r} is neither an effect name nor 'none'")
        elif not names or names[0] != verdict:
            bad.append(f"verdict: {verdict!r} is not the best (first) candidate of the ranking")
    if bad:
        raise ReportError("diagnosis.json does not follow impact-diagnosis/1:\n  " + "\n  ".join(bad))


def write_json(doc: Mapping[str, Any], path: Path) -> Path:
    validate(doc)
    write_bytes(Path(path), (json.dumps(doc, indent=2, allow_nan=False) + "\n").encode())
    return Path(path)


def _img(png: Path) -> str:
    data = base64.b64encode(Path(png).read_bytes()).decode()
    return f'<img alt="{html.escape(Path(png).stem)}" src="data:image/png;base64,{data}">'


def _table(df: pd.DataFrame, floatfmt: str = "{:.3g}") -> str:
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in df.columns)
    body = []
    for row in df.itertuples(index=False):
        cells = []
        for v in row:
            if isinstance(v, float):
                cells.append("<td class=n>" + ("–" if not math.isfinite(v) else floatfmt.format(v)) + "</td>")
            else:
                cells.append(f"<td>{html.escape(str(v))}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><tr>{head}</tr>{''.join(body)}</table>"


CSS = """body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222;line-height:1.4}
table{border-collapse:collapse;margin:0.5em 0 1.5em;font-size:0.9em}td,th{border:1px solid #ccc;
padding:3px 7px}th{background:#eee}td.n{text-align:right;font-family:monospace}img{max-width:100%}
.verdict{font-size:1.4em;padding:0.6em;background:#f3f6fb;border-left:6px solid #3a6ea5}
.warn{background:#fff4e5;border-left:6px solid #e69500;padding:0.5em}"""


def write_html(path: Path, doc: Mapping[str, Any], *, sections: Sequence[tuple[str, str]],
               figures: Sequence[tuple[str, Path, str]], appendix: Sequence[tuple[str, str]] = ()) -> Path:
    """Self-contained HTML: `sections` = (title, HTML body) in order, then `figures` =
    (title, PNG path, caption), every image inlined as base64, then `appendix` like `sections`."""
    v = doc["verdict"]
    what = ("no candidate effect explains a significant part of the gap" if v == "none" else
            f"the unmodelled effect that best explains the gap is <b>{html.escape(v)}</b> "
            f"(key element {html.escape(EFFECTS[v].key_element)})")
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>Diagnosis {html.escape(doc['case'])}"
             f"</title><style>{CSS}</style></head><body>",
             f"<h1>Sim-to-real gap diagnosis: case {html.escape(doc['case'])}</h1>"]
    if doc.get("left_out"):
        items = "".join(f"<li><b>{html.escape(b)}</b>: {html.escape(why)}</li>"
                        for b, why in doc["left_out"].items())
        parts.append(f"<div class=warn><b>Bundles left out (--skip-bad-bundles):</b> "
                     f"{html.escape(', '.join(doc['left_out']))}, unreadable; the diagnosis ran "
                     f"without them.<ul>{items}</ul></div>")
    parts += [f"<p class=verdict>Verdict: <b>{html.escape(v)}</b> — {what}.</p>"]
    if doc.get("missing"):
        items = "".join(f"<li>{html.escape(m)}</li>" for m in doc["missing"])
        parts.append(f"<div class=warn><b>Partial report.</b> Not done:<ul>{items}</ul></div>")
    for title, body in sections:
        parts.append(f"<h2>{html.escape(title)}</h2>{body}")
    for title, png, caption in figures:
        parts.append(f"<h2>{html.escape(title)}</h2>{_img(png)}<p>{html.escape(caption)}</p>")
    for title, body in appendix:
        parts.append(f"<h2>{html.escape(title)}</h2>{body}")
    parts.append("</body></html>")
    write_bytes(Path(path), "\n".join(parts).encode())
    return Path(path)
