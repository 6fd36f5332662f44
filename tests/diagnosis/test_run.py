"""The diagnose command end to end where it needs no simulation: the example cases against each
other (reference mode), and partial reports where a step cannot be done (bad input stops the
run before it starts: test_inputs.py)."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest

from impactsim.diagnosis.run import diagnose


def test_reference_mode_locates_the_bolted_joint(tmp_path: Path, examples: Path) -> None:
    """ex_stribeck differs from ex_none by a Stribeck thread friction that acts on the bolted joint
    only (and by seeds): its bolted-joint bundles must carry the larger gap."""
    cases = {}
    for src in ("ex_stribeck", "ex_none"):  # three of the five bundles keep the test quick
        cases[src] = tmp_path / src
        for b in ("hb_medium", "bj_medium", "bj_fast"):
            shutil.copytree(examples / src / b, cases[src] / b)
        (cases[src] / "case.yaml").write_text("format: impact-diagnosis-case/2\ncalibrate: [hb_medium]\n"
                                              "diagnose: [bj_medium]\nholdout: [bj_fast]\n")
    o = diagnose(cases["ex_stribeck"], tmp_path / "out", reference=cases["ex_none"], progress=False)
    d = json.loads(o.json_path.read_text())
    assert d["case"] == "ex_stribeck" and d["status"] == "partial" and d["verdict"] == "none"
    loc = d["localization"]
    by_bundle = {}
    for e in loc:
        by_bundle.setdefault(e["bundle"], []).append(e["z"] ** 2)
    rms = {b: (sum(v) / len(v)) ** 0.5 for b, v in by_bundle.items()}
    assert min(rms["bj_medium"], rms["bj_fast"]) > 2 * rms["hb_medium"]
    assert (tmp_path / "out" / "report.html").stat().st_size > 50_000
    assert (tmp_path / "out" / "heatmap.png").exists()


def small_case(tmp_path: Path, examples: Path) -> Path:
    """Two bundles of ex_none: enough for a case, quick to read."""
    case = tmp_path / "case"
    for b in ("hb_medium", "bj_fast"):
        shutil.copytree(examples / "ex_none" / b, case / b)
    (case / "case.yaml").write_text("format: impact-diagnosis-case/2\ncalibrate: [hb_medium]\n"
                                    "diagnose: []\nholdout: [bj_fast]\n")
    return case


def test_bundle_without_preload_is_reported(tmp_path: Path, examples: Path) -> None:
    case = small_case(tmp_path, examples)
    csv = case / "bj_fast" / "signals.csv"
    lines = csv.read_text().splitlines()
    csv.write_text("\n".join(",".join(line.split(",")[:2]) for line in lines) + "\n")
    meta = case / "bj_fast" / "meta.yaml"  # a record without preload, declared as such
    meta.write_text("".join(line for line in meta.read_text().splitlines(keepends=True)
                            if "preload_N" not in line and "thread_torque_Nm" not in line))
    o = diagnose(case, tmp_path / "out", simulator_factory=None, progress=False)
    assert any("bj_fast" in m and "preload_N" in m for m in o.missing)
    assert any("no simulator" in m for m in o.missing)


def fake_engine(params, bundles=None):
    """Stands in for the FMU simulator: the anvil torsion mode adds ringing after each pulse
    (amplitude proportional to anvil.k_t), battery sag makes the peaks fall over the run."""
    import zlib

    import numpy as np

    from impactsim.diagnosis.generator import LAYOUT

    from .synth import train

    ring = 30.0 * params.get("anvil.k_t", 3e4) / 3e4 if params.get("anvil.anvil_torsion_mode") else 0.0
    sag = params.get("motor.sag_V_per_kJ", 0.0) / 40.0 if params.get("motor.battery_sag") else 0.0
    out = {}
    for name, (rig, speed, _, _) in LAYOUT.items():
        if bundles is not None and name not in bundles:
            continue
        dt = {"slow": 0.03, "medium": 0.025, "fast": 0.02}[speed]
        n = 14
        rng = np.random.default_rng(zlib.crc32(f"{name} {ring:.3f} {sag:.4f}".encode()))
        peaks = 200.0 * (1 - sag * np.arange(n) * dt) + 10.0 * rng.standard_normal(n)
        if rig == "bolted_joint":
            # bolt-head inertia of the rig's structure: a lighter head, a higher thread pulse
            head = (1e-4 / params.get("bolted_joint:boltHead.J", 1e-4)) ** 0.5
            t, sig = train(n=n, interval=dt, fs=2e5, peaks=peaks, ring=ring, gain=2000.0,
                           thread=0.5 * peaks * head)
        else:
            t, sig = train(n=n, interval=dt, fs=2e5, peaks=peaks, ring=ring)
        out[name] = (t, sig)
    return out


def test_diagnose_end_to_end_finds_the_withheld_effect(tmp_path: Path) -> None:
    from impactsim.diagnosis.generator import generate_case

    case = generate_case(tmp_path / "case_anvil", "anvil_torsion_mode", seed=1, simulator=fake_engine,
                         bundles=["hb_medium", "hb_fast", "hb_slow"])
    o = diagnose(case, tmp_path / "out", simulator_factory=lambda c: fake_engine,
                 effects=["battery_sag", "anvil_torsion_mode"], max_evaluations=4, n_boot=100,
                 progress=False)
    d = json.loads(o.json_path.read_text())
    assert d["verdict"] == "anvil_torsion_mode"
    top = d["ranking"][0]
    assert top["reduction"] >= 0.5 and top["gap_holdout_after"] < top["gap_holdout_before"]
    assert d["localization"][0]["state"] in ("4", "3c")  # ringing: during/after the pulse
    # how far per feature: its totals are the ranking's gaps, and the ringing is where it shrinks
    far = d["how_far"]
    assert far["effect"] == "anvil_torsion_mode"
    for s in ("diagnose", "holdout"):
        assert far["total"][s]["gap_before"] == pytest.approx(top[f"gap_{s}_before"])
        assert far["total"][s]["gap_after"] == pytest.approx(top[f"gap_{s}_after"])
    worst = [r for r in far["per_feature"] if r["set"] == "holdout"][0]
    assert worst["state"] == "4" and worst["gap_after"] < 0.5 * worst["gap_before"]
    # drawn again: the fit's own point is the ranking's row (ranked alone, the same numbers), and
    # this simulator is smooth in its parameters, so a change of 2e-5 moves the reduction < 1e-3
    stab = d["stability"]
    assert stab["effect"] == "anvil_torsion_mode" and stab["of"] == 5
    assert stab["points"][0]["reduction"] == pytest.approx(top["reduction"], rel=1e-12)
    assert stab["significant_in"] == 5
    assert stab["reduction_range"][1] - stab["reduction_range"][0] < 1e-3
    html = o.html_path.read_text()
    assert html.count("data:image/png;base64,") >= 5 and "anvil_torsion_mode" in html


def test_failing_calibration_gives_a_partial_report(tmp_path: Path) -> None:
    from impactsim.diagnosis.generator import generate_case

    case = generate_case(tmp_path / "c", None, seed=2, simulator=fake_engine,
                         bundles=["hb_medium", "hb_slow"])

    def calibrator(case, simulate):
        raise RuntimeError("optimiser diverged at jaws.k = -1")

    o = diagnose(case, tmp_path / "out", simulator_factory=lambda c: fake_engine, calibrator=calibrator,
                 fit=False, progress=False)
    assert any("base calibration failed" in m and "jaws.k = -1" in m for m in o.missing)
    d = json.loads(o.json_path.read_text())
    assert d["status"] == "partial" and d["baseline"]["parameters"] == {} and d["localization"]


def test_candidates_are_judged_against_the_base_refit_control(tmp_path: Path) -> None:
    """A control case whose bolted rig has a lighter bolt head than the model: the control
    re-fits it, the ranking's "before" is the control, and no effect wins for the structure."""
    from impactsim.diagnosis.generator import generate_case

    case = generate_case(tmp_path / "c", None, seed=3, simulator=fake_engine,
                         parameters={"bolted_joint:boltHead.J": 4e-5},
                         bundles=["hb_medium", "bj_medium", "bj_fast"])
    o = diagnose(case, tmp_path / "out", simulator_factory=lambda c: fake_engine,
                 effects=["stribeck_thread", "battery_sag"], max_evaluations=10, n_boot=100, progress=False)
    d = json.loads(o.json_path.read_text())
    ctl = d["control"]
    assert ctl["parameters"]["bolted_joint:boltHead.J"] == pytest.approx(4e-5, rel=0.35)
    assert ctl["gap"]["holdout"] < 0.5 * d["baseline"]["gap"]["holdout"]
    assert all(r["gap_holdout_before"] == pytest.approx(ctl["gap"]["holdout"]) for r in d["ranking"])
    # the stand-in engine has no Stribeck friction: not identifiable, listed, not fitted
    blind = [r for r in d["ranking"] if not r["identifiable"]]
    assert [r["effect"] for r in blind] == ["stribeck_thread"] and blind[0]["parameters"] == {}
    assert all("bolted_joint:boltHead.J" in r["parameters"] for r in d["ranking"] if r["identifiable"])
    assert d["verdict"] == "none" and "relative to the control" in d["significance_rule"]
    assert "Judged against a control" in o.html_path.read_text()


