"""Ranking and significance rule on synthetic feature tables: a known effect gets the verdict,
a control gets none; the fit interface recovers a known parameter through `simulate`."""

from __future__ import annotations

import numpy as np
import pytest

from impactsim.diagnosis.effects import EFFECTS, Effect, fit_effect, rank_candidates
from impactsim.diagnosis.features import compute_features
from impactsim.diagnosis.segmentation import segment
from impactsim.measurement.bundle import BundleMeta

from .synth import train

FS = 50000.0
BUNDLES = {"d1": 0.025, "h1": 0.03, "h2": 0.02}  # impact interval per bundle (speed level)


def sag_peaks(n: int, interval: float, sag: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return 200.0 * (1 - sag * np.arange(n) * interval) + 8.0 * rng.standard_normal(n)


def side(sag: float, ring: float, seed: int) -> dict:
    out = {}
    for i, (b, dt) in enumerate(BUNDLES.items()):
        n = int(0.4 / dt)
        t, sig = train(n=n, interval=dt, fs=FS, peaks=sag_peaks(n, dt, sag, seed + i), ring=ring)
        sig["torque_Nm"] = sig["torque_Nm"] + np.random.default_rng(seed + 10 + i).normal(0, 1.5, t.size)
        out[b] = compute_features(segment(t, sig, "hopkinson_bar"), FS, seed=seed)
    return out


@pytest.fixture(scope="module")
def sides() -> dict:
    return {"meas_sag": side(0.5, 0.0, 100), "meas_plain": side(0.0, 0.0, 200), "base": side(0.0, 0.0, 300),
            "sag": side(0.5, 0.0, 400), "ring": side(0.0, 25.0, 500), "tiny": side(0.02, 0.0, 600)}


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


def test_fit_recovers_a_known_parameter() -> None:
    """`simulate` stands in for the calibrated engine: peak sag proportional to a parameter."""
    n = 16
    t, sig = train(n=n, interval=0.025, fs=FS, peaks=sag_peaks(n, 0.025, 0.5, 100))
    sig["torque_Nm"] = sig["torque_Nm"] + np.random.default_rng(110).normal(0, 1.5, t.size)
    meas = {"d1": compute_features(segment(t, sig, "hopkinson_bar"), FS)}
    meta = BundleMeta(format="impact-measurement/1", rig="hopkinson_bar", speed="medium",
                      sample_rate_hz=FS, filter=None)
    calls = []

    def simulate(params):
        calls.append(dict(params))
        sag = params["motor.sag_V_per_kJ"] / 100.0 if params.get("motor.battery_sag") else 0.0
        n = 16
        t, sig = train(n=n, interval=0.025, fs=FS, peaks=sag_peaks(n, 0.025, sag, 7))
        sig["torque_Nm"] = sig["torque_Nm"] + np.random.default_rng(8).normal(0, 1.5, t.size)
        return {"d1": (t, sig)}

    eff = Effect("battery_sag", "C motor / battery", "motor.battery_sag",
                 {"motor.sag_V_per_kJ": (20.0, 0.0, 150.0)}, ("hopkinson_bar",))
    base = fit_effect(None, simulate, meas, {"d1": meta}, ["d1"], {})
    res = fit_effect(eff, simulate, meas, {"d1": meta}, ["d1"], {}, max_evaluations=25)
    assert res.parameters["motor.sag_V_per_kJ"] == pytest.approx(50.0, abs=12.0)
    assert res.gap_fit < 0.5 * base.gap_fit
    assert all(c.get("motor.battery_sag") == 1.0 for c in calls[1:]) and len(calls) <= 26


def test_fit_survives_failing_corners_and_reports_total_failure() -> None:
    n = 16
    t, sig = train(n=n, interval=0.025, fs=FS, peaks=sag_peaks(n, 0.025, 0.5, 100))
    meas = {"d1": compute_features(segment(t, sig, "hopkinson_bar"), FS)}
    meta = BundleMeta(format="impact-measurement/1", rig="hopkinson_bar", speed="medium",
                      sample_rate_hz=FS, filter=None)
    eff = Effect("battery_sag", "C motor / battery", "motor.battery_sag",
                 {"motor.sag_V_per_kJ": (20.0, 0.0, 150.0)}, ("hopkinson_bar",))

    def simulate(params):
        if params["motor.sag_V_per_kJ"] > 60.0:  # the model cannot run there
            raise RuntimeError("fmi2DoStep failed")
        sag = params["motor.sag_V_per_kJ"] / 100
        tt, s = train(n=n, interval=0.025, fs=FS, peaks=sag_peaks(n, 0.025, sag, 7))
        return {"d1": (tt, s)}

    res = fit_effect(eff, simulate, meas, {"d1": meta}, ["d1"], {}, max_evaluations=12)
    assert 0.0 <= res.parameters["motor.sag_V_per_kJ"] <= 60.0 and np.isfinite(res.gap_fit)

    def broken(params):
        raise RuntimeError("fmi2ExitInitializationMode failed")

    with pytest.raises(ValueError, match="every fit evaluation failed.*ExitInitialization"):
        fit_effect(eff, broken, meas, {"d1": meta}, ["d1"], {}, max_evaluations=4)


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


def test_control_refits_declared_base_parameters_in_log_scale() -> None:
    """The control (effect None + refit) recovers a base parameter two decades from its start;
    a candidate fitted with the same refit gets both its own and the base parameter."""
    from impactsim.diagnosis.effects import CONTROL, refit_space

    space = refit_space({"bolted_joint"}, {"socket.k": 8000.0}, {"boltHead.J": 1e-4})
    assert space == {"bolted_joint:boltHead.J": (1e-4, 3e-5, 1e-3),
                     "bolted_joint:socket.k": (8000.0, 3e3, 1e5)}
    assert refit_space({"hopkinson_bar"}, {}, {}) == {}
    n = 16
    meta = BundleMeta(format="impact-measurement/1", rig="hopkinson_bar", speed="medium",
                      sample_rate_hz=FS, filter=None)

    def run(scale: float, sag: float):
        t, sig = train(n=n, interval=0.025, fs=FS, peaks=sag_peaks(n, 0.025, sag, 7) * scale)
        sig["torque_Nm"] = sig["torque_Nm"] + np.random.default_rng(8).normal(0, 1.5, t.size)
        return t, sig

    meas = {"d1": compute_features(segment(*run(1.3, 0.5), "hopkinson_bar"), FS)}

    def simulate(params):  # peak level set by a base parameter (k / 1e4), sag by the effect
        sag = params["motor.sag_V_per_kJ"] / 100.0 if params.get("motor.battery_sag") else 0.0
        return {"d1": run(params.get("r:k", 1e4) / 1e4, sag)}

    refit = {"r:k": (1e4, 1e3, 1e5)}
    ctl = fit_effect(None, simulate, meas, {"d1": meta}, ["d1"], {}, refit=refit, max_evaluations=30)
    # without the sag the best level is the sagged train's mean peak, 1.3 (1 - 0.5 x 7.5 x 0.025)
    assert ctl.effect == CONTROL and ctl.parameters["r:k"] == pytest.approx(1.3e4 * 0.90625, rel=0.03)
    eff = Effect("battery_sag", "C motor / battery", "motor.battery_sag",
                 {"motor.sag_V_per_kJ": (20.0, 0.0, 150.0)}, ("hopkinson_bar",))
    res = fit_effect(eff, simulate, meas, {"d1": meta}, ["d1"], {}, max_evaluations=40,
                     refit={"r:k": (ctl.parameters["r:k"], 1e3, 1e5)})
    assert set(res.parameters) == {"motor.sag_V_per_kJ", "r:k"} and res.gap_fit < 0.7 * ctl.gap_fit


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


def test_a_small_magnitude_is_found_with_a_small_budget() -> None:
    """A magnitude ranging from 0 to 12x its true value is searched on a square-root scale: with
    the five grid points alone the fit lands near the truth (a linear grid's first non-zero point,
    37.5, is three times it). The measurement is the simulation at the truth, its minimum."""
    n = 16
    meta = BundleMeta(format="impact-measurement/1", rig="hopkinson_bar", speed="medium",
                      sample_rate_hz=FS, filter=None)

    def simulate(params):
        sag = params["motor.sag_V_per_kJ"] / 100.0 if params.get("motor.battery_sag") else 0.0
        tt, s = train(n=n, interval=0.025, fs=FS, peaks=sag_peaks(n, 0.025, sag, 7))
        s["torque_Nm"] = s["torque_Nm"] + np.random.default_rng(8).normal(0, 1.5, tt.size)
        return {"d1": (tt, s)}

    truth = {"motor.battery_sag": 1.0, "motor.sag_V_per_kJ": 12.0}
    meas = {"d1": compute_features(segment(*simulate(truth)["d1"], "hopkinson_bar"), FS)}
    eff = Effect("battery_sag", "C motor / battery", "motor.battery_sag",
                 {"motor.sag_V_per_kJ": (20.0, 0.0, 150.0)}, ("hopkinson_bar",))
    res = fit_effect(eff, simulate, meas, {"d1": meta}, ["d1"], {}, max_evaluations=5)
    assert res.parameters["motor.sag_V_per_kJ"] == pytest.approx(12.0, abs=3.0)
    assert res.evaluations <= 5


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
    flat = {}
    for i, (b, dt) in enumerate(BUNDLES.items()):
        n = int(0.4 / dt)
        peaks = 200.0 * (1 - 0.5 * 0.5 * n * dt) + 8.0 * np.random.default_rng(700 + i).standard_normal(n)
        t, sig = train(n=n, interval=dt, fs=FS, peaks=peaks)
        sig["torque_Nm"] = sig["torque_Nm"] + np.random.default_rng(710 + i).normal(0, 1.5, t.size)
        flat[b] = compute_features(segment(t, sig, "hopkinson_bar"), FS, seed=700)
    r = rank_candidates(sides["meas_sag"], sides["base"], {"A": sides["sag"], "B": flat},
                        diagnose=["d1"], holdout=["h1", "h2"], n_boot=200)
    t = r.table.set_index("effect")
    assert r.verdict == "A" and t.loc["B", "significant"]
    # each one's credited delta chi² on its own rows: a tie by the paired bootstrap
    assert np.quantile(r.boot["A"] - r.boot["B"], 0.05) <= 0
    # ... but not on the same rows
    assert not t.loc["B", "within_margin"]


def test_a_calibrated_parameter_that_absorbed_the_effect_is_profiled() -> None:
    """The base calibration, which has no sag, matched the sagged train's mean peak with a lower
    peak level k (0.906 instead of 1). Held there, the sag that makes the trend right also lowers
    the mean further, and the fit settles on a compromise well below the truth; with k re-fitted
    at every sag value (profile) it finds the truth, sag and level both."""
    n = 16
    meta = BundleMeta(format="impact-measurement/1", rig="hopkinson_bar", speed="medium",
                      sample_rate_hz=FS, filter=None)

    def simulate(params):
        sag = params["motor.sag_V_per_kJ"] / 100.0 if params.get("motor.battery_sag") else 0.0
        t, sig = train(n=n, interval=0.025, fs=FS, peaks=sag_peaks(n, 0.025, sag, 7) * params["tool.k"] / 1e4)
        sig["torque_Nm"] = sig["torque_Nm"] + np.random.default_rng(8).normal(0, 1.5, t.size)
        return {"d1": (t, sig)}

    truth = {"motor.battery_sag": 1.0, "motor.sag_V_per_kJ": 50.0, "tool.k": 1e4}
    meas = {"d1": compute_features(segment(*simulate(truth)["d1"], "hopkinson_bar"), FS)}
    calibrated = {"tool.k": 0.90625e4}
    eff = Effect("battery_sag", "C motor / battery", "motor.battery_sag",
                 {"motor.sag_V_per_kJ": (20.0, 0.0, 150.0)}, ("hopkinson_bar",), "tool.k")
    held = fit_effect(eff, simulate, meas, {"d1": meta}, ["d1"], calibrated, max_evaluations=10)
    prof = fit_effect(eff, simulate, meas, {"d1": meta}, ["d1"], calibrated, max_evaluations=10,
                      profile=("tool.k", calibrated["tool.k"]))
    assert held.parameters["motor.sag_V_per_kJ"] < 35.0
    assert prof.parameters["motor.sag_V_per_kJ"] == pytest.approx(50.0, abs=8.0)
    assert prof.parameters["tool.k"] == pytest.approx(1e4, rel=0.04)
    assert prof.chi2_per_row < 0.5 * held.chi2_per_row

    # as in a diagnosis: k re-calibrated on the calibrate bundle (d1) with the sag on, the other
    # fitting bundle (d2, a faster tool) run once per search point with the k chosen there
    runs: list[tuple[str, ...]] = []

    def simulate2(params, bundles=None):
        bundles = tuple(bundles or ("d1", "d2"))
        runs.append(bundles)
        out = {}
        sag = params["motor.sag_V_per_kJ"] / 100.0 if params.get("motor.battery_sag") else 0.0
        for b, dt in (("d1", 0.025), ("d2", 0.02)):
            if b in bundles:
                peaks = sag_peaks(n, dt, sag, 7) * params["tool.k"] / 1e4
                t, sig = train(n=n, interval=dt, fs=FS, peaks=peaks)
                sig["torque_Nm"] = sig["torque_Nm"] + np.random.default_rng(8).normal(0, 1.5, t.size)
                out[b] = (t, sig)
        return out

    meas2 = {b: compute_features(segment(*simulate2(truth)[b], "hopkinson_bar"), FS) for b in ("d1", "d2")}
    runs.clear()
    two = fit_effect(eff, simulate2, meas2, {"d1": meta, "d2": meta}, ["d1", "d2"], calibrated,
                     max_evaluations=10, profile=("tool.k", calibrated["tool.k"]), profile_bundles=["d1"])
    assert two.parameters["motor.sag_V_per_kJ"] == pytest.approx(50.0, abs=8.0)
    assert two.parameters["tool.k"] == pytest.approx(1e4, rel=0.04)
    assert all(r in {("d1",), ("d2",)} for r in runs)
    assert runs.count(("d2",)) == two.evaluations and runs.count(("d1",)) >= 3 * two.evaluations
