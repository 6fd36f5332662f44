"""Fitting a candidate through `simulate`: the fit recovers a known parameter, survives corners
the model cannot run, re-fits declared base parameters, finds small magnitudes with a small
budget and follows a calibrated parameter that absorbed the effect (profile)."""

from __future__ import annotations

import numpy as np
import pytest

from impactsim.diagnosis.effects import Effect
from impactsim.diagnosis.features import compute_features
from impactsim.diagnosis.fit import fit_effect
from impactsim.diagnosis.segmentation import segment
from impactsim.measurement.bundle import BundleMeta

from .sides import FS, sag_peaks
from .synth import train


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


def _levelled_sag():
    """A 16-impact train whose peaks sag (battery_sag) and scale with a level tool.k, the truth
    sag 50 with level 1e4 as the measurement, and the sag effect profiling tool.k."""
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
    eff = Effect("battery_sag", "C motor / battery", "motor.battery_sag",
                 {"motor.sag_V_per_kJ": (20.0, 0.0, 150.0)}, ("hopkinson_bar",), ("tool.k",))
    return meta, simulate, truth, meas, eff


def test_a_calibrated_parameter_that_absorbed_the_effect_is_profiled() -> None:
    """The base calibration, which has no sag, matched the sagged train's mean peak with a lower
    peak level k (0.906 instead of 1). Held there, the sag that makes the trend right also lowers
    the mean further, and the fit settles on a compromise well below the truth; with k re-fitted
    at every sag value (profile) it finds the truth, sag and level both."""
    n = 16
    meta, simulate, truth, meas, eff = _levelled_sag()
    calibrated = {"tool.k": 0.90625e4}
    held = fit_effect(eff, simulate, meas, {"d1": meta}, ["d1"], calibrated, max_evaluations=10)
    prof = fit_effect(eff, simulate, meas, {"d1": meta}, ["d1"], calibrated, max_evaluations=10,
                      profile=("tool.k", calibrated["tool.k"]))
    assert held.parameters["motor.sag_V_per_kJ"] < 35.0
    assert prof.parameters["motor.sag_V_per_kJ"] == pytest.approx(50.0, abs=8.0)
    assert prof.parameters["tool.k"] == pytest.approx(1e4, rel=0.04)
    assert prof.chi2_per_row < 0.5 * held.chi2_per_row
    # the magnitude-0 point the ranking also judges it against: no sag, k re-calibrated to the
    # sagged train's mean peak
    assert held.reference is None and prof.reference["motor.sag_V_per_kJ"] == 0.0
    assert prof.reference["tool.k"] == pytest.approx(0.90625e4, rel=0.03) and prof.reference_features

    # as in a diagnosis: k re-calibrated on the calibrate bundle (d1) with the sag on, the other
    # fitting bundle (d2, a faster tool) run once per search point with the k chosen there; no
    # run is ever repeated
    runs: list[tuple[tuple[str, ...], tuple]] = []

    def simulate2(params, bundles=None):
        bundles = tuple(bundles or ("d1", "d2"))
        runs.append((bundles, tuple(sorted(params.items()))))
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
    on_d1 = [b for b, _ in runs].count(("d1",))
    with_d2 = [p for b, p in runs if "d2" in b]
    assert on_d1 >= 3 * two.evaluations and len(with_d2) == two.evaluations
    done = [(b, p) for bs, p in runs for b in bs]
    assert len(done) == len(set(done))


def test_the_profile_reaches_a_calibrated_value_almost_twice_off() -> None:
    """The calibration can bend a parameter far (motor.d_m 0.00058 against the true 0.0012 on
    the second benchmark set's sag case): the profile's grid spans the calibrated value x 1/2 to
    2, and the vertices of parabolas through its best points find the value between them (the
    peak level sets the chi² sharply: 10 % off at the nearest grid point is far off)."""
    meta, simulate, _, meas, eff = _levelled_sag()
    prof = fit_effect(eff, simulate, meas, {"d1": meta}, ["d1"], {"tool.k": 0.55e4}, max_evaluations=10,
                      profile=("tool.k", 0.55e4))
    assert prof.parameters["tool.k"] == pytest.approx(1e4, rel=0.04)
    assert prof.parameters["motor.sag_V_per_kJ"] == pytest.approx(50.0, abs=8.0)


