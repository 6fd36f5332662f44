"""Ranking and significance rule on synthetic feature tables: a known effect gets the verdict,
a control gets none, a candidate is judged against the re-fit control, credited only where its
physics shows and only for a significant part of the gap, and runners-up are compared on the
same rows."""

from __future__ import annotations

import numpy as np
import pytest

from impactsim.diagnosis import effects
from impactsim.diagnosis.effects import EFFECTS
from impactsim.diagnosis.features import compute_features
from impactsim.diagnosis.ranking import rank_candidates
from impactsim.diagnosis.segmentation import segment

from .sides import BUNDLES, FS, side
from .synth import train


def flat_at_the_sagged_mean() -> dict:
    """Constant peaks at the mean of the sagged trains of `side(0.5, ...)`: the level right, the
    trend not."""
    flat = {}
    for i, (b, dt) in enumerate(BUNDLES.items()):
        n = int(0.4 / dt)
        peaks = 200.0 * (1 - 0.5 * 0.5 * n * dt) + 8.0 * np.random.default_rng(700 + i).standard_normal(n)
        t, sig = train(n=n, interval=dt, fs=FS, peaks=peaks)
        sig["torque_Nm"] = sig["torque_Nm"] + np.random.default_rng(710 + i).normal(0, 1.5, t.size)
        flat[b] = compute_features(segment(t, sig, "hopkinson_bar"), FS, seed=700)
    return flat


def test_known_effect_gets_the_verdict(sides) -> None:
    r = rank_candidates(sides["meas_sag"], sides["base"],
                        {"battery_sag": sides["sag"], "anvil_torsion_mode": sides["ring"],
                         "hand_reaction": sides["tiny"]}, diagnose=["d1"], holdout=["h1", "h2"], n_boot=100)
    assert r.verdict == "battery_sag"
    top = r.table.iloc[0]
    assert top.effect == "battery_sag" and top.significant and top.reduction >= 0.5
    assert top.key_element == EFFECTS["battery_sag"].key_element
    assert top.gap_holdout_before > 1.5 and top.gap_holdout_after < top.gap_holdout_before / 2
    assert not r.table.significant.iloc[1:].any() and not r.table.within_margin.any()


def test_control_gets_none(sides) -> None:
    r = rank_candidates(sides["meas_plain"], sides["base"],
                        {"battery_sag": sides["sag"], "anvil_torsion_mode": sides["ring"],
                         "hand_reaction": sides["tiny"]}, diagnose=["d1"], holdout=["h1", "h2"], n_boot=100)
    assert r.verdict == "none"
    assert not r.table.significant.any()
    # wrong effects make the holdout worse, not better (a base within noise has gap 0: the
    # reduction of a worse candidate is then undefined, its chi² grows)
    wrong = r.table.set_index("effect").loc[["battery_sag", "anvil_torsion_mode"]]
    assert (wrong.gap_holdout_after > wrong.gap_holdout_before).all() and (wrong.delta_chi2 < -10).all()
    assert not (wrong.reduction >= 0).any()


def test_a_candidate_is_judged_against_the_base_refit_control(sides) -> None:
    """When re-fitting base parameters alone already explains the gap (the control side matches
    the measurement), a candidate with the same freedom earns nothing for it: its reduction is
    relative to the control and not significant, though against the plain base it would be."""
    cands = {"battery_sag": sides["sag"], "hand_reaction": sides["tiny"]}
    kw = dict(diagnose=["d1"], holdout=["h1", "h2"], n_boot=100)
    plain = rank_candidates(sides["meas_sag"], sides["base"], cands, **kw)
    assert plain.verdict == "battery_sag"
    judged = rank_candidates(sides["meas_sag"], sides["base"], cands, control=side(0.5, 0.0, 700), **kw)
    assert judged.verdict == "none" and not judged.table.significant.any()
    top = judged.table.set_index("effect").loc["battery_sag"]
    before = plain.table.set_index("effect").loc["battery_sag"].gap_holdout_before
    assert top.gap_holdout_before < 0.5 * before
    assert top.reduction < 0.2  # two gaps near measurement scatter: no credit for the sag


def test_a_candidate_is_credited_only_where_its_physics_shows(sides) -> None:
    """The same improvement (the measured ringing after each pulse matched) is evidence for
    anvil_torsion_mode, whose signature it is, but not for battery_sag, which should show as
    trends of peak and interval: absorbing a mismatch outside its signature earns nothing."""
    kw = dict(diagnose=["d1"], holdout=["h1", "h2"], n_boot=100)
    meas = side(0.0, 25.0, 900)
    as_mode = rank_candidates(meas, sides["base"], {"anvil_torsion_mode": sides["ring"]}, **kw)
    as_sag = rank_candidates(meas, sides["base"], {"battery_sag": sides["ring"]}, **kw)
    mode, sag = as_mode.table.iloc[0], as_sag.table.iloc[0]
    # identical features: identical totals ...
    assert sag.delta_chi2 == pytest.approx(mode.delta_chi2) and sag.delta_chi2 > 1000
    # ... but only the torsion mode is credited with them
    assert as_mode.verdict == "anvil_torsion_mode" and mode.delta_chi2_signature > 0.9 * mode.delta_chi2
    assert as_sag.verdict == "none" and not sag.significant
    assert sag.delta_chi2_lower < 10 and sag.n_rows_signature < sag.n_rows_holdout


