"""Scatter sources of the hammer (motor torque ripple, per-passage jaw contact conditions,
per-passage guidance and ball-groove friction): defaults reproduce the base model bit-identically (see
test_effects.py), the sequences have the documented statistics, and they scatter the peaks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from impactsim.pulses import detect_pulses

from .fmu_runs import run_cs

PHASES = {"jaws.scatter_phase1": 0.4, "jaws.scatter_phase2": 2.5, "jaws.scatter_phase3": 4.1,
          "cam.scatter_phase1": 2.2, "cam.scatter_phase2": 0.9, "cam.scatter_phase3": 4.7,
          "spring.scatter_phase1": 1.3, "spring.scatter_phase2": 5.0, "spring.scatter_phase3": 3.3,
          "motor.ripple_phase1": 0.7, "motor.ripple_phase2": 2.0, "motor.ripple_phase3": 5.9}


def test_motor_ripple_has_the_set_relative_std(manifest_fmus: Path) -> None:
    """tau_m = tau_line (1 + ripple g(phi_rotor)); g is a sum of three harmonics of amplitude
    sqrt(2/3), so its mean square over the rotor angle is 1 for any phases."""
    out = ["motor.tau_m", "motor.w0", "motor.w_rel", "motor.g_ripple"]
    r = run_cs(manifest_fmus / "HammerOnBar.fmu", 0.1, out, {"motor.ripple": 0.1, **PHASES}, dt=2e-6)
    m = r["time"] > 0.02
    line = 1.2e-3 * (r["motor.w0"] - r["motor.w_rel"])
    rel = r["motor.tau_m"][m] / line[m] - 1
    assert np.allclose(rel, 0.1 * r["motor.g_ripple"][m], atol=1e-12)
    assert np.std(rel) == pytest.approx(0.1, rel=0.05)
    assert abs(np.mean(rel)) < 0.01


def test_jaw_contact_conditions_are_constant_within_a_passage_and_vary_between(
        manifest_fmus: Path) -> None:
    out = ["jaw_torque", "jaws.N_pass", "jaws.K_eff", "jaws.c_eff", "jaws.mu_eff", "jaws.K"]
    values = {"jaws.scatter_k": 0.1, "jaws.scatter_c": 0.2, "jaws.scatter_mu": 0.3, **PHASES}
    r = run_cs(manifest_fmus / "HammerOnBar.fmu", 0.3, out, values)
    contact = r["jaw_torque"] != 0
    per_pass = {}
    for n in np.unique(r["jaws.N_pass"][contact]):
        sel = contact & (r["jaws.N_pass"] == n)
        k = r["jaws.K_eff"][sel]
        assert np.ptp(k) == 0.0, f"stiffness changed during passage {n}"
        per_pass[n] = (k[0] / r["jaws.K"][0], r["jaws.c_eff"][sel][0] / 0.3, r["jaws.mu_eff"][sel][0] / 0.15)
    assert len(per_pass) >= 8
    log_factors = np.log(np.array(list(per_pass.values())))
    # the three properties share the passage sequence g, scaled by their own sigma
    assert np.allclose(log_factors[:, 1], 2 * log_factors[:, 0]) and np.allclose(log_factors[:, 2],
                                                                                 3 * log_factors[:, 0])
    assert 0.05 < np.std(log_factors[:, 0]) < 0.2


@pytest.mark.parametrize(("friction", "sigma"), [({"spring.mu_guide": 0.2}, "spring.scatter_mu"),
                                                ({"cam.mu_ball": 0.05}, "cam.scatter_mu")])
def test_friction_scatter_scatters_the_peaks(manifest_fmus: Path, friction: dict, sigma: str) -> None:
    """Medium speed with a mean guidance (ball) friction: its per-passage variation (log-normal
    sigma 0.3) raises the relative std of the peaks (two phase draws pooled) far above the
    deterministic model's, and other phase draws give other peak sequences."""
    fmu = manifest_fmus / "HammerOnBar.fmu"

    def peaks(values: dict) -> np.ndarray:
        r = run_cs(fmu, 0.5, ["measured_torque"], {**friction, **values})
        return detect_pulses(r["time"], r["measured_torque"], t_min=0.15)["peak"].to_numpy()

    steady = peaks({})
    a = peaks({sigma: 0.3, **PHASES})
    b = peaks({sigma: 0.3, **{k: v + 1.0 for k, v in PHASES.items()}})
    # pooled over the draws, as the Monte Carlo does (a single short draw may stay in a calm stretch)
    rel = [np.std(x) / np.mean(x) for x in (steady, np.concatenate([a, b]))]
    assert rel[0] < 0.05 and rel[1] > 2 * rel[0] + 0.03, rel
    n = min(len(a), len(b))
    assert not np.allclose(a[:n], b[:n], rtol=0.01)
