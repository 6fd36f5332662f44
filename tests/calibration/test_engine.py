"""The calibration's engines: the configured system through the co-simulation master
(MasterEngine, the default) is the combined FMU's physics (FmuEngine, strong coupling): before
the impact sequence's chaos sets in, the first impacts agree to the coupling tolerance, with the
parameters reaching the instance whose FMU has them."""

from __future__ import annotations

import numpy as np
import pytest

from impactsim.calibration import load_config
from impactsim.calibration.engine import EngineError, FmuEngine, MasterEngine
from impactsim.pulses import detect_pulses

PARAMS = {"socket.k": 20000.0, "J_drive": 8e-5}  # a tool and a joint parameter, off default


def _first_pulses(engine, params: dict[str, float]) -> np.ndarray:  # noqa: ANN001
    r = engine.simulate(params, "fast", 0.08, None, ["measured_torque"])
    return detect_pulses(r["time"], r["measured_torque"])[["t_peak", "peak"]].to_numpy()


def test_the_co_simulated_system_gives_the_combined_fmu_s_first_impacts() -> None:
    ref = _first_pulses(FmuEngine(t_settle=0.0), {"socket.k": 20000.0, "barEnd.J": 8e-5})
    cos = _first_pulses(MasterEngine(t_settle=0.0), PARAMS)
    # the combined FMU's name of the bar-end inertia reaches the joint FMU's J_drive
    alias = _first_pulses(MasterEngine(t_settle=0.0), {"socket.k": 20000.0, "barEnd.J": 8e-5})
    np.testing.assert_array_equal(alias, cos)
    default = _first_pulses(MasterEngine(t_settle=0.0), {})
    assert len(ref) >= 3 and len(cos) >= 3
    ref, cos = ref[:3], cos[:3]  # the fourth impact already follows the drift of the first three
    np.testing.assert_allclose(cos[:, 0], ref[:, 0], atol=2e-5)  # one output sample
    np.testing.assert_allclose(cos[:, 1], ref[:, 1], rtol=1e-4)
    assert abs(default[1, 1] - cos[1, 1]) > 100 * abs(cos[1, 1] - ref[1, 1])  # the values act


def test_a_parameter_no_fmu_has_is_named() -> None:
    with pytest.raises(EngineError, match="bar.nope"):
        MasterEngine().simulate({"bar.nope": 6e-5}, "medium", 0.01, None, ["measured_torque"])
    with pytest.raises(EngineError, match="nope"):
        MasterEngine().check(["socket.k", "nope"])


def test_the_default_calibration_runs_the_configured_system() -> None:
    cfg = load_config()
    assert isinstance(cfg.make_engine(), MasterEngine)
    names = [p.name for p in cfg.engine_files()]
    assert names == ["system.yaml", "HammerMechanism.fmu", "HopkinsonBar.fmu", "cc2.yaml"]


def test_calibrate_runs_through_a_swapped_joint_fmu(tmp_path) -> None:  # noqa: ANN001
    """`impactsim calibrate --joint FILE`: the Hopkinson bar re-exported as FMI 3 (not a preset)
    is the rig; the fit meets the Table 1 medium mean and the result names the FMU it ran, with
    its SHA-256."""
    import hashlib
    import json

    import yaml

    from impactsim.cli import main
    from impactsim.paths import FMUS

    joint = FMUS / "HopkinsonBar_fmi3.fmu"
    cfg = tmp_path / "cal.yaml"
    cfg.write_text(yaml.safe_dump({
        "format": "impactsim-calibration/1", "runs": {"duration": 0.3, "monte_carlo_runs": 1},
        "parameters": {"socket.k": {"start": 12000.0, "min": 6000.0, "max": 40000.0, "step": 0.1}},
        "steps": [{"name": "impact contact", "parameters": ["socket.k"], "targets": ["peak_mean"]}],
        "max_nfev": 4}))
    code = main(["calibrate", "--config", str(cfg), "--joint", str(joint), "--speed", "medium",
                 "--out", str(tmp_path), "--scheduler", "sync", "--no-progress"])
    assert code == 0
    rec = json.loads((tmp_path / "calibration_medium.json").read_text())
    assert rec["engine"]["kind"] == "master" and rec["engine"]["joint"] == str(joint)
    assert rec["engine"]["files"][str(joint)] == hashlib.sha256(joint.read_bytes()).hexdigest()
    assert rec["features"]["peak_mean"] == pytest.approx(192.2, rel=0.03)
    assert rec["values"]["socket.k"] != 12000.0
    # the reported run is certified: each impact's coupling error, from its kept state
    cert = rec["certificate"]
    assert cert["speed"] == "medium" and cert["n_peaks"] >= 3
    assert cert["max_rel_error"] <= 5e-3 and cert["holds_0.5%"]


def test_the_certificate_of_a_run_bounds_its_coupling_error_per_impact() -> None:
    """MasterEngine.certificate: every impact after the run-up simulated again from its kept
    state at rtol/10; the error it states is below the strong coupling's difference budget
    (0.5 % of the peak), and the combined FMU says that it couples nothing."""
    c = MasterEngine(t_settle=0.05).certificate({}, "fast", 0.2, None)
    assert c["signal"] == "joint.measured_torque" and c["n_peaks"] >= 5
    assert 0.0 < c["max_rel_error"] <= 5e-3 and c["holds_0.5%"]
    # the replay at the run's own settings restarts from the kept state: it is the run's peak
    assert c["max_rel_replay_difference"] <= 1e-4
    assert FmuEngine().certificate({}, "fast", 0.2, None)["method"] == "none"
