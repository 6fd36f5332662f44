"""stability.py: the redraw's parameters and the report's words for it. The redraw itself, on a
smooth simulator and on the project's FMUs, is tested end to end (test_run.py, test_benchmark.py)."""

from __future__ import annotations

import pandas as pd
import pytest

from impactsim.diagnosis.stability import (
    first_that_holds,
    holds,
    perturbed,
    stability_sentence,
    verdict_stability,
)


def test_perturbation_scales_every_value_and_keeps_a_zero_magnitude() -> None:
    p = perturbed({"motor.sag_V_per_kJ": 15.9, "socket.b": 0.0, "bolted_joint:socket.k": 15000.0}, -2e-5)
    assert p["motor.sag_V_per_kJ"] == pytest.approx(15.9 * (1 - 2e-5), rel=1e-15)
    assert p["bolted_joint:socket.k"] == pytest.approx(14999.7, rel=1e-15)
    assert p["socket.b"] == 0.0  # off stays off: a redraw, not another effect


def test_record_counts_the_points_and_words_the_edge() -> None:
    # a prediction whose reduction falls steeply with the change, and a rule that needs 0.5
    def predict(params):
        return {"hold": params["x"]}

    def rank_one(f):
        red = 1.0 - 3e4 * abs(f["hold"] - 1.0)
        return pd.Series({"reduction": red, "delta_chi2": red, "delta_chi2_signature": red,
                          "delta_chi2_lower": red, "significant": red >= 0.5})

    stab = verdict_stability("battery_sag", {"x": 1.0}, predict, rank_one, {"hold": 1.0, "fit": 0.0})
    assert [p["relative_change"] for p in stab["points"]] == [0.0, 1e-5, -1e-5, 2e-5, -2e-5]
    assert [p["reduction"] for p in stab["points"]] == pytest.approx([1.0, 0.7, 0.7, 0.4, 0.4])
    assert stab["significant_in"] == 3 and stab["of"] == 5
    assert stab["reduction_range"] == pytest.approx([0.4, 1.0])
    words = stability_sentence(stab)
    assert "only 3 of the 5" in words and "0.40–1.00" in words and "not the verdict" in words
    assert not holds(stab)  # 3 of 5: two redraws flipped it
    assert holds({**stab, "significant_in": 4})  # one redraw may flip
    steady = {**stab, "significant_in": 5, "reduction_range": [0.621, 0.622]}
    assert "stays 0.62" in stability_sentence(steady) and "all 5" in stability_sentence(steady)
    assert holds(steady)


def _record(name: str, k: int) -> dict:
    return {"effect": name, "significant_in": k, "of": 5}


def test_the_first_significant_candidate_that_holds_is_the_verdict() -> None:
    """Ranking order a, b, c, d with b not significant: a fails its redraws (1 of 5), b is not
    tried, c holds (4 of 5), d is never drawn again."""
    shares = {"a": 1, "c": 4, "d": 5}
    tried: list[str] = []

    def redraw(name: str) -> dict:
        tried.append(name)
        return _record(name, shares[name])

    sig = {"a": True, "b": False, "c": True, "d": True}
    verdict, records = first_that_holds(["a", "b", "c", "d"], sig, redraw)
    assert verdict == "c" and tried == ["a", "c"]
    assert {n: r["significant_in"] for n, r in records.items()} == {"a": 1, "c": 4}


def test_no_significant_candidate_that_holds_gives_none() -> None:
    verdict, records = first_that_holds(["a", "b"], {"a": True, "b": True},
                                        lambda n: _record(n, 3))
    assert verdict == "none" and set(records) == {"a", "b"}
    verdict, records = first_that_holds(["a", "b"], {"a": False, "b": False},
                                        lambda n: _record(n, 5))
    assert verdict == "none" and records == {}


def test_a_candidate_that_could_not_be_drawn_again_rests_on_its_fit() -> None:
    verdict, records = first_that_holds(["a", "b"], {"a": True, "b": True}, lambda n: None)
    assert verdict == "a" and records == {"a": None}
