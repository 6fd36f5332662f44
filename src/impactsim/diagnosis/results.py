"""What a diagnosis writes: `diagnosis.json` (report.py), `report.html` with its summary,
sections and figures, and the tables beside it (localisation.csv, candidates.csv,
gap_per_feature.csv). Nothing here fits or simulates; it presents what run.py found."""

from __future__ import annotations

import html
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from ..atomic import write_text
from ..config.presets import rig_joints
from ..measurement.case import Case
from ..measurement.peaks import PeaksBundle
from . import figures, report
from .effects import CONTROL, EFFECTS, SIGNATURE_ROWS, SIGNATURES
from .features import DESCRIPTIONS, Features
from .how_far import how_far
from .localisation import heatmap
from .ranking import ALPHA, MIN_DELTA_CHI2, MIN_FRACTION, RULE, credited_rows, row_pairs
from .segmentation import STATES, Segmentation
from .stability import stability_sentence
from .structure import structure_left, structure_sentence
from .summary import summary_html


@dataclass
class Outcome:
    """A finished diagnosis: its document, where it was written, and what could not be done."""

    doc: dict
    json_path: Path
    html_path: Path
    missing: list[str] = field(default_factory=list)


def finish(out_dir: Path, name: str, case: Case | None, measured: Mapping[str, Features],
           msegs: Mapping[str, Segmentation], loc: pd.DataFrame, ranking: pd.DataFrame | None,
           verdict: str, missing: list[str], simsegs: Mapping[str, Mapping[str, Segmentation]],
           *, gaps: Mapping[str, float] | None = None,
           cand_tables: Mapping[str, pd.DataFrame] | None = None,
           base_params: Mapping[str, float] | None = None, calibrated_on: list[str] | None = None,
           calibration: Mapping | None = None, control: Mapping | None = None,
           stability: Mapping | None = None, redraws: Mapping[str, Mapping | None] | None = None,
           left_out: Mapping[str, str] | None = None,
           identifiability: Mapping[str, Mapping] | None = None,
           engine: Mapping | None = None) -> Outcome:
    """Write `diagnosis.json` (validated), `report.html`, its figures and the CSV tables of
    what run.py found into `out_dir`; `simsegs` are the simulated segmentations the signal
    figure shows beside the measured ones `msegs`; `left_out`: the unreadable bundles the user
    chose to leave out (bundle -> why), named on the report's first line."""
    control = control if control and "gap" in control else None
    gaps = gaps or {}
    best = str(ranking.effect.iloc[0]) if ranking is not None and len(ranking) else None
    far = _how_far(case, loc, best, cand_tables, control)
    if calibration and calibrated_on:  # what the calibration could not bring in: structure
        calibration = {**calibration, "structure": structure_left(
            loc, calibrated_on, calibration.get("states", []), _joints(case))}
    doc = report.build_document(name, calibrated_on=calibrated_on or [], calibration=calibration,
                                control=control, how_far=far, stability=stability,
                                redraws=redraws,
                                parameters=dict(base_params or {}),
                                gaps=gaps, localization=loc, ranking=ranking, verdict=verdict,
                                rule=RULE.format(alpha=ALPHA, min_delta_chi2=MIN_DELTA_CHI2,
                                                min_fraction=MIN_FRACTION) + (
                                    f"; gaps before and reductions are relative to the control "
                                    f"{CONTROL} (the same base re-fit without an effect)" if control else ""),
                                missing=missing, left_out=left_out, identifiability=identifiability,
                                engine=engine)
    jpath = report.write_json(doc, out_dir / "diagnosis.json")
    # the summary first, in words; the method last, for whoever checks the numbers
    roles = {n: case.role(n) for n in case.bundles} if case is not None else {}
    sections = [("Summary", summary_html(doc, loc, roles))]
    figs: list[tuple[str, Path, str]] = []
    if case is not None:
        sections.append(("The case", _case_html(case, msegs)))
        peaks = _peaks_html(case, loc)
        if peaks:
            sections.append(("Peak statistics", peaks))
    if calibration:
        sections.append(("Base calibration", _calibration_html(doc["baseline"]["calibrated_on"],
                                                               base_params or {}, calibration)))
    if gaps:
        sections.append(("Gap of the base model", report._table(pd.DataFrame(
            [(k, v) for k, v in gaps.items()], columns=["bundle set", "gap"]))))
    if len(loc):
        sections.append(("Where: largest discrepancies", _where_html(loc)))
        figs.append(("Localisation heat map",
                     heatmap(loc, out_dir / "heatmap.png", bundles=list(measured), roles=roles),
                     "z per C&C² state (rows) and feature (columns), one panel per bundle; red: simulation "
                     "above the measurement, blue: below."))
    blind = [r for r in doc["ranking"] if r.get("identifiable") is False]
    if blind:
        sections.append(("Not identifiable from these signals", "<ul>" + "".join(
            f"<li><b>{r['effect']}</b>: {html.escape(r['reason'])}. Not fitted, never the verdict.</li>"
            for r in blind) + "</ul>"))
    if ranking is not None and len(ranking):
        parts = _ranking_parts(out_dir, doc, ranking, loc, gaps, control, far, cand_tables or {},
                               case, list(measured), roles, verdict)
        sections += parts[0]
        figs += parts[1]
    if msegs:
        figs.append(("Signals", figures.signals_figure(out_dir / "signals.png", msegs,
                                                       {k: v for k, v in simsegs.items() if v}),
                     "Measured torque with the segmentation (shaded) and the simulations."))
    if len(loc):
        write_text(out_dir / "localisation.csv", loc.to_csv(index=False))
    hpath = report.write_html(out_dir / "report.html", doc, sections=sections, figures=figs,
                              appendix=[("How to read this", _method_html(doc))])
    return Outcome(doc, jpath, hpath, missing)


