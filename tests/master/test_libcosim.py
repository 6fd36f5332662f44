"""Our Jacobi against libcosim (Open Simulation Platform) on the same FMI 2 CS FMUs."""

from __future__ import annotations

import numpy as np
import pytest
from master_systems import two_mass

from impactsim.master import run

pytest.importorskip("libcosimpy")

from impactsim.master.libcosim_runner import run_libcosim  # noqa: E402


def test_jacobi_matches_libcosim(fmus) -> None:
    spec = two_mass(fmus, "jacobi", step=1e-3, exchange="after_step", extrapolation=0)
    ref = run_libcosim(spec)
    ours = run(spec)
    assert np.allclose(ref.time, ours.time, atol=1e-12, rtol=0)
    for sig in ("a.phi", "b.phi", "a.port_tau"):
        assert np.max(np.abs(ref[sig] - ours[sig])) < 1e-12 * max(1.0, np.max(np.abs(ref[sig])))
    # our default exchange makes feedthrough outputs consistent: an O(h) different result
    consistent = run(two_mass(fmus, "jacobi", step=1e-3, extrapolation=0))
    diff = np.max(np.abs(consistent["b.phi"] - ref["b.phi"]))
    assert 1e-5 < diff < 2e-2
