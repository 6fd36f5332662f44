"""Energy balance of every ImpactWrench component with storage or dissipation.

The test models (models/ImpactWrenchTests) integrate, per component, the power entering through
all its flanges (plus the electrical power of the motor) and its declared dissipation `P_loss`
as extra states, solved by the FMU's own solver together with the model. For each component
   E_stored(t) - E_stored(0) + E_loss(t) - E_in(t) = 0
must hold to 1e-6 of the component's largest energy over a run with impacts, jump-overs and
(variant "effects") every effect and scatter source of the hammer switched on."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from .fmu_runs import run_cs

HAMMER_COMPONENTS = ["motor", "rotor", "gear", "driveShaft", "cam", "spring", "hammer", "jaws", "anvil",
                     "socket", "barEnd", "bar"]
HAMMER_VARIANTS = {
    "base": {},
    "effects": {"housing.hand_reaction": True, "anvil.anvil_torsion_mode": True,
                "socket.socket_backlash": True, "jaws.jaw_edge_contact": True, "motor.battery_sag": True,
                "motor.ripple": 0.1, "motor.ripple_phase1": 1.0, "jaws.scatter_k": 0.1,
                "jaws.scatter_c": 0.1, "jaws.scatter_mu": 0.1, "jaws.scatter_phase2": 2.0,
                "spring.mu_guide": 0.1, "spring.scatter_mu": 0.3, "spring.scatter_phase3": 3.0,
                "cam.mu_ball": 0.03, "cam.scatter_mu": 0.3, "cam.scatter_phase1": 0.5},
}
JOINT_VARIANTS = {
    "base": {},
    "effects": {"bolted.bolt.thread_friction_preload": True, "bolted.bolt.stribeck_thread": True,
                "bolted.bolt.head_misalignment": True},
}
JOINT_COMPONENTS = ["bolted.drive", "bolted.bolt", "hard.drive", "hard.joint", "soft.drive", "soft.joint",
                    "bar.drive", "bar.bar"]
CASES = [("EnergyHammerOnBar", v, c) for v in HAMMER_VARIANTS for c in HAMMER_COMPONENTS]
CASES += [("EnergyHammerOnBar", "effects", "housing")]  # grounded housing (base) exchanges no energy
CASES += [("EnergyJoints", v, c) for v in JOINT_VARIANTS for c in JOINT_COMPONENTS
          if v == "base" or c.startswith("bolted.")]

_runs: dict[tuple[str, str], np.ndarray] = {}


def _energy_run(fmus: dict[str, Path], model: str, variant: str) -> np.ndarray:
    if (model, variant) not in _runs:
        fmu = fmus[model]
        names = {v.name for v in read_model_description(str(fmu)).modelVariables}
        outputs = sorted(n for n in names if n.startswith(("E_in_", "E_loss_")) or n.endswith(".E_stored"))
        values = HAMMER_VARIANTS[variant] if model == "EnergyHammerOnBar" else JOINT_VARIANTS[variant]
        stop = 0.12 if model == "EnergyHammerOnBar" else 0.1
        _runs[model, variant] = run_cs(fmu, stop, outputs, values)
    return _runs[model, variant]


@pytest.mark.parametrize(("model", "variant", "component"), CASES,
                         ids=[f"{m.removeprefix('Energy')}-{v}-{c}" for m, v, c in CASES])
def test_energy_balance(test_fmus: dict[str, Path], model: str, variant: str, component: str) -> None:
    r = _energy_run(test_fmus, model, variant)
    names = r.dtype.names
    key = component.replace(".", "_")
    e_in = r[f"E_in_{key}"]
    e_loss = r[f"E_loss_{key}"] if f"E_loss_{key}" in names else np.zeros_like(e_in)
    stored = f"{component}.E_stored"
    e_st = r[stored] - r[stored][0] if stored in names else np.zeros_like(e_in)
    scale = max(np.abs(e_in).max(), np.abs(e_loss).max(), np.abs(e_st).max())
    # the run must exercise the component, else the balance says nothing
    assert scale > 1e-3, f"{component}: energy scale {scale} J, component not exercised"
    residual = e_st + e_loss - e_in
    assert np.abs(residual).max() <= 1e-6 * scale, \
        f"{component}: max |residual| {np.abs(residual).max():.3g} J of scale {scale:.3g} J"