def _how_far(case: Case | None, loc: pd.DataFrame, best: str | None,
             cand_tables: Mapping[str, pd.DataFrame] | None, control: Mapping | None) -> dict | None:
    """how_far.py for the best candidate, against what the ranking judges by: the control
    where there is one, else the base."""
    if not (best and cand_tables and best in cand_tables and case is not None):
        return None
    ref = cand_tables[CONTROL] if control and CONTROL in cand_tables else loc
    return {"effect": best, "before": CONTROL if control else "base",
            **how_far(loc, ref, cand_tables[best], {s: case.names(s) for s in report.SETS})}


def _case_html(case: Case, msegs: Mapping[str, Segmentation]) -> str:
    rows = [(n, case.role(n), b.meta.rig, b.meta.speed, f"{b.meta.sample_rate_hz:g}",
             b.peaks.n_impacts if isinstance(b, PeaksBundle) else len(msegs[n].main) if n in msegs else "–")
            for n, b in case.bundles.items()]
    return (report._table(pd.DataFrame(
        rows, columns=["bundle", "role", "rig", "speed", "sample rate [Hz]", "main impacts"]))
        + "<p>calibrate: base parameters may be fitted here; diagnose: where the gap is located and "
          "candidate parameters are fitted; holdout: never fitted, the gap reduction is judged "
          "here.</p>")


def _peaks_html(case: Case, loc: pd.DataFrame) -> str:
    """The peak-statistics bundles as the paper gives them: measured and base-simulated peak mean
    and standard deviation, and how far off (empty if the case has none)."""
    rows = []
    for n, b in case.bundles.items():
        if not isinstance(b, PeaksBundle):
            continue
        at = {f: r for f, r in zip(loc[loc.bundle == n].feature, loc[loc.bundle == n].itertuples())}
        if "peak_torque" not in at or "peak_cv" not in at:
            continue
        m, s = at["peak_torque"].simulated, at["peak_torque"].simulated * at["peak_cv"].simulated
        st = b.peaks
        rows.append((n, case.role(n), b.meta.speed, f"{st.mean:.1f} ± {st.std:.1f} ({st.n_impacts})",
                     f"{m:.1f} ± {s:.1f}", f"{100 * (m / st.mean - 1):+.1f} %",
                     f"{100 * (s / st.std - 1):+.1f} %"))
    if not rows:
        return ""
    return (report._table(pd.DataFrame(rows, columns=["bundle", "role", "speed", "measured mean ± std (n)",
                                                      "base model mean ± std", "Δ mean", "Δ std"]))
            + "<p>Peak-statistics bundles hold only the mean and standard deviation of the torque maxima "
              "(the paper's Table 1); the base model is compared on those two.</p>")


def _where_html(loc: pd.DataFrame) -> str:
    show = loc.head(30).copy()
    show["description"] = [DESCRIPTIONS.get((s, f), ("", ""))[1] for s, f in zip(show.state, show.feature)]
    return report._table(show)


def _method_html(doc: Mapping) -> str:
    states = "; ".join(f"{s}: {text}" for s, (_, text) in STATES.items())
    return (f"<p>{html.escape(report.GAP_DEFINITION)}</p><p>States: {html.escape(states)}.</p>"
            f"<p>Significance: {html.escape(doc['significance_rule'])}.</p>")


