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


def test_an_unrecorded_signal_is_named(fmus) -> None:
    with pytest.raises(CoSimulationError, match="h.nope"):
        run(hammer_socket(fmus, "adaptive", stop_time=0.01), local=LocalCheck("h.nope"))


def test_the_python_loop_certifies_the_same(fmus) -> None:
    spec = hammer_socket(fmus, "adaptive", stop_time=0.07)
    py = spec.model_copy(update={"settings": spec.settings.model_copy(update={"compiled": False})})
    a = run(spec, local=CHECK).info["local_certificate"]
    b = run(py, local=CHECK).info["local_certificate"]
    assert a["impacts"] == b["impacts"]