def test_a_candidate_must_explain_a_significant_part_of_its_gap(sides) -> None:
    """Measured ringing 25x the base's: a candidate with a tenth of it improves the ringing rows
    far beyond resampling noise (delta chi² in the hundreds) but explains a few per cent of the gap
    there, which is not 'a significant part of the gap' (spec); half of it is."""
    kw = dict(diagnose=["d1"], holdout=["h1", "h2"], n_boot=100)
    meas = side(0.0, 25.0, 900)
    weak = rank_candidates(meas, sides["base"], {"anvil_torsion_mode": side(0.0, 2.5, 500)}, **kw)
    half = rank_candidates(meas, sides["base"], {"anvil_torsion_mode": side(0.0, 12.0, 500)}, **kw)
    w, h = weak.table.iloc[0], half.table.iloc[0]
    assert w.delta_chi2_lower > 100 and w.delta_chi2_signature < 0.1 * w.chi2_signature_before
    assert weak.verdict == "none" and not w.significant
    assert half.verdict == "anvil_torsion_mode" and h.delta_chi2_signature > 0.5 * h.chi2_signature_before


def test_the_margin_compares_two_candidates_on_the_same_rows(sides, monkeypatch) -> None:
    """Measured peaks falling over the run. `A` (the falling peaks) and `B` (constant peaks at
    the measured mean) share the mean-peak row; each is also credited with one row of its own,
    where each improves about as much. On their own rows they tie, but B leaves the peak trend,
    A's other row, as wrong as the base, while A gets B's row right as well: on the rows of both
    together A is clearly better, so B is not within the margin."""
    from impactsim.diagnosis import effects

    peak = ("3c", "peak_torque")
    monkeypatch.setitem(effects.SIGNATURE_ROWS, "A", frozenset({peak, ("cycle", "peak_trend")}))
    monkeypatch.setitem(effects.SIGNATURE_ROWS, "B", frozenset({peak, ("3c", "impulse")}))
    flat = flat_at_the_sagged_mean()
    r = rank_candidates(sides["meas_sag"], sides["base"], {"A": sides["sag"], "B": flat},
                        diagnose=["d1"], holdout=["h1", "h2"], n_boot=200)
    t = r.table.set_index("effect")
    assert r.verdict == "A" and t.loc["B", "significant"]
    # each one's credited delta chi² on its own rows: a tie by the paired bootstrap
    assert np.quantile(r.boot["A"] - r.boot["B"], 0.05) <= 0
    # ... but not on the same rows
    assert not t.loc["B", "within_margin"]


def test_a_recalibrated_candidate_must_beat_itself_at_magnitude_zero(sides) -> None:
    """A profiled candidate at magnitude 0 is the control with one base parameter fitted again:
    when that alone already explains the gap (its magnitude-0 point matches the measurement as
    well as the fitted candidate), the candidate earns nothing, though against the control it
    would be significant; with a magnitude-0 point like the base it keeps its verdict."""
    kw = dict(diagnose=["d1"], holdout=["h1", "h2"], n_boot=100)
    cands = {"battery_sag": sides["sag"]}
    twin = side(0.5, 0.0, 700)  # another realisation of the sagged model
    same = rank_candidates(sides["meas_sag"], sides["base"], cands, references={"battery_sag": twin}, **kw)
    row = same.table.iloc[0]
    assert row.delta_chi2_lower >= row.delta_chi2_threshold  # against the control alone: significant
    assert same.verdict == "none" and not row.significant and row.delta_chi2_lower_vs_recalibrated < 10
    kept = rank_candidates(sides["meas_sag"], sides["base"], cands, references={"battery_sag": sides["base"]},
                           **kw)
    assert kept.verdict == "battery_sag"
    assert kept.table.iloc[0].delta_chi2_lower_vs_recalibrated == pytest.approx(row.delta_chi2_lower)


def test_significant_candidates_are_ranked_over_the_whole_holdout(sides, monkeypatch) -> None:
    """Two significant candidates: `B` (constant peaks at the measured mean) is credited more on
    its own rows than `A` (the falling peaks, the truth) on its, but over the whole holdout A
    explains far more. Credited sums over different rows do not rank one against the other; the
    holdout as a whole does."""
    from impactsim.diagnosis import effects

    monkeypatch.setitem(effects.SIGNATURE_ROWS, "A", frozenset({("cycle", "peak_trend")}))
    monkeypatch.setitem(effects.SIGNATURE_ROWS, "B", frozenset({("3c", "peak_torque"), ("3c", "impulse")}))
    flat = flat_at_the_sagged_mean()
    r = rank_candidates(sides["meas_sag"], sides["base"], {"A": sides["sag"], "B": flat},
                        diagnose=["d1"], holdout=["h1", "h2"], n_boot=200)
    t = r.table.set_index("effect")
    assert t.significant.all()
    assert t.loc["B", "delta_chi2_signature"] > t.loc["A", "delta_chi2_signature"]
    assert t.loc["A", "delta_chi2"] > t.loc["B", "delta_chi2"]
    assert r.verdict == "A" and list(r.table.effect) == ["A", "B"]


