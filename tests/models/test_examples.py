"""Sanity of the uncalibrated hammer on the torsional Hopkinson bar (Examples.HammerOnBar, the
manifest FMU) against the paper's orders of magnitude, and the C&C2 impact kinds it produces."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from impactsim.pulses import detect_pulses

from .fmu_runs import impact_kinds, run_cs

SPEEDS = {"slow": 10000.0, "medium": 12000.0, "fast": 16000.0}
SIGNALS = ["measured_torque", "jaw_torque", "top_force", "engagement"]
T_SETTLE = 0.15  # s, start-up (spring preload, motor run-up) excluded

_runs: dict[str, np.ndarray] = {}


def _run(fmu: Path, speed: str) -> np.ndarray:
    if speed not in _runs:
        _runs[speed] = run_cs(fmu, 0.45, SIGNALS, {"motor.n0_rpm": SPEEDS[speed]})
    return _runs[speed]


def test_medium_speed_pulses_match_the_paper_orders_of_magnitude(manifest_fmus: Path) -> None:
    r = _run(manifest_fmus / "HammerOnBar.fmu", "medium")
    p = detect_pulses(r["time"], r["measured_torque"], t_min=T_SETTLE)
    assert len(p) >= 8
    rate = 1.0 / p["interval"].mean()
    assert 30.0 <= rate <= 60.0, f"{rate:.1f} impacts/s"
    assert p["width"].between(0.1e-3, 0.5e-3).all(), p["width"].describe()
    assert p["peak"].between(100.0, 300.0).all(), p["peak"].describe()


def test_all_impact_kinds_and_jump_overs_occur_over_the_speeds(manifest_fmus: Path) -> None:
    """3a, 3b, 3c and 6a, 6b over slow/medium/fast with the default parameters (the sweep of
    modelica/README.md); each speed also shows its characteristic mix."""
    fmu = manifest_fmus / "HammerOnBar.fmu"
    per_speed = {}
    for speed in SPEEDS:
        r = _run(fmu, speed)
        per_speed[speed] = impact_kinds(r["time"], r["jaw_torque"], r["top_force"], r["engagement"],
                                        t_min=T_SETTLE)
    total = {k: sum(c[k] for c in per_speed.values()) for k in ("3a", "3b", "3c", "6a", "6b")}
    assert all(n > 0 for n in total.values()), per_speed
    # medium: no edge impacts, every impact cycle ends in a jump-over
    assert per_speed["medium"]["3a"] == 0, per_speed
    med = per_speed["medium"]
    assert med["6a"] + med["6b"] >= med["3b"] + med["3c"] - 1, per_speed
    # fast: the hammer does not fall back to full engagement (edge/partial impacts dominate)
    assert per_speed["fast"]["3a"] + per_speed["fast"]["3b"] > per_speed["fast"]["3c"], per_speed


@pytest.mark.parametrize("speed", ["slow", "fast"])
def test_other_speeds_stay_within_physical_bounds(manifest_fmus: Path, speed: str) -> None:
    r = _run(manifest_fmus / "HammerOnBar.fmu", speed)
    p = detect_pulses(r["time"], r["measured_torque"], t_min=T_SETTLE)
    assert p["peak"].max() < 300.0 and p["width"].max() < 0.5e-3, p.describe()
