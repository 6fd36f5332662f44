"""SPEED and JOINT presets produce the right SystemSpec; paths resolve to absolute files."""

from __future__ import annotations

import json
import math
import shutil

import pytest

from impactsim.config import REPO_ROOT, ConfigError, load_system
from impactsim.master import Connection, StopCondition

FMUS = REPO_ROOT / "fmus"
ROLES = {"torque", "socket_tau", "hammer_w", "anvil_w", "motor_w", "travel", "engagement",
         "jaw_torque", "top_force", "spring_force"}
JOINTS = {"bolted": ("BoltedJoint.fmu", 1.5), "bar": ("HopkinsonBar.fmu", 1.0),
          "hard": ("HardJoint.fmu", 0.5), "soft": ("SoftJoint.fmu", 1.0)}


@pytest.mark.parametrize("joint", sorted(JOINTS))
@pytest.mark.parametrize(("speed", "rpm"), [("slow", 10000), ("medium", 12000), ("fast", 16000)])
def test_presets_give_the_spec(speed: str, rpm: float, joint: str) -> None:
    cs = load_system(speed=speed, joint=joint)
    spec = cs.spec
    fmu, duration = JOINTS[joint]
    assert spec.fmus == {"hammer": FMUS / "HammerMechanism.fmu", "joint": FMUS / fmu}
    assert all(p.is_absolute() for p in spec.fmus.values()) and cs.fmu_paths == spec.fmus
    assert spec.parameters["hammer"]["motor.n0_rpm"] == rpm
    assert spec.stop_time - spec.start_time == duration
    assert spec.connections == [Connection.of("hammer.socket_tau", "joint.drive_tau"),
                                Connection.of("joint.drive_phi", "hammer.socket_phi"),
                                Connection.of("joint.drive_w", "hammer.socket_w")]
    # defaults: the adaptive master on the flat loop (no power bond declared)
    assert spec.algorithm == "adaptive" and spec.settings.power_bonds == []
    assert ROLES <= set(cs.signals) and cs.signals["torque"] == "joint.measured_torque"
    assert set(cs.signals.values()) <= set(spec.outputs)
    assert cs.meta["presets"] == {"speed": speed, "joint": joint}
    json.dumps(cs.meta)  # JSON-serialisable as promised
    if joint == "bolted":
        assert spec.stop_when == StopCondition(signal="joint.preload", op=">=", value=25000.0)
        assert {"preload", "thread_torque", "head_torque"} <= set(cs.signals)
    else:
        assert spec.stop_when is None and "preload" not in cs.signals


def test_defaults_are_medium_bolted() -> None:
    cs = load_system()
    assert cs.meta["presets"] == {"speed": "medium", "joint": "bolted"}
    assert cs.meta["stop_when"]["value"] == 25 and cs.meta["stop_when"]["unit"] == "kN"
    assert cs.meta["stop_when"]["fmu_value"] == 25000.0


def test_configured_values_equal_the_fmu_defaults() -> None:
    """The shipped cc2.yaml describes the base model exactly (modelica/README.md defaults),
    written partly in other units (mm, N/mm, GPa, deg) and converted on load."""
    for joint in JOINTS:
        cs = load_system(joint=joint)
        for inst, values in cs.spec.parameters.items():
            for name, value in values.items():
                v = cs.infos[inst].variables[name]
                start = float(v.start == "true") if v.type == "Boolean" else float(v.start)
                assert value == pytest.approx(start, rel=1e-12), f"{joint}: {inst}.{name}"


def test_unknown_speed_preset() -> None:
    with pytest.raises(ConfigError, match="unknown SPEED preset 'turbo'.*slow, medium, fast"):
        load_system(speed="turbo")


def test_joint_as_fmu_path_uses_the_custom_joint_preset() -> None:
    cs = load_system(joint=str(FMUS / "HopkinsonBar.fmu"))
    assert cs.meta["presets"]["joint"] == "custom"
    assert cs.spec.fmus["joint"] == FMUS / "HopkinsonBar.fmu"
    # the bar's key elements are tied to the 'bar' preset, not to the file
    assert "joint" not in cs.spec.parameters
    assert cs.signals["torque"] == "joint.measured_torque" and cs.spec.stop_when is None


def test_relative_paths_fall_back_to_the_repo_root(tmp_path) -> None:
    """A copy of the system file elsewhere still finds fmus/ (relative to the repo root), and
    a file next to the config wins over the repo root."""
    shutil.copy(REPO_ROOT / "configs" / "system.yaml", tmp_path / "system.yaml")
    cs = load_system(tmp_path / "system.yaml", cc2_file=REPO_ROOT / "configs" / "cc2.yaml")
    assert cs.spec.fmus["hammer"] == FMUS / "HammerMechanism.fmu"
    (tmp_path / "fmus").mkdir()
    shutil.copy(FMUS / "HammerMechanism.fmu", tmp_path / "fmus" / "HammerMechanism.fmu")
    cs = load_system(tmp_path / "system.yaml", cc2_file=REPO_ROOT / "configs" / "cc2.yaml")
    assert cs.spec.fmus["hammer"] == tmp_path / "fmus" / "HammerMechanism.fmu"


def test_missing_cc2_file(tmp_path) -> None:
    shutil.copy(REPO_ROOT / "configs" / "system.yaml", tmp_path / "system.yaml")
    with pytest.raises(ConfigError, match="C&C² file .* does not exist") as e:
        load_system(tmp_path / "system.yaml")
    assert str(tmp_path / "cc2.yaml") in str(e.value) and e.value.key == "cc2"


def test_speed_levels_are_the_system_files_in_rev_per_min(tmp_path) -> None:
    from impactsim.config import speed_levels

    assert speed_levels() == {"slow": 10000.0, "medium": 12000.0, "fast": 16000.0}  # the paper's
    text = (REPO_ROOT / "configs" / "system.yaml").read_text()
    old = "    unit: rpm\n    levels: {slow: 10000, medium: 12000, fast: 16000}"
    assert old in text
    (tmp_path / "system.yaml").write_text(text.replace(old, "    unit: rad/s\n    levels: {slow: 1000}"))
    assert speed_levels(tmp_path / "system.yaml") == {"slow": pytest.approx(1000 * 60 / (2 * math.pi))}


def test_the_system_file_says_which_joint_a_bundle_s_rig_runs_on(tmp_path) -> None:
    """`presets.joint.<name>.rig`: the bar is the Hopkinson bar, the bolted preset the bolted
    joint; a second preset claiming a rig is refused at its key, and a rig no preset is names
    the file (diagnosis.simulation.rig_joint)."""
    from impactsim.config.presets import rig_joints
    from impactsim.diagnosis.simulation import SimulationError, rig_joint

    assert rig_joints() == {"bolted_joint": "bolted", "hopkinson_bar": "bar"}
    text = (REPO_ROOT / "configs" / "system.yaml").read_text()
    twice = tmp_path / "twice.yaml"
    twice.write_text(text.replace("      description: ISO 5393 hard joint",
                                  "      rig: hopkinson_bar\n      description: ISO 5393 hard joint"))
    with pytest.raises(ConfigError, match=r"presets\.joint\.hard\.rig.*already the joint preset 'bar'"):
        rig_joints(twice)
    none = tmp_path / "none.yaml"
    none.write_text(text.replace("      rig: hopkinson_bar\n", ""))
    with pytest.raises(SimulationError, match=r"none\.yaml: no joint preset is rig 'hopkinson_bar'"):
        rig_joint("hopkinson_bar", none)
