"""What the base calibration leaves off on its own bundles is reported as structure, with the
key elements of the state it lies in and what the calibration fitted there."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from impactsim.diagnosis.base_calibration import BaseCalibrator
from impactsim.diagnosis.generator import generate_case
from impactsim.diagnosis.run import diagnose
from impactsim.diagnosis.structure import (
    Z_STRUCTURE,
    accounts,
    key_elements_by_state,
    structure_left,
    structure_sentence,
    unexplained,
)

STEPS = [{"step": "timing", "states": ["1", "5"], "fitted": ["motor.d_m"]},
         {"step": "contact", "states": ["3a", "3b", "3c"], "fitted": ["socket.k", "jaws.c"]}]


def test_only_calibrate_bundle_features_beyond_the_bound_are_left_largest_first() -> None:
    loc = pd.DataFrame([("hb_medium", "3c", "hf_energy", 3.9), ("hb_medium", "4", "undershoot", -2.5),
                        ("hb_medium", "3c", "rise_time", 1.9), ("hb_fast", "3c", "impulse", 6.0),
                        ("hb_medium", "cycle", "peak_trend", 2.1)],
                       columns=["bundle", "state", "feature", "z"])
    left = structure_left(loc, ["hb_medium"], STEPS, {"hb_medium": "bar"})
    assert [(x["state"], x["feature"]) for x in left] == [("3c", "hf_energy"), ("4", "undershoot"),
                                                          ("cycle", "peak_trend")]
    assert all(abs(x["z"]) > Z_STRUCTURE for x in left)
    assert left[0]["calibrated"] == ["jaws.c", "socket.k"]  # what was fitted for 3c
    assert left[1]["calibrated"] == []  # nothing was fitted for the recoil
    assert left[2]["calibrated"] == ["jaws.c", "motor.d_m", "socket.k"]  # a whole-run feature
    # the key elements of the state on that rig: the jaws in 3c, no bolt on the bar
    assert "WSP hammer jaws - anvil jaws" in left[0]["key_elements"]
    assert not any("thread" in k for k in left[0]["key_elements"])
    assert "WSP thread" in key_elements_by_state("bolted")["3c"]


def test_a_whole_run_row_is_named_by_what_it_shows() -> None:
    """A row of the whole run says what the base lacks there: the re-impacts are made in the
    recoil, re-acceleration and partial impact, whose key elements it names; the peaks'
    scatter is read against a base simulated without per-passage scatter."""
    loc = pd.DataFrame([("hb_medium", "cycle", "weak_per_cycle", 5.3),
                        ("hb_medium", "cycle", "peak_cv", 3.8)],
                       columns=["bundle", "state", "feature", "z"])
    left = structure_left(loc, ["hb_medium"], STEPS, {"hb_medium": "bar"})
    weak, cv = left
    recoil = set(key_elements_by_state("bar")["4"]) | set(key_elements_by_state("bar")["3b"])
    assert weak["key_elements"] and set(weak["key_elements"]) >= recoil
    assert cv["key_elements"] == [] and "without per-passage scatter" in cv["reading"]
    words = structure_sentence(left)
    assert "partial re-impacts after the recoil" in words and "passage to the next" in words


def test_a_foreign_base_s_structure_is_named_after_its_calibration(tmp_path: Path) -> None:
    """A control case with a linear jaw contact, a current limit, cam friction and a soft drive
    train (generator.STRUCTURES["foreign"]): the base calibration cannot bring every feature
    of its calibrate bundle in, and the report says that this is structure."""
    case = generate_case(tmp_path / "c", None, seed=6000, duration_scale=0.45,
                         bundles=["hb_medium", "hb_slow"], structure="foreign")
    o = diagnose(case, tmp_path / "out", calibrator=BaseCalibrator(workers=2), fit=False,
                 progress=False)
    d = json.loads(o.json_path.read_text())
    left = d["baseline"]["calibration"]["structure"]
    assert left and all(x["bundle"] == "hb_medium" and abs(x["z"]) > Z_STRUCTURE for x in left)
    assert "structure the base model lacks" in o.html_path.read_text()


def test_a_candidate_accounts_for_structure_where_it_was_found() -> None:
    """Structure rows of the calibrate bundle (|z| > 2 after the calibration) a candidate's fit
    leaves are not its to claim: within 2, or at least half way to the measurement and no
    further off (a coarse fit overshoots), it accounts for them; a row it moves elsewhere
    only, or not at all, or that it has no value for, it leaves."""
    assert accounts(3.9, 1.2) and accounts(-20.9, 6.5) and accounts(-14.0, 7.1) and accounts(2.5, -1.9)
    assert not accounts(3.94, 3.93) and not accounts(-2.93, -2.06) and not accounts(3.0, -3.1)
    assert not accounts(4.0, float("nan"))
    rows = [("hb_medium", "3c", "hf_energy"), ("hb_medium", "4", "undershoot"),
            ("hb_slow", "4", "undershoot"), ("hb_medium", "3c", "rise_time")]
    before = pd.DataFrame([(*r, z) for r, z in zip(rows, (3.9, -2.5, 6.0, 1.9))],
                          columns=["bundle", "state", "feature", "z"])
    after = pd.DataFrame([(*r, z) for r, z in zip(rows, (3.8, -0.4, 6.0, 5.0))],
                         columns=["bundle", "state", "feature", "z"])
    # hb_slow is no calibrate bundle; the rise time was no structure, however far it moves
    assert unexplained(before, after, ["hb_medium"]) == {("3c", "hf_energy")}
    assert unexplained(before, after.iloc[1:], ["hb_medium"]) == {("3c", "hf_energy")}
    assert unexplained(before, before, ["hb_medium"]) == {("3c", "hf_energy"), ("4", "undershoot")}
    assert unexplained(before, after, []) == frozenset()
