"""The local certificate (master/certificate.py: each impact simulated again from the state kept
at its start, at the run's tolerance and at a tenth of it): before chaos has set in, the error it
certifies for an impact is the error two whole runs at those tolerances show at that impact, and
keeping the states leaves the run itself unchanged."""

from __future__ import annotations

import numpy as np
import pytest
from master_systems import hammer_socket

from impactsim.master import CoSimulationError, LocalCheck, run

SIG = "h.socket_tau"
CHECK = LocalCheck(SIG, threshold=100.0)


@pytest.mark.parametrize("rtol", [1e-3, 1e-4])
def test_the_first_impact_s_local_error_is_the_whole_run_s(fmus, rtol: float) -> None:
    spec = hammer_socket(fmus, "adaptive", stop_time=0.045, rtol=rtol)
    res = run(spec, local=CHECK)
    fine = run(hammer_socket(fmus, "adaptive", stop_time=0.045, rtol=rtol / 10))
    whole = res[SIG].max() - fine[SIG].max()  # one impact in 45 ms: no drift yet
    cert = res.info["local_certificate"]
    assert cert["n_impacts"] == 1
    local = cert["impacts"][0]["error"]
    assert np.sign(local) == np.sign(whole) and 0.5 < local / whole < 2.0
    # the replay at the run's own settings gives the run's peak (the controller's history aside)
    assert cert["max_rel_replay_difference"] < 10 * rtol * 1e-2


def test_keeping_states_leaves_the_run_bit_for_bit(fmus) -> None:
    spec = hammer_socket(fmus, "adaptive", stop_time=0.07)
    plain, checked = run(spec), run(spec, local=CHECK)
    np.testing.assert_array_equal(plain.time, checked.time)
    np.testing.assert_array_equal(plain[SIG], checked[SIG])
    assert checked.info["local_certificate"]["n_impacts"] == 2


def test_the_recorded_run_is_handed_over_before_the_impacts_are_run_again(fmus) -> None:
    """on_recorded gets the run as the Result holds it, once, while no window has run yet (the
    caller can start on it meanwhile); without a certificate it gets the same."""
    import time

    seen: list = []

    def take(t, sig) -> None:  # noqa: ANN001
        seen.append((time.perf_counter(), t.copy(), {k: v.copy() for k, v in sig.items()}))

    spec = hammer_socket(fmus, "adaptive", stop_time=0.07)
    t0 = time.perf_counter()
    res = run(spec, local=CHECK, on_recorded=take)
    t_end = time.perf_counter()
    assert len(seen) == 1
    at, t, sig = seen[0]
    np.testing.assert_array_equal(t, res.time)
    np.testing.assert_array_equal(sig[SIG], res[SIG])
    windows = res.info["local_certificate"]["wall_time"]
    assert t_end - at >= windows > 0 and at > t0  # handed over before the windows ran
    plain: list = []
    run(spec, on_recorded=lambda t, s: plain.append(t.copy()))
    np.testing.assert_array_equal(plain[0], res.time)


def test_an_unrecorded_signal_is_named(fmus) -> None:
    with pytest.raises(CoSimulationError, match="h.nope"):
        run(hammer_socket(fmus, "adaptive", stop_time=0.01), local=LocalCheck("h.nope"))


def test_the_python_loop_certifies_the_same(fmus) -> None:
    spec = hammer_socket(fmus, "adaptive", stop_time=0.07)
    py = spec.model_copy(update={"settings": spec.settings.model_copy(update={"compiled": False})})
    a = run(spec, local=CHECK).info["local_certificate"]
    b = run(py, local=CHECK).info["local_certificate"]
    assert a["impacts"] == b["impacts"]
