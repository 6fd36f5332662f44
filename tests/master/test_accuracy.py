"""Each algorithm against the exact solution of the linear two-mass oscillator, with tolerances
that follow the method's order."""

from __future__ import annotations

import numpy as np
import pytest
from master_systems import error_vs_exact, exact_two_mass, two_mass

from impactsim.master import run


def test_strong_coupling_is_exact_to_solver_tolerance(fmus) -> None:
    res = run(two_mass(fmus, "strong", step=1e-3, solver_rtol=1e-10, solver_atol=1e-12))
    assert res.time[-1] == pytest.approx(1.0)
    assert error_vs_exact(res) < 1e-8


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss_seidel"])
@pytest.mark.parametrize("order", [0, 1])
def test_fixed_step_converges_with_the_method_order(fmus, algorithm: str, order: int) -> None:
    errs = [error_vs_exact(run(two_mass(fmus, algorithm, step=h, extrapolation=order)))
            for h in (2e-3, 1e-3, 5e-4)]
    p = order + 1  # zero-order hold: first order; linear extrapolation: second order
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all(np.abs(ratios - 2.0**p) < 0.35 * 2.0**p), (errs, ratios)
    bound = 6e-3 if order == 0 else 1e-4  # at h = 1e-3, from an amplitude of 0.1
    assert errs[1] < bound


@pytest.mark.parametrize("order", [0, 1])
def test_gauss_seidel_no_worse_than_jacobi(fmus, order: int) -> None:
    ej = error_vs_exact(run(two_mass(fmus, "jacobi", step=1e-3, extrapolation=order)))
    eg = error_vs_exact(run(two_mass(fmus, "gauss_seidel", step=1e-3, extrapolation=order)))
    assert eg <= ej


@pytest.mark.parametrize("order,estimate", [(0, "doubling"), (1, "doubling"),
                                            (1, "prediction")])
def test_adaptive_error_shrinks_with_tolerance(fmus, order: int, estimate: str) -> None:
    coarse = run(two_mass(fmus, "adaptive", step=1e-3, rtol=1e-4, extrapolation=order,
                          error_estimate=estimate))
    fine = run(two_mass(fmus, "adaptive", step=1e-3, rtol=1e-5, extrapolation=order,
                        error_estimate=estimate))
    e_coarse, e_fine = error_vs_exact(coarse), error_vs_exact(fine)
    assert e_fine < 0.6 * e_coarse
    assert e_fine < (2e-3 if order == 0 else 1e-4)
    assert np.all(fine.error_estimates <= 1.0 + 1e-12)
    assert fine.macro_steps > coarse.macro_steps
    # accepted steps tile the interval exactly
    assert fine.step_sizes.sum() == pytest.approx(1.0, rel=1e-12)


def test_adaptive_step_follows_the_dynamics(fmus) -> None:
    """The oscillation decays (coupling damper): steps must grow as the signals shrink."""
    res = run(two_mass(fmus, "adaptive", step=1e-3, rtol=1e-4, stop_time=8.0, atol=1e-6,
                       error_estimate="doubling", h_max=1e-2, extrapolation=0))
    h = res.step_sizes
    assert np.median(h[-50:]) > 3 * np.median(h[:50])
    x = exact_two_mass(res.time[-1:])
    assert abs(res["b.phi"][-1] - x[0, 2]) < 2e-3
