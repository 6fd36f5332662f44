"""The adaptive step control's stability guard (master/adaptive.py): between impacts the
monolithic reference leaves the socket untwisted (torque exactly 0); an unguarded adaptive
co-simulation settles at the coupling's stability limit, where the exchanged torque carries an
oscillation of period two macro steps; the guard keeps the step below that limit."""

from __future__ import annotations

import numpy as np
import pytest

from impactsim.config import load_system
from impactsim.master import run
from impactsim.master.adaptive import ALT_MIN, ALT_STEPS, CAP_RELAX, CAP_SHRINK, _StabilityCap


def _quiet_torque(guard: bool) -> tuple[float, int]:
    cs = load_system(joint="bar")
    st = cs.spec.settings.model_copy(update={"stability_guard": guard})
    res = run(cs.spec.model_copy(update={"stop_time": 0.3, "settings": st}))
    t, tau = res.time, res[cs.signals["socket_tau"]]
    quiet = (t > 0.1) & (np.abs(tau) < 0.05)  # between impacts, after the run-up
    return float(np.median(np.abs(tau[quiet]))), res.info["stability_caps"]


def test_the_guard_removes_the_coupling_oscillation_between_impacts() -> None:
    guarded, caps = _quiet_torque(True)
    unguarded, none = _quiet_torque(False)
    assert guarded < 1e-6 and caps > 0
    assert unguarded > 1e-4 and none == 0


def test_a_sign_change_at_every_step_caps_the_step_and_the_cap_relaxes() -> None:
    g = _StabilityCap()
    e = 2 * ALT_MIN
    for i in range(ALT_STEPS - 1):  # one short of the run: no cap yet
        assert g.limit(1e-5, np.array([0.0, e * (-1) ** i]), 2e-5, 1e-8) == 2e-5
    assert g.limit(1e-5, np.array([0.0, e * (-1) ** (ALT_STEPS - 1)]), 2e-5, 1e-8) == \
        pytest.approx(CAP_SHRINK * 1e-5)
    # same sign afterwards: the cap grows by CAP_RELAX per step
    assert g.limit(1e-5, np.array([0.0, e]), 2e-5, 1e-8) == pytest.approx(CAP_SHRINK * 1e-5 * CAP_RELAX)
    assert g.caps == 1


@pytest.mark.parametrize("errors", [[0.5, 0.5, 0.5, 0.5], [0.5 * ALT_MIN, -0.5 * ALT_MIN] * 2,
                                    [0.5, 0.5, -0.5, -0.5, 0.5, 0.5]])
def test_smooth_or_round_off_errors_leave_the_step_alone(errors: list[float]) -> None:
    g = _StabilityCap()
    for e in errors:
        assert g.limit(1e-5, np.array([e]), 3e-5, 1e-8) == 3e-5
    assert g.caps == 0
