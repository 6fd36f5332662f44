"""Slaves: rollback through FMU state, ME vs CS, FMI 2 vs FMI 3, failing FMUs."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
from master_systems import error_vs_exact, two_mass

from impactsim.master import CoSimulationError, run
from impactsim.master.fmu_slave import load_slave


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("kind", ["cs", "me"])
def test_rollback_restores_bit_identically(fmus, kind: str, fmi: int) -> None:
    s = load_slave("a", fmus[f"MassA{fmi}"], kind, {}, 0.0, 1.0)
    try:
        h = 1e-3
        t = 0.0

        def drive(n: int) -> list[np.ndarray]:
            nonlocal t
            out = []
            for _ in range(n):
                # inputs that depend on time only, so both passes see the same ones
                s.set_inputs(np.array([0.01 * np.sin(40 * t), 0.4 * np.cos(40 * t)]),
                             np.array([0.4 * np.cos(40 * t), -16 * np.sin(40 * t)]))
                s.do_step(t, h)
                t += h
                out.append(s.get_outputs().copy())
            return out

        drive(5)
        t_saved = t
        state = s.get_state()
        first = drive(20)
        for _ in range(3):
            s.set_state(state)
            t = t_saved
            again = drive(20)
            assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
        s.free_state(state)
        assert not np.array_equal(first[0], first[-1])  # the steps did something
    finally:
        s.close()


def test_adaptive_run_is_reproducible(fmus) -> None:
    """Rejected steps roll back: two runs must agree bit for bit."""
    spec = two_mass(fmus, "adaptive", step=5e-3, rtol=1e-5, stop_time=0.3)
    a, b = run(spec), run(spec)
    assert a.rejected_steps > 0
    assert np.array_equal(a.time, b.time) and np.array_equal(a["a.port_tau"], b["a.port_tau"])


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss_seidel"])
def test_model_exchange_and_co_simulation_agree(fmus, algorithm: str) -> None:
    cs = run(two_mass(fmus, algorithm, step=1e-3, stop_time=0.5, extrapolation=1))
    me = run(two_mass(fmus, algorithm, step=1e-3, stop_time=0.5, extrapolation=1,
                      kinds={"a": "me", "b": "me"}, solver_rtol=1e-10, solver_atol=1e-12))
    mixed = run(two_mass(fmus, algorithm, step=1e-3, stop_time=0.5, extrapolation=1,
                         kinds={"b": "me"}))
    # both solve the same coupled problem; only the FMU-internal solvers differ (rtol 1e-8)
    for sig in ("a.phi", "b.phi", "a.port_tau"):
        scale = np.max(np.abs(cs[sig]))
        assert np.max(np.abs(cs[sig] - me[sig])) < 1e-6 * scale
        assert np.max(np.abs(cs[sig] - mixed[sig])) < 1e-6 * scale
    assert error_vs_exact(me) < 1e-4


def test_fmi2_and_fmi3_agree(fmus) -> None:
    # FMI 3 CS has no input derivatives: compare with inputs held
    r2 = run(two_mass(fmus, "jacobi", fmi=2, step=1e-3, stop_time=0.5, extrapolation=0))
    r3 = run(two_mass(fmus, "jacobi", fmi=3, step=1e-3, stop_time=0.5, extrapolation=0))
    assert np.max(np.abs(r2["b.phi"] - r3["b.phi"])) < 1e-12


@pytest.mark.parametrize("algorithm,kind", [("jacobi", "cs"), ("gauss_seidel", "me"),
                                            ("adaptive", "cs"), ("strong", "cs")])
def test_failing_fmu_stops_with_a_clear_message(fmus, algorithm: str, kind: str) -> None:
    spec = two_mass(fmus, algorithm, b="MassBFailing", step=1e-3, kinds={"b": kind})
    t0 = time.perf_counter()
    with pytest.raises(CoSimulationError) as info:
        run(spec)
    err = info.value
    assert err.fmu == "b" and err.variable == "phi"
    assert 0.29 < err.time < 0.31  # sqrt(t_fail - time) with t_fail = 0.3
    assert "FMU 'b'" in str(err) and "'phi'" in str(err) and "nan" in str(err).lower()
    assert time.perf_counter() - t0 < 30


def test_failing_fmu_does_not_hang(fmus) -> None:
    """In a separate process with a timeout, so a hang fails the test instead of the suite."""
    code = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(__import__('pathlib').Path(__file__).parent)!r})
        from pathlib import Path
        from master_systems import two_mass
        from impactsim.master import CoSimulationError, run
        fmus = {{k: Path(v) for k, v in {dict((k, str(v)) for k, v in fmus.items())!r}.items()}}
        try:
            run(two_mass(fmus, "adaptive", b="MassBFailing", step=1e-3, kinds={{"b": "me"}}))
        except CoSimulationError as e:
            print("OK", e)
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60)
    assert proc.stdout.startswith("OK"), proc.stdout + proc.stderr


def test_unknown_variable_in_connection_is_reported(fmus) -> None:
    spec = two_mass(fmus, "jacobi", step=1e-3)
    spec.connections[0] = spec.connections[0].model_copy(update={"src_var": "nope"})
    with pytest.raises(CoSimulationError, match="'nope' is not an output"):
        run(spec)


@pytest.mark.parametrize("kind", ["cs", "me"])
def test_solver_failure_names_fmu_time_and_cause(fmus, kind: str) -> None:
    """A parameter that makes the model blow up (negative inertia: exponential growth at
    ~7e4 1/s) ends in an FMU solver error (CS: step size underflow on Inf derivatives; ME: the
    master's check of the derivatives), reported with the FMU, the time and the FMU's log."""
    spec = two_mass(fmus, "adaptive", step=1e-3, kinds={"b": kind}).model_copy(
        update={"parameters": {"b": {"J": -1e-8}}})
    with pytest.raises(CoSimulationError) as info:
        run(spec)
    err = info.value
    assert err.fmu == "b" and err.time is not None and 0.0 < err.time < 0.02
    msg = str(err).lower()
    assert "fmu 'b'" in msg and ("inf" in msg or "nan" in msg)
    if kind == "me":
        assert err.variable == "x"
