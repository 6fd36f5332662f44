"""Stiff short impacts: adaptive refinement and the coupling-error certificate against the
strong-coupling reference."""

from __future__ import annotations

import numpy as np
import pytest
from master_systems import HAMMER_CONNECTIONS, hammer_socket

from impactsim.master import PowerBond, certify, run
from impactsim.master.certificate import compare_peaks

SIG = "h.socket_tau"


@pytest.fixture(scope="module")
def reference(fmus):
    return run(hammer_socket(fmus, "strong", stop_time=0.07, output_interval=2e-6,
                             solver_rtol=1e-10))


def test_reference_has_short_stiff_impacts(reference) -> None:
    tau = reference[SIG]
    assert 150 < tau.max() < 300
    # each pulse lasts well under a millisecond
    dt = np.diff(reference.time)[0]
    on = np.flatnonzero(tau > 0)
    pulses = np.split(on, np.flatnonzero(np.diff(on) > 1) + 1)
    widths = [len(p) * dt for p in pulses if tau[p].max() > 100]
    assert len(widths) >= 2 and all(1e-4 < w < 5e-4 for w in widths)


def test_adaptive_refines_around_impacts(fmus, reference) -> None:
    res = run(hammer_socket(fmus, "adaptive", stop_time=0.07, step=1e-5, rtol=3e-4, h_max=5e-5,
                             extrapolation=0, error_estimate="doubling"))
    t_mid = np.cumsum(res.step_sizes) - 0.5 * res.step_sizes  # recorded: ends and midpoints
    in_contact = res.at(SIG, t_mid) > 1.0
    assert np.median(res.step_sizes[in_contact]) < 0.5 * np.median(res.step_sizes[~in_contact])
    peaks, unmatched = compare_peaks(res, reference, SIG, 100.0, 2e-3)
    assert unmatched == 0 and len(peaks) >= 2
    assert max(abs(p.error) / p.reference for p in peaks) < 0.05
    # the fixed step needs more macro steps than the adaptive one for a worse peak
    fixed = run(hammer_socket(fmus, "jacobi", stop_time=0.07, step=1e-5, extrapolation=0))
    pf, _ = compare_peaks(fixed, reference, SIG, 100.0, 2e-3)
    assert fixed.macro_steps > res.macro_steps
    assert max(abs(p.error) / p.reference for p in pf) > max(abs(p.error) / p.reference
                                                              for p in peaks)


def test_energy_residual_controls_the_step(fmus, reference) -> None:
    bond = PowerBond(effort=HAMMER_CONNECTIONS[0], flow=HAMMER_CONNECTIONS[2])
    loose, tight = (run(hammer_socket(fmus, "adaptive", stop_time=0.07, step=1e-5, rtol=rtol,
                                      h_max=5e-5, power_bonds=[bond], error_estimate="energy",
                                      extrapolation=0))
                    for rtol in (1e-2, 1e-3))
    label = "h.socket_tau -> s.drive_tau"
    assert tight.energy_residual[label] < 0.5 * loose.energy_residual[label]
    assert tight.macro_steps > loose.macro_steps
    for res in (loose, tight):
        peaks, unmatched = compare_peaks(res, reference, SIG, 100.0, 2e-3)
        assert unmatched == 0 and max(abs(p.error) / p.reference for p in peaks) < 0.2


def test_certificate_against_strong_coupling(fmus, reference) -> None:
    spec = hammer_socket(fmus, "jacobi", stop_time=0.07, step=1e-5, extrapolation=1)
    res = run(spec)
    cert = certify(spec, res, SIG, method="reference", threshold=100.0,
                   reference_interval=2e-6)
    assert cert.n_peaks >= 2 and cert.unmatched == 0
    direct, _ = compare_peaks(res, reference, SIG, 100.0, 2e-3)
    assert cert.max_abs_error == pytest.approx(max(abs(p.error) for p in direct), rel=0.05)
    assert cert.holds(0.05) and not cert.holds(1e-6)
    assert "strong-coupling" in cert.method
