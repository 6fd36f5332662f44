"""Identifiability: confidence intervals, correlations, undeterminable parameters named."""

from __future__ import annotations

import numpy as np
import pytest

from impactsim.calibration.execution import Runner
from impactsim.calibration.lsq import fit, identifiability, jacobian
from impactsim.calibration.problem import ParamSpec, Problem
from impactsim.calibration.reference import Target

from .fake_engine import FakeEngine

SPECS = {n: ParamSpec(start=1.0, min=0.1, max=10.0, step=0.02) for n in ("k", "m", "c")}


def _problem(names, targets):  # noqa: ANN001, ANN202
    return Problem(names, SPECS, targets, "medium", 0.1, [None])


def test_collinear_parameter_is_named_not_fitted():
    # peak ∝ sqrt(k m) c: with peak and width, (k, m) is determined, c is collinear with sqrt(k m)
    targets = [Target(name="peak_mean", value=150.0, sigma=1.0),
               Target(name="width_mean", value=3e-4, sigma=3e-6)]
    prob = _problem(["k", "m", "c"], targets)
    with Runner(FakeEngine(), scheduler="sync", progress=False) as r:
        ident = identifiability(prob, jacobian(prob, r, np.zeros(3)))
    # exactly one of the three is redundant; the undetermined direction involves c with k, m
    assert len(ident.undetermined) == 1 and len(ident.determined) == 2, ident.notes
    assert ident.singular_values[-1] < 1e-6 * ident.singular_values[0]
    assert any("·c" in n and "·k" in n and "·m" in n for n in ident.notes), ident.notes
    assert ident.ci95[ident.undetermined[0]] == (0.1, 10.0)  # no interval: the full range


def test_confidence_interval_covers_truth_and_shrinks_with_sigma():
    truth = {"k": 2.0, "m": 0.5}
    peak, width = 100 * (truth["k"] * truth["m"]) ** 0.5, 3e-4 * (truth["m"] / truth["k"]) ** 0.5
    widths = []
    for rel in (0.01, 0.04):
        targets = [Target(name="peak_mean", value=peak * (1 + rel), sigma=rel * peak),
                   Target(name="width_mean", value=width, sigma=rel * width)]
        prob = _problem(["k", "m"], targets)
        with Runner(FakeEngine(), scheduler="sync", progress=False) as r:
            f, sens = fit(prob, r, np.zeros(2), max_nfev=20)
        ident = identifiability(prob, sens)
        assert ident.determined == ["k", "m"]
        for n, v in truth.items():
            lo, hi = ident.ci95[n]
            assert lo < v < hi, (n, lo, v, hi)
        # log peak = (x_k + x_m)/2, log width = (x_m - x_k)/2: std of x_k = sqrt(2)·rel (linearised)
        assert ident.std_x["k"] == pytest.approx(np.sqrt(2) * rel, rel=0.15)
        # k and m are uncorrelated here because peak and width errors are independent and equal
        assert abs(ident.correlation[0][1]) < 0.2
        widths.append(ident.ci95["k"][1] - ident.ci95["k"][0])
    assert widths[0] < widths[1] / 3


def test_one_target_two_parameters_names_one():
    prob = _problem(["k", "m"], [Target(name="peak_mean", value=120.0, sigma=1.0)])
    with Runner(FakeEngine(), scheduler="sync", progress=False) as r:
        ident = identifiability(prob, jacobian(prob, r, np.zeros(2)))
    assert len(ident.determined) == 1 and len(ident.undetermined) == 1
    assert any("1 targets for 2 parameters" in n for n in ident.notes)