def test_two_calibrated_parameters_are_profiled_one_after_the_other() -> None:
    """A clearance was absorbed into the socket stiffness on one benchmark case and into the jaw
    damping on another, so its fit profiles both. Here the calibration bent the peak level k
    (to 0.906, absorbing the sag) and the pulse width w (10 % wide): profiling k alone leaves the
    width off and the pulse-duration rows wrong; profiling k, then w, finds sag, k and w."""
    n = 16
    meta = BundleMeta(format="impact-measurement/1", rig="hopkinson_bar", speed="medium",
                      sample_rate_hz=FS, filter=None)

    def simulate(params):
        sag = params["motor.sag_V_per_kJ"] / 100.0 if params.get("motor.battery_sag") else 0.0
        t, sig = train(n=n, interval=0.025, fs=FS, dur=params["tool.w"],
                       peaks=sag_peaks(n, 0.025, sag, 7) * params["tool.k"] / 1e4)
        sig["torque_Nm"] = sig["torque_Nm"] + np.random.default_rng(8).normal(0, 1.5, t.size)
        return {"d1": (t, sig)}

    truth = {"motor.battery_sag": 1.0, "motor.sag_V_per_kJ": 50.0, "tool.k": 1e4, "tool.w": 3e-4}
    meas = {"d1": compute_features(segment(*simulate(truth)["d1"], "hopkinson_bar"), FS)}
    eff = Effect("battery_sag", "C motor / battery", "motor.battery_sag",
                 {"motor.sag_V_per_kJ": (20.0, 0.0, 150.0)}, ("hopkinson_bar",), ("tool.k", "tool.w"))
    calibrated = {"tool.k": 0.90625e4, "tool.w": 3.3e-4}
    one = fit_effect(eff, simulate, meas, {"d1": meta}, ["d1"], calibrated, max_evaluations=10,
                     profile=("tool.k", calibrated["tool.k"]))
    both = fit_effect(eff, simulate, meas, {"d1": meta}, ["d1"], calibrated, max_evaluations=10,
                      profile=[(k, calibrated[k]) for k in eff.profile])
    assert "tool.w" not in one.parameters
    assert both.parameters["tool.w"] == pytest.approx(3e-4, rel=0.05)
    assert both.parameters["tool.k"] == pytest.approx(1e4, rel=0.04)
    assert both.parameters["motor.sag_V_per_kJ"] == pytest.approx(50.0, abs=8.0)
    assert both.chi2_per_row < 0.5 * one.chi2_per_row
    assert set(both.reference) == {"motor.sag_V_per_kJ", "tool.k", "tool.w"}


def test_a_rig_own_value_of_a_profiled_parameter_moves_with_it() -> None:
    """A rig's re-fitted value of a calibrated parameter ("r:tool.k", as the bolted rig's socket
    stiffness) overrides the tool's value on that rig. It holds the rig's difference from the
    calibration, so when the profile re-calibrates tool.k with the sag on, it moves along;
    held at the control's value it would keep the absorbed level on that rig."""
    meta, simulate, truth, meas, eff = _levelled_sag()

    def on_rig(params):
        return simulate({**params, "tool.k": params.get("r:tool.k", params["tool.k"])})

    calibrated = {"tool.k": 0.90625e4}
    res = fit_effect(eff, on_rig, meas, {"d1": meta}, ["d1"], calibrated, max_evaluations=6,
                     refit={"r:tool.k": (0.90625e4, 1e3, 1e5)}, profile=("tool.k", calibrated["tool.k"]))
    assert res.parameters["r:tool.k"] == pytest.approx(res.parameters["tool.k"], rel=1e-6)
    assert res.parameters["r:tool.k"] == pytest.approx(1e4, rel=0.04)
    assert res.parameters["motor.sag_V_per_kJ"] == pytest.approx(50.0, abs=8.0)