def test_a_tie_on_the_holdout_goes_to_the_candidate_the_fitting_bundles_support(sides, monkeypatch) -> None:
    """`A` and `B` predict the holdout bundles alike (two realisations of the measured sag), B a
    little better by chance, so the holdout alone puts B first and A within its margin. On the
    diagnose bundle B has constant peaks, its sag trend wrong, A the measured one: the verdict
    goes to A, and B, now second, stays flagged as within the margin."""
    from impactsim.diagnosis import effects

    rows = frozenset({("3c", "peak_torque"), ("cycle", "peak_trend")})
    monkeypatch.setitem(effects.SIGNATURE_ROWS, "A", rows)
    monkeypatch.setitem(effects.SIGNATURE_ROWS, "B", rows)
    flat, other = flat_at_the_sagged_mean(), side(0.5, 0.0, 450)
    a = sides["sag"]
    b = {"d1": flat["d1"], "h1": other["h1"], "h2": other["h2"]}
    r = rank_candidates(sides["meas_sag"], sides["base"], {"A": a, "B": b}, diagnose=["d1"],
                        holdout=["h1", "h2"], n_boot=200)
    t = r.table.set_index("effect")
    assert t.significant.all() and t.loc["B", "delta_chi2"] > t.loc["A", "delta_chi2"]
    assert r.verdict == "A" and list(r.table.effect) == ["A", "B"]
    assert t.loc["B", "within_margin"] and not t.loc["A", "within_margin"]
    assert t.loc["A", "evidence_all_bundles"] < t.loc["B", "evidence_all_bundles"]


def test_the_fitting_bundles_do_not_overrule_a_holdout_that_can_choose(sides, monkeypatch) -> None:
    """`B` fits the diagnose bundle (the measured sag there) but predicts the holdout with constant
    peaks, clearly worse than `A`: outside the margin the fitting bundles decide nothing."""
    from impactsim.diagnosis import effects

    rows = frozenset({("3c", "peak_torque"), ("cycle", "peak_trend")})
    monkeypatch.setitem(effects.SIGNATURE_ROWS, "A", rows)
    monkeypatch.setitem(effects.SIGNATURE_ROWS, "B", rows)
    flat = flat_at_the_sagged_mean()
    a = {"d1": flat["d1"], "h1": sides["sag"]["h1"], "h2": sides["sag"]["h2"]}
    b = {"d1": sides["sag"]["d1"], "h1": flat["h1"], "h2": flat["h2"]}
    r = rank_candidates(sides["meas_sag"], sides["base"], {"B": b, "A": a}, diagnose=["d1"],
                        holdout=["h1", "h2"], n_boot=200)
    t = r.table.set_index("effect")
    assert r.verdict == "A" and not t.loc["B", "within_margin"]
    assert t.evidence_all_bundles.isna().all()


def test_structure_left_on_the_calibrate_bundle_is_not_credited(sides) -> None:
    """The measurement rings after each pulse on every bundle, the base does not, and `d1` is
    the calibrate bundle: its ringing is more than 2 scatter units off after the calibration,
    i.e. structure. A torsion-mode fit that rings on every bundle explains that structure where
    it was found and is credited for it on the holdout; one whose fit leaves `d1` as the base
    has it, ringing only on the other bundles, is not credited on those rows (structure_rows),
    though its holdout is the same."""
    meas, ring, base = side(0.0, 25.0, 900), sides["ring"], sides["base"]
    kw = dict(diagnose=["d1"], holdout=["h1", "h2"], n_boot=100, calibrate=["d1"])
    whole = rank_candidates(meas, base, {"anvil_torsion_mode": ring}, **kw).table.iloc[0]
    elsewhere = {"d1": base["d1"], "h1": ring["h1"], "h2": ring["h2"]}
    r = rank_candidates(meas, base, {"anvil_torsion_mode": elsewhere}, **kw)
    part = r.table.iloc[0]
    assert whole.significant and whole.structure_rows == []
    assert part.delta_chi2 == pytest.approx(whole.delta_chi2)  # the same holdout
    assert part.structure_rows and set(part.structure_rows) <= {
        f"{s}/{f}" for s, f in effects.SIGNATURE_ROWS["anvil_torsion_mode"]}
    assert part.delta_chi2_signature < 0.5 * whole.delta_chi2_signature
    assert r.verdict == "none" and not part.significant