RANKING_COLUMNS = ["effect", "key_element", "gap_diagnose_before", "gap_diagnose_after", "gap_holdout_before",
                   "gap_holdout_after", "reduction", "chi2_holdout_before", "chi2_holdout_after",
                   "delta_chi2", "delta_chi2_signature", "delta_chi2_lower", "delta_chi2_threshold",
                   "chi2_critical", "delta_chi2_lower_vs_recalibrated", "significant", "within_margin",
                   "evidence_all_bundles"]


def _ranking_parts(out_dir: Path, doc: Mapping, ranking: pd.DataFrame, loc: pd.DataFrame,
                   gaps: Mapping[str, float], control: Mapping | None, far: Mapping | None,
                   cand_tables: Mapping[str, pd.DataFrame], case: Case | None, bundles: list[str],
                   roles: Mapping[str, str], verdict: str
                   ) -> tuple[list[tuple[str, str]], list[tuple[str, Path, str]]]:
    """The report's sections and figures about the candidates, and the CSV tables beside it."""
    best = str(ranking.effect.iloc[0])
    sections = [("Which: candidate effects", _candidates_html(ranking, control, gaps))]
    stab = doc.get("stability")
    if stab:
        sections.append((f"How sure: {stab['effect']} drawn again", _stability_html(stab)))
    before = f"control {CONTROL}" if control else "base"
    figs = [("How far: gap before and after",
             figures.gap_figure(out_dir / "gaps.png", ranking, before=before),
             f"Excess gap G per bundle set (How to read this); dashed/dotted lines: the {before} "
             "(the 'before' of every candidate); bold: significant by the rule.")]
    if far is not None:
        figs.append((f"How far: per feature, {far['before']} vs with {best}",
                     figures.feature_gap_figure(out_dir / "gap_features.png", far["per_feature"], best,
                                                far["before"]),
                     f"Excess gap G of each feature over the rows of a bundle set, before (the "
                     f"{far['before']}) and with {best} (diagnosis.json: how_far); the features with "
                     "the largest gap before."))
    if best in cand_tables:
        sections.append((f"How far: per feature, base vs base + {best}",
                         _per_feature_html(out_dir, loc, cand_tables[best], best, case)))
    if cand_tables:
        # every candidate's rows, so a reader (or a re-ranking) sees what each one changed
        left = {r.effect: row_pairs(r.structure_rows)
                for r in ranking.itertuples() if isinstance(getattr(r, "structure_rows", None), list)}
        long = pd.concat([t.assign(candidate=n, credited=credited_rows(t, n, left.get(n, frozenset()))
                                   if n in SIGNATURE_ROWS else False)
                          for n, t in {"base": loc, **cand_tables}.items()],
                         ignore_index=True)
        write_text(out_dir / "candidates.csv", long.to_csv(index=False))
    tabs = {"base": loc, **({f"base + {verdict}": cand_tables[verdict]} if verdict in cand_tables else {})}
    figs.append(("Measured vs base vs base + effect, per state",
                 figures.z_by_state_figure(out_dir / "z_states.png", tabs, bundles, roles),
                 "Grey band: within measured scatter."))
    return sections, figs


def _candidates_html(ranking: pd.DataFrame, control: Mapping | None, gaps: Mapping[str, float]) -> str:
    cols = [c for c in RANKING_COLUMNS if c in ranking.columns]
    sig = pd.DataFrame([(n, EFFECTS[n].key_element, SIGNATURES[n],
                         ", ".join(f"{s}/{f}" for s, f in sorted(SIGNATURE_ROWS[n])))
                        for n in ranking.effect],
                       columns=["effect", "key element", "where it should show", "credited features"])
    return (_control_html(control, gaps) + report._table(ranking[cols])
            + "<p>What each candidate is expected to change:</p>" + report._table(sig)
            + "<p>Parameters fitted on calibrate + diagnose bundles only. A base "
            "parameter the calibration bends to absorb a candidate's effect on the calibrate "
            "bundles (a sagging battery looks like a stronger motor droop) is re-calibrated "
            "there with the effect on, at every fitted value of the effect (last column; "
            "only if the calibration fitted it):</p>"
            + report._table(pd.DataFrame(
                [(r.effect, r.parameters, _profiled(r.effect, r.parameters)) for r in ranking.itertuples()],
                columns=["effect", "fitted parameters", "re-calibrated with the effect on"])))


