"""The reaction torque on the holder (HammerOnBar output `reaction_torque`, the bundle column
`reaction_torque_Nm`): the tool's angular momentum balance, and what a hand does to it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from .fmu_runs import run_cs

HAND = {"housing.hand_reaction": True, "housing.k_hand": 150.0, "housing.d_hand": 2.0}


def _run(fmus: Path, values: dict) -> np.ndarray:
    return run_cs(fmus / "HammerOnBar.fmu", 0.6, ["reaction_torque", "socket_tau", "motor_speed",
                                                  "hammer_speed", "anvil_speed"], values)


@pytest.mark.parametrize("values", [{}, HAND], ids=["grounded", "hand"])
def test_reaction_and_socket_impulses_balance(manifest_fmus: Path, values: dict) -> None:
    """Holder and joint are the only external torques on the tool about its axis: over 0.4 s of
    impacts, the impulse of the reaction on the holder and that of the socket on the joint differ
    by the change of the tool's angular momentum, which stays below twice its largest value
    (rotor, drive shaft, hammer and anvil at their largest speeds)."""
    r = _run(manifest_fmus, values)
    t = r["time"]
    m = t > 0.2
    reaction, socket = np.trapezoid(r["reaction_torque"][m], t[m]), np.trapezoid(r["socket_tau"][m], t[m])
    w_rotor = np.abs(r["motor_speed"][m]).max()
    l_max = 1.2e-5 * w_rotor + 4e-5 * w_rotor / 9.5 + 1e-4 * np.abs(r["hammer_speed"][m]).max() \
        + 2e-5 * np.abs(r["anvil_speed"][m]).max()
    assert socket > 0.3  # impacts happened: about 0.53 N·m·s into the bar
    assert abs(reaction + socket) <= 2 * l_max
    assert reaction < 0  # positive in the tightening direction: the housing is pushed back


def test_a_hand_smooths_the_reaction(manifest_fmus: Path) -> None:
    """Grounded, the holder takes the stator's and ring gear's reaction as it comes (the gear
    mesh rings at several hundred Hz); held by a hand, the housing's inertia on the hand's spring
    is a low-pass at sqrt(k / J) / 2 pi = 14 Hz: the same mean, a fraction of the swing."""
    g, h = _run(manifest_fmus, {}), _run(manifest_fmus, HAND)
    m = g["time"] > 0.2
    assert h["reaction_torque"][m].mean() == pytest.approx(g["reaction_torque"][m].mean(), rel=0.05)
    assert h["reaction_torque"][m].std() < 0.1 * g["reaction_torque"][m].std()
