"""Identifiability first (identifiability.py): a candidate that moves a row where it should show
by more than the measured scatter and a redraw is identifiable; one whose change hides in the
scatter, or only matches what a redraw of the base moves, is not, with a reason that says so."""

from __future__ import annotations

import numpy as np
import pytest

from impactsim.diagnosis.features import compute_features
from impactsim.diagnosis.identifiability import THRESHOLD, check
from impactsim.diagnosis.pipeline import simulated_bundle
from impactsim.diagnosis.segmentation import segment
from impactsim.measurement.bundle import BundleMeta

from .sides import FS
from .synth import train

META = BundleMeta(format="impact-measurement/1", rig="hopkinson_bar", speed="medium", sample_rate_hz=FS,
                  filter=None)
N = 30


def _features(peaks: np.ndarray, interval: float = 0.025):
    t, sig = train(n=peaks.size, interval=interval, fs=FS, peaks=peaks)
    return compute_features(segment(t, sig, "hopkinson_bar"), FS, n_boot=0)


def _simulate(chaos: float):
    """The stand-in model: 200 N·m peaks with a cycle-to-cycle spread of 15 (one fixed sequence);
    the jaw edge contact lowers every peak by 40 N·m (2.7 scatters); a battery sag of the nominal
    20 V/kJ lowers them by 0.3 N·m (0.02 scatters); a base whose parameters are not the
    calibrated ones (a redraw) lies `chaos` N·m higher, as a chaotic model's redraw would."""
    def simulate(params, bundles=None):  # noqa: ANN001, ANN202
        peaks = 200.0 + 15.0 * np.random.default_rng(11).standard_normal(N)
        if params.get("socket.k") != 15000.0:
            peaks = peaks + chaos
        if params.get("jaws.jaw_edge_contact"):
            peaks = peaks - 40.0
        if params.get("motor.battery_sag"):
            peaks = peaks - 0.3
        t, sig = train(n=N, interval=0.025, fs=FS, peaks=peaks)
        return {"hb_medium": (t, sig)}
    return simulate


@pytest.mark.parametrize("chaos", [0.0, 2.0])
def test_a_change_beyond_the_scatter_is_identifiable_one_within_it_is_not(chaos: float) -> None:
    rng = np.random.default_rng(3)
    measured = {"hb_medium": _features(200.0 + 15.0 * rng.standard_normal(N))}
    simulate = _simulate(chaos)
    base_params = {"socket.k": 15000.0}
    base = {"hb_medium": _features_of(simulate(base_params))}
    out = check(["jaw_edge_contact", "battery_sag"], simulate, base_params, base, measured,
                {"hb_medium": META}, {"hb_medium": {}}, ["hb_medium"])
    edge, sag = out["jaw_edge_contact"], out["battery_sag"]
    assert edge.identifiable and edge.changed_rows >= 1 and edge.reason == ""
    assert edge.largest["shift"] > max(THRESHOLD, 2 * edge.largest["redraw_shift"])
    assert not sag.identifiable and sag.changed_rows == 0
    assert sag.largest["shift"] < THRESHOLD
    assert "changes no feature of these bundles" in sag.reason and "motor.sag_V_per_kJ 20" in sag.reason


def test_a_change_no_larger_than_a_redraw_is_not_identifiable() -> None:
    """A model whose redraw moves the mean peak by 30 N·m (2 scatters): the edge contact's 40 N·m
    is then within twice that, and not taken as evidence."""
    rng = np.random.default_rng(3)
    measured = {"hb_medium": _features(200.0 + 15.0 * rng.standard_normal(N))}
    simulate = _simulate(30.0)
    base_params = {"socket.k": 15000.0}
    base = {"hb_medium": _features_of(simulate(base_params))}
    rec = check(["jaw_edge_contact"], simulate, base_params, base, measured,
                {"hb_medium": META}, {"hb_medium": {}}, ["hb_medium"])["jaw_edge_contact"]
    assert rec.largest["shift"] > THRESHOLD  # beyond the scatter ...
    assert rec.largest["shift"] < 2 * rec.largest["redraw_shift"]  # ... but not beyond the redraw
    assert not rec.identifiable and "twice a redraw" in rec.reason


def _features_of(result: dict):
    """The base side as the diagnosis makes it: through the bundle's measurement chain."""
    return simulated_bundle(result["hb_medium"], META)[1]