def _control_html(control: Mapping | None, gaps: Mapping[str, float]) -> str:
    if not control:
        return ""
    return ("<p><b>Judged against a control.</b> The base calibration sees only the calibrate "
            "bundles, so the structure of the other rigs (" + html.escape(", ".join(
                control["parameters"])) + ") is not determined by it. Every candidate re-fits "
            "these base parameters together with its own on calibrate + diagnose, and so does "
            f"a control <i>{CONTROL}</i> (base re-fit only, no effect, same freedom and "
            "budget; where a candidate's re-fitted values fit these bundles better without "
            "the effect, the control takes them): "
            + html.escape(", ".join(f"{k} = {v:.4g}" for k, v in control["parameters"].items()))
            + f"; its gap: diagnose {control['gap']['diagnose']:.3g}, holdout "
            f"{control['gap']['holdout']:.3g} (base: {gaps.get('diagnose', float('nan')):.3g}, "
            f"{gaps.get('holdout', float('nan')):.3g}). The 'before' gaps, reductions and "
            "the significance rule below are relative to this control, so a candidate wins "
            "only for what its own physics adds to the re-fitted base.</p>")


def _stability_html(stab: Mapping) -> str:
    return ("<p>" + html.escape(stability_sentence(stab)) + " The impact regimes are chaotic in the "
            "parameters, so one simulated holdout is one draw of the prediction; the rule's bootstrap "
            "resamples the measured impacts only. The verdict stays the ranking's.</p>" + report._table(
                pd.DataFrame(stab["points"]).rename(columns={"relative_change": "changed by"})))


def _per_feature_html(out_dir: Path, loc: pd.DataFrame, with_best: pd.DataFrame, best: str,
                      case: Case | None) -> str:
    """The largest base discrepancies beside the best candidate's; the whole table goes to
    gap_per_feature.csv."""
    per = loc[["bundle", "state", "feature", "z", "z_se"]].merge(
        with_best[["bundle", "state", "feature", "z", "z_se"]],
        on=["bundle", "state", "feature"], suffixes=("_base", f"_with_{best}"))
    per["role"] = [case.role(b) if case else "" for b in per.bundle]
    per = per[["bundle", "role", "state", "feature", "z_base", f"z_with_{best}", "z_se_base",
               f"z_se_with_{best}"]]
    write_text(out_dir / "gap_per_feature.csv", per.to_csv(index=False))
    return (report._table(per.head(30)) + "<p>The 30 largest base discrepancies; the full "
            "table is gap_per_feature.csv beside this report.</p>")


def _profiled(effect: str, fitted: Mapping[str, float]) -> str:
    """The base parameters a candidate re-calibrated, if it did (their fitted values are then
    among the candidate's parameters); empty where the calibration had not fitted them."""
    return ", ".join(n for n in EFFECTS[effect].profile if n in fitted)


def _joints(case: Case | None) -> dict[str, str | None]:
    """Bundle -> the joint preset of its rig (the key elements that exist there)."""
    if case is None:
        return {}
    joints = rig_joints()
    return {n: joints.get(getattr(getattr(b, "meta", None), "rig", None)) for n, b in case.bundles.items()}


def _calibration_html(on: list[str], params: Mapping[str, float], cal: Mapping) -> str:
    rows = [(t["name"], t["value"], t["sigma"], cal["features_before"].get(t["name"], float("nan")),
             cal["features_after"].get(t["name"], float("nan"))) for t in cal["targets"]]
    notes = "".join(f"<li>{html.escape(n)}</li>" for n in cal["notes"])
    return (f"<p>Fitted on {html.escape(', '.join(on))} only ({cal['simulated_runs']} simulations): "
            + html.escape(", ".join(f"{k} = {v:.4g}" for k, v in params.items()) or "nothing")
            + ". Not determined by the targets, kept at the model's values: "
            + html.escape(", ".join(cal["kept"]) or "none") + ".</p>"
            + report._table(pd.DataFrame(rows, columns=["target", "measured", "sigma", "before", "after"]))
            + _states_html(cal.get("states", []))
            + (f"<p>{html.escape(structure_sentence(cal['structure']))}</p>" if "structure" in cal else "")
            + (f"<ul>{notes}</ul>" if notes else ""))


def _states_html(steps: list[Mapping]) -> str:
    """The calibration state by state: what each step's targets determine."""
    if not steps:
        return ""
    rows = [(s["step"], " ".join(s["states"]) or "all", ", ".join(s["targets"]),
             ", ".join(f"{k} [{v[0]:.4g}, {v[1]:.4g}]" if k in s["ci95"] else k
                       for k, v in ((k, s["ci95"].get(k)) for k in s["fitted"])) or "none",
             ", ".join(s["undetermined"]) or "none") for s in steps]
    return ("<p>State by state (each step fits the key elements of its states on the features "
            "those states produce; the 95 % intervals of what its targets determine):</p>"
            + report._table(pd.DataFrame(rows, columns=["step", "C&C² states", "targets",
                                                        "fitted [95 % interval]",
                                                        "not determined, kept"])))
