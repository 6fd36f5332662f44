"""diagnosis.json: every field of the spec is checked; the writer refuses a document that does
not follow it; the HTML is self-contained."""

from __future__ import annotations

import copy
import json
import re

import pandas as pd
import pytest

from impactsim.diagnosis.report import ReportError, build_document, validate, write_html, write_json

LOC = pd.DataFrame({"bundle": ["bj_medium", "hb_fast", "hb_fast"], "state": ["3c", "cycle", "4"],
                    "feature": ["peak_torque", "impact_interval", "hf_energy"],
                    "z": [4.2, -2.0, float("nan")]})
RANK = pd.DataFrame([
    {"effect": "thread_friction_preload", "key_element": "WSP thread", "parameters": {"bolt.tfp_rise": 0.2},
     "gap_diagnose_before": 3.4, "gap_diagnose_after": 1.0, "gap_holdout_before": 3.1,
     "gap_holdout_after": 1.1, "reduction": 1 - 1.1 / 3.1},
    {"effect": "battery_sag", "key_element": "C motor / battery", "parameters": {},
     "gap_diagnose_before": 3.4, "gap_diagnose_after": 3.3, "gap_holdout_before": 3.1,
     "gap_holdout_after": 3.2, "reduction": 1 - 3.2 / 3.1}])


def doc(verdict: str = "thread_friction_preload") -> dict:
    return build_document("ex", calibrated_on=["hb_medium"], parameters={"jaws.k": 4e10},
                          gaps={"calibrate": 0.8, "diagnose": 3.4, "holdout": float("nan")},
                          localization=LOC, ranking=RANK, verdict=verdict, rule="rule")


STAB = {"effect": "thread_friction_preload", "of": 2, "significant_in": 1,
        "points": [{"relative_change": 0.0, "reduction": 0.65, "significant": True},
                   {"relative_change": 1e-5, "reduction": 0.2, "significant": False}]}


BLIND = {"hand_reaction": {"effect": "hand_reaction", "identifiable": False, "changed_rows": 0,
                           "reason": "hand_reaction at housing.k_hand 15 changes no feature ...",
                           "largest": {"bundle": "hb_fast", "shift": 0.3}},
         "battery_sag": {"effect": "battery_sag", "identifiable": True, "changed_rows": 2, "reason": "",
                         "largest": {}}}


def test_a_candidate_not_identifiable_is_listed_with_its_reason_and_never_the_verdict() -> None:
    d = build_document("ex", calibrated_on=["hb_medium"], parameters={}, localization=LOC,
                       gaps={"calibrate": 0.8, "diagnose": 3.4, "holdout": 3.1}, ranking=RANK,
                       verdict="thread_friction_preload", rule="rule", identifiability=BLIND)
    validate(d)
    last = d["ranking"][-1]
    assert [r["effect"] for r in d["ranking"]] == ["thread_friction_preload", "battery_sag", "hand_reaction"]
    assert last["identifiable"] is False and last["reason"].startswith("hand_reaction at")
    assert last["parameters"] == {} and last["reduction"] == 0.0
    assert last["gap_holdout_after"] == last["gap_holdout_before"] == 3.1
    bad = copy.deepcopy(d)
    bad["ranking"] = [last]
    bad["verdict"] = "hand_reaction"
    with pytest.raises(ReportError, match="not identifiable is the verdict"):
        validate(bad)
    del bad["ranking"][0]["reason"]
    with pytest.raises(ReportError, match="without a reason"):
        validate(bad)


def test_stability_record_is_validated_and_kept() -> None:
    d = doc()
    d["stability"] = copy.deepcopy(STAB)
    validate(d)


def test_document_has_the_spec_fields(tmp_path) -> None:
    d = doc()
    validate(d)
    assert d["format"] == "impact-diagnosis/1" and d["case"] == "ex"
    assert d["baseline"] == {"calibrated_on": ["hb_medium"], "parameters": {"jaws.k": 4e10},
                             "gap": {"calibrate": 0.8, "diagnose": 3.4, "holdout": None}}
    assert [e["z"] for e in d["localization"]] == [4.2, -2.0]  # NaN rows are not localisations
    assert d["ranking"][0]["reduction"] == pytest.approx(0.6452, abs=1e-4)
    assert set(d["ranking"][0]) == {"effect", "key_element", "parameters", "gap_diagnose_before",
                                    "gap_diagnose_after", "gap_holdout_before", "gap_holdout_after",
                                    "reduction", "identifiable"}
    p = write_json(d, tmp_path / "diagnosis.json")
    assert json.loads(p.read_text()) == d and "NaN" not in p.read_text()


@pytest.mark.parametrize("mutate,msg", [
    (lambda d: d.update(format="impact-diagnosis/2"), "format"),
    (lambda d: d["baseline"].pop("gap"), "baseline.gap: missing"),
    (lambda d: d["localization"].reverse(), "not sorted by severity"),
    (lambda d: d["localization"][0].update(state="7"), "not a C&C² state"),
    (lambda d: d["ranking"][0].update(effect="gremlins"), "not in the effect vocabulary"),
    (lambda d: d["ranking"][0].update(key_element="CSS"), "key_element"),
    (lambda d: d["ranking"][0].update(reduction=0.9), "1 - gap_holdout_after"),
    (lambda d: d.update(verdict="battery_sag"), "not the best"),
    (lambda d: d.update(verdict="maybe"), "neither an effect name"),
    (lambda d: d.update(stability={**STAB, "effect": "battery_sag"}), "stability.effect"),
    (lambda d: d.update(stability={**STAB, "significant_in": 2}), "stability.significant_in"),
])
def test_validation_names_the_problem(tmp_path, mutate, msg) -> None:
    d = copy.deepcopy(doc())
    mutate(d)
    with pytest.raises(ReportError, match=msg):
        write_json(d, tmp_path / "diagnosis.json")
    assert not (tmp_path / "diagnosis.json").exists()


def test_none_verdict_and_html_is_self_contained(tmp_path) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1])
    fig.savefig(tmp_path / "f.png")
    d = doc("none")
    validate(d)
    h = write_html(tmp_path / "r.html", d, sections=[("S", "<p>x</p>")],
                   figures=[("F", tmp_path / "f.png", "caption")]).read_text()
    assert "data:image/png;base64," in h and "Verdict: <b>none</b>" in h
    assert not re.search(r'src="(?!data:)', h)  # nothing loaded from elsewhere