def test_replicates_without_scatter_are_refused(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """K identical runs would cost K times for nothing: the command says what is missing."""
    from impactsim.cli import main

    assert main(["diagnose", str(tmp_path), "--out", str(tmp_path / "o"), "--replicates", "3"]) == 2
    assert "--jaw-scatter" in capsys.readouterr().err and not (tmp_path / "o").exists()


def test_a_candidate_is_not_credited_with_a_better_base_refit(tmp_path: Path,
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    """The control re-fits the bolt-head inertia with a small budget and stops at a grid point;
    a candidate that does nothing here (the stand-in engine has no hand) re-fits it with more
    evaluations and lands nearer the truth (3.6e-5 against 3e-5; truth 4e-5), which alone
    explained 641 of the holdout chi². The control takes that value too (a base-only point that
    fits the fitting bundles better), so the candidate explains nothing."""
    from impactsim.diagnosis import identifiability
    from impactsim.diagnosis.generator import generate_case
    from impactsim.diagnosis.identifiability import Identifiability

    case = generate_case(tmp_path / "c", None, seed=3, simulator=fake_engine,
                         parameters={"bolted_joint:boltHead.J": 4e-5},
                         bundles=["hb_medium", "bj_medium", "bj_fast"])
    # identifiability.py would not fit a candidate that cannot act (test_run's other cases): taken
    # as identifiable here, so that the control's share of the re-fit is what is tested
    monkeypatch.setattr(identifiability, "check",
                        lambda names, *a: {n: Identifiability(n, True, "", 1, {}) for n in names})
    o = diagnose(case, tmp_path / "out", simulator_factory=lambda c: fake_engine,
                 effects=["hand_reaction"], max_evaluations=4, n_boot=100, progress=False)
    d = json.loads(o.json_path.read_text())
    top = d["ranking"][0]
    j_ctl = d["control"]["parameters"]["bolted_joint:boltHead.J"]
    assert j_ctl == pytest.approx(top["parameters"]["bolted_joint:boltHead.J"]) and j_ctl > 3.1e-5
    assert top["delta_chi2"] == pytest.approx(0.0, abs=1e-6)
    assert top["reduction"] == pytest.approx(0.0, abs=1e-9)
    assert d["verdict"] == "none"


def test_an_interrupted_diagnosis_resumes_where_it_stopped(tmp_path: Path) -> None:
    """Interrupted in its second candidate fit, a diagnosis resumed with the same inputs fits
    only what was not finished and writes the same diagnosis.json as an uninterrupted run; with
    other inputs the checkpoint is refused, without `resume` it is discarded."""
    from impactsim.diagnosis.checkpoint import CheckpointError
    from impactsim.diagnosis.generator import generate_case

    case = generate_case(tmp_path / "c", "anvil_torsion_mode", seed=1, simulator=fake_engine,
                         bundles=["hb_medium", "hb_fast", "hb_slow"])
    flags = ("anvil.anvil_torsion_mode", "motor.battery_sag")
    state: dict = {"stop": False, "seen": [], "calls": {}}

    def engine(params, bundles=None):
        on = [f for f in flags if params.get(f)]
        if on:
            # a candidate's first run is its identifiability check (identifiability.py), its
            # second the first of its fit: `seen` is the order of the fits
            n = state["calls"][on[0]] = state["calls"].get(on[0], 0) + 1
            if n == 2 and on[0] not in state["seen"]:
                state["seen"].append(on[0])
            if state["stop"] and len(state["seen"]) > 1 and on == state["seen"][1:2]:
                raise KeyboardInterrupt  # Ctrl-C during the second candidate's fit
        return fake_engine(params, bundles)

    # without the redraw of the best candidate (stability.py): it simulates that candidate again
    # after its fit, finished or resumed, which is not what `seen` is to show here
    # in this process (scheduler sync): the engine's record of the fits is this test's state
    kw = dict(effects=["battery_sag", "anvil_torsion_mode"], max_evaluations=4, n_boot=100, progress=False,
              workers=1, scheduler="sync", simulator_factory=lambda c: engine, stability=False)
    full = diagnose(case, tmp_path / "full", **kw)
    assert not (tmp_path / "full" / "checkpoint").exists()
    first = state["seen"][0]
    state.update(stop=True, seen=[], calls={})
    with pytest.raises(KeyboardInterrupt):
        diagnose(case, tmp_path / "out", **kw)
    assert not (tmp_path / "out" / "diagnosis.json").exists()
    with pytest.raises(CheckpointError, match="different case, FMU, option"):
        diagnose(case, tmp_path / "out", resume=True, **{**kw, "max_evaluations": 5})
    state.update(stop=False, seen=[], calls={})
    o = diagnose(case, tmp_path / "out", resume=True, **kw)
    assert first not in state["seen"]  # the finished fit came from the checkpoint
    assert json.loads(o.json_path.read_text()) == json.loads(full.json_path.read_text())
    assert not (tmp_path / "out" / "checkpoint").exists()
    # a run that is not resumed starts afresh
    state.update(stop=True, seen=[], calls={})
    with pytest.raises(KeyboardInterrupt):
        diagnose(case, tmp_path / "out2", **kw)
    state.update(stop=False, seen=[], calls={})
    diagnose(case, tmp_path / "out2", **kw)
    assert first in state["seen"]


def test_the_fit_progress_counts_every_bundle_run(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """The candidate bar's count of bundle runs is the number of bundles the engine simulated
    after the base run (control and candidate fits, holdout predictions)."""
    from impactsim.diagnosis.generator import generate_case

    case = generate_case(tmp_path / "c", "anvil_torsion_mode", seed=1, simulator=fake_engine,
                         bundles=["hb_medium", "hb_fast", "hb_slow"])
    runs: list[int] = []

    def engine(params, bundles=None):
        out = fake_engine(params, bundles)
        runs.append(len(out))
        return out

    # stability=False: the redraw after the fits has a bar of its own (stability.py); in this
    # process (scheduler sync), where the bar counts the runs
    diagnose(case, tmp_path / "out", simulator_factory=lambda c: engine, effects=["battery_sag",
             "anvil_torsion_mode"], max_evaluations=4, n_boot=50, progress=True, workers=1,
             scheduler="sync", stability=False)
    err = capsys.readouterr().err
    shown = [int(n) for n in re.findall(r"(\d+) bundle runs", err)]
    assert "fitting anvil_torsion_mode" in err and "fitting battery_sag" in err
    assert shown and max(shown) == sum(runs[1:]) > 10  # runs[0]: the base simulation


def test_a_best_candidate_that_holds_in_one_redraw_only_is_not_the_verdict(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The anvil case of the first test, its redraws replaced by a record in which the anvil stays
    significant in 1 of 5 (a chaotic model's edge case): the verdict is none, the ranking keeps
    the anvil first with its share, and the report says why."""
    from impactsim.diagnosis import stability
    from impactsim.diagnosis.generator import generate_case

    case = generate_case(tmp_path / "case_anvil", "anvil_torsion_mode", seed=1, simulator=fake_engine,
                         bundles=["hb_medium", "hb_fast", "hb_slow"])
    points = [{"relative_change": d, "reduction": 0.5, "delta_chi2": 1.0, "delta_chi2_signature": 1.0,
               "delta_chi2_lower": 1.0, "significant": d == 0.0} for d in (0.0, 1e-5, -1e-5, 2e-5, -2e-5)]
    monkeypatch.setattr(stability, "_redraw", lambda name, *a: {
        "effect": name, "points": points, "significant_in": 1, "of": 5, "reduction_range": [0.5, 0.5],
        "delta_chi2_lower_range": [1.0, 1.0]})
    o = diagnose(case, tmp_path / "out", simulator_factory=lambda c: fake_engine,
                 effects=["battery_sag", "anvil_torsion_mode"], max_evaluations=4, n_boot=100, progress=False)
    d = json.loads(o.json_path.read_text())
    assert d["verdict"] == "none"
    top = d["ranking"][0]
    assert top["effect"] == "anvil_torsion_mode" and top["significant"] is True
    assert (top["significant_in"], top["of"]) == (1, 5)
    assert "only 1 of the 5 predictions" in o.html_path.read_text()
