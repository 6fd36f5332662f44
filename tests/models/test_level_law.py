"""The C motor/battery key element's level law (Sources.BrushlessMotor).

- The torque-speed line of every power level, from the FMU's rotor driven through a speed ramp
  (test model MotorLine), against the law's closed form: open-loop PWM (duty = level /
  full-duty speed, the line shifted, its slope and the current limit shared), and speed control
  (duty rising under load up to 1). Physical facts checked beside it: the no-load speed of each
  PWM level is the level's rpm, the slope is the same at every level, the battery power equals
  mechanical power plus a copper loss that is never negative while motoring.
- The energy balance of every hammer component over the run, at every level and with both laws
  (the balance of tests/models/test_components.py, which runs medium), and of the whole tool
  over one impact cycle: battery energy = losses + energy into the bar + change of stored energy.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from .fmu_runs import run_cs
from .test_components import HAMMER_COMPONENTS

LEVELS = {"slow": 10000.0, "medium": 12000.0, "fast": 16000.0}
N_FULL, D_M, U = 18000.0, 1.2e-3, 21.6
RPM = 2 * math.pi / 60


def _line(fmus: dict[str, Path], values: dict[str, float | bool]) -> np.ndarray:
    return run_cs(fmus["MotorLine"], 1.0, ["w", "tau", "motor.duty", "motor.P_el", "motor.P_loss"],
                  {"motor.n_full_rpm": N_FULL, "motor.d_m": D_M, **values}, dt=1e-3)


def _closed_form(w: np.ndarray, n0: float, tau_max: float, speed_control: bool, k: float) -> np.ndarray:
    duty = np.full_like(w, n0 / N_FULL)
    if speed_control:
        duty = np.clip(n0 / N_FULL + k * (n0 * RPM - w), 0.0, 1.0)
    return np.minimum(D_M * (duty * N_FULL * RPM - w), tau_max)


@pytest.mark.parametrize("level", list(LEVELS))
@pytest.mark.parametrize("speed_control", [False, True], ids=["pwm", "speed_control"])
def test_torque_speed_line(test_fmus: dict[str, Path], level: str, speed_control: bool) -> None:
    n0, tau_max, k = LEVELS[level], 0.9, 0.004
    r = _line(test_fmus, {"motor.n0_rpm": n0, "motor.tau_max": tau_max,
                          "motor.speed_control": speed_control, "motor.k_speed": k})
    w, tau = r["w"], r["tau"]
    expected = _closed_form(w, n0, tau_max, speed_control, k)
    assert np.abs(tau - expected).max() <= 1e-9 * D_M * N_FULL * RPM
    assert (tau >= tau_max - 1e-12).any(), "the current limit must act somewhere on the ramp"
    if not speed_control:
        # no-load speed of the level is the level's rpm; the slope is the shared d_m
        zero = np.interp(0.0, -tau, w)
        assert zero == pytest.approx(n0 * RPM, rel=1e-6)
        free = tau < tau_max - 1e-9
        slope = np.polyfit(w[free], tau[free], 1)[0]
        assert slope == pytest.approx(-D_M, rel=1e-9)
    else:
        # held: full torque ceiling below the set speed, zero torque at it
        assert np.interp(n0 * RPM, w, tau) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("speed_control", [False, True], ids=["pwm", "speed_control"])
def test_battery_power_balance(test_fmus: dict[str, Path], speed_control: bool) -> None:
    r = _line(test_fmus, {"motor.n0_rpm": 12000.0, "motor.tau_max": 0.9,
                          "motor.speed_control": speed_control, "motor.k_speed": 0.004})
    p_mech = r["tau"] * r["w"]
    assert np.abs(r["motor.P_el"] - p_mech - r["motor.P_loss"]).max() <= 1e-9 * np.abs(r["motor.P_el"]).max()
    motoring = r["tau"] > 0
    assert (r["motor.P_loss"][motoring] >= -1e-12).all()
    # in the current limit the inverter lowers the voltage: the loss is I^2 R = tau^2 / d_m
    limited = r["tau"] >= 0.9 - 1e-12
    assert np.allclose(r["motor.P_loss"][limited], 0.9 ** 2 / D_M, rtol=1e-9)


VARIANTS = {f"{law}-{level}": {"motor.n0_rpm": n0, "motor.speed_control": law == "speed_control"}
            for law in ("pwm", "speed_control") for level, n0 in LEVELS.items()
            if (law, level) != ("pwm", "medium")}  # pwm medium: test_components


_runs: dict[str, np.ndarray] = {}


def _energy(fmus: dict[str, Path], variant: str) -> np.ndarray:
    if variant not in _runs:
        fmu = fmus["EnergyHammerOnBar"]
        names = {v.name for v in read_model_description(str(fmu)).modelVariables}
        outputs = sorted(n for n in names if n.startswith(("E_in_", "E_loss_")) or n.endswith(".E_stored"))
        _runs[variant] = run_cs(fmu, 0.2, outputs + ["motor.E_drawn", "measured_torque"],
                                VARIANTS[variant])
    return _runs[variant]


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_component_balances_at_each_level(test_fmus: dict[str, Path], variant: str) -> None:
    r = _energy(test_fmus, variant)
    for c in HAMMER_COMPONENTS:
        e_in = r[f"E_in_{c}"]
        e_loss = r[f"E_loss_{c}"] if f"E_loss_{c}" in r.dtype.names else np.zeros_like(e_in)
        st = r[f"{c}.E_stored"] - r[f"{c}.E_stored"][0] if f"{c}.E_stored" in r.dtype.names \
            else np.zeros_like(e_in)
        scale = max(np.abs(e_in).max(), np.abs(e_loss).max(), np.abs(st).max())
        assert np.abs(st + e_loss - e_in).max() <= 1e-6 * scale, f"{variant}: {c}"


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_tool_balance_over_one_cycle(test_fmus: dict[str, Path], variant: str) -> None:
    """Between two impacts (late in the run, in the hammer regime) the battery's energy goes into
    the components' losses, the bar's absorbed energy and the change of what they store."""
    r = _energy(test_fmus, variant)
    t = r["time"]
    y = r["measured_torque"]
    level = 0.5 * y[t > 0.1].max()  # main impacts only, not the weak re-impacts between them
    hit = np.flatnonzero((y[1:] > level) & (y[:-1] <= level)) + 1
    hit = hit[t[hit] > 0.1]
    assert hit.size >= 3, f"{variant}: {hit.size} impacts after 0.1 s"
    a, b = hit[-3], hit[-2]
    names = r.dtype.names
    stored = sum(r[n][b] - r[n][a] for n in names if n.endswith(".E_stored"))
    losses = sum(r[n][b] - r[n][a] for n in names if n.startswith("E_loss_"))
    battery = r["motor.E_drawn"][b] - r["motor.E_drawn"][a]
    assert battery > 0.5, f"{variant}: {battery} J drawn in a cycle"
    assert stored + losses == pytest.approx(battery, rel=1e-5, abs=1e-6 * r["motor.E_drawn"][b])
