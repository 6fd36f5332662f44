"""Checks against the FMUs' modelDescription: unknown variables (with the closest names), wrong
units, wrong causality and a joint FMU without the joint interface are rejected on load."""

from __future__ import annotations

import pytest

from impactsim.config import JOINT_INTERFACE, ConfigError, load_system


def test_unknown_parameter_in_cc2_lists_closest_names(edit_cc2, configs) -> None:
    path = edit_cc2(("{var: hammer.jaws.k, value: 4.0e10", "{var: hammer.jaw.k, value: 4.0e10"))
    with pytest.raises(ConfigError) as e:
        load_system(path)
    msg = str(e.value)
    assert str(configs / "cc2.yaml") in msg
    assert e.value.key == "key_elements[7].params.contact_stiffness.var"
    assert "no variable 'jaw.k'" in msg and "HammerMechanism.fmu" in msg
    assert "closest: jaws.k" in msg


def test_unknown_variable_in_connection(edit_system) -> None:
    path = edit_system(("  - hammer.socket_tau -> joint.drive_tau",
                        "  - hammer.socket_torque -> joint.drive_tau"))
    with pytest.raises(ConfigError) as e:
        load_system(path)
    assert e.value.key == "connections[0]" and "socket_tau" in str(e.value)


def test_unknown_signal_variable(edit_system) -> None:
    path = edit_system(("  travel: hammer.hammer_travel", "  travel: hammer.hammer_travle"))
    with pytest.raises(ConfigError, match="closest: hammer_travel") as e:
        load_system(path)
    assert e.value.key == "signals.travel"


def test_unknown_instance(edit_system) -> None:
    path = edit_system(("  - joint.drive_w -> hammer.socket_w", "  - joint.drive_w -> hamer.socket_w"))
    with pytest.raises(ConfigError, match="unknown FMU instance 'hamer'"):
        load_system(path)


@pytest.mark.parametrize("unit", ["N.m/rad", "N*m/rad", "Nm/rad", "N·m/rad", "kN.m/rad"])
def test_equivalent_unit_spellings_are_accepted(edit_cc2, unit) -> None:
    value = "15" if unit.startswith("k") else "15000"
    path = edit_cc2(("{var: hammer.socket.k, value: 15000, unit: N.m/rad",
                     f"{{var: hammer.socket.k, value: {value}, unit: {unit}"))
    assert load_system(path).spec.parameters["hammer"]["socket.k"] == pytest.approx(15000.0)


def test_wrong_unit(edit_cc2) -> None:
    path = edit_cc2(("{var: hammer.socket.k, value: 15000, unit: N.m/rad",
                     "{var: hammer.socket.k, value: 15000, unit: N.m"))
    with pytest.raises(ConfigError) as e:
        load_system(path)
    assert e.value.key == "key_elements[10].params.stiffness.var"
    assert "unit 'N.m' does not fit 'hammer.socket.k' [N.m/rad]" in str(e.value)


def test_wrong_unit_of_stop_condition(edit_system) -> None:
    path = edit_system(("stop_when: joint.preload >= 25 kN", "stop_when: joint.preload >= 25 kN.m"))
    with pytest.raises(ConfigError, match=r"does not fit 'joint.preload' \[N\]") as e:
        load_system(path)
    assert e.value.key == "presets.joint.bolted.stop_when"


def test_connection_unit_mismatch(edit_system) -> None:
    path = edit_system(("  - joint.drive_phi -> hammer.socket_phi\n  - joint.drive_w -> hammer.socket_w",
                        "  - joint.drive_w -> hammer.socket_phi\n  - joint.drive_phi -> hammer.socket_w"))
    with pytest.raises(ConfigError, match=r"unit mismatch: joint.drive_w \[rad/s\] -> "
                       r"hammer.socket_phi \[rad\]"):
        load_system(path)


def test_setting_a_non_parameter(edit_cc2) -> None:
    path = edit_cc2(("{var: hammer.anvil.J,", "{var: hammer.anvil_speed,"))
    with pytest.raises(ConfigError, match="'hammer.anvil_speed' has causality 'output', but "
                       "setting a value needs 'parameter'"):
        load_system(path)


def test_connecting_output_to_output(edit_system) -> None:
    path = edit_system(("  - hammer.socket_tau -> joint.drive_tau",
                        "  - hammer.socket_tau -> joint.drive_phi"))
    with pytest.raises(ConfigError, match="'joint.drive_phi' has causality 'output', but the "
                       "destination of a connection needs 'input'") as e:
        load_system(path)
    assert e.value.key == "connections[0]"


def test_input_from_a_parameter(edit_system) -> None:
    path = edit_system(("  - hammer.socket_tau -> joint.drive_tau",
                        "  - hammer.socket.k -> joint.drive_tau"))
    with pytest.raises(ConfigError, match="'hammer.socket.k' has causality 'parameter', but the "
                       "source of a connection needs 'output'"):
        load_system(path)


def test_boolean_switch_needs_true_or_false(edit_cc2) -> None:
    path = edit_cc2(("    enabled: false\n    switch: hammer.motor.battery_sag",
                     "    enabled: false\n    switch: hammer.motor.U_bat"))
    with pytest.raises(ConfigError, match="'hammer.motor.U_bat' is Real: expected a number"):
        load_system(path)


def test_joint_fmu_without_the_interface_is_rejected(edit_system) -> None:
    """The hammer FMU has none of the joint interface: the message lists what a joint needs."""
    path = edit_system(("  joint: bolted", "  joint: fmus/HammerOnBar.fmu"))
    with pytest.raises(ConfigError) as e:
        load_system(path)
    msg = str(e.value)
    assert e.value.key == "fmus.joint" and str(path) in msg
    assert "missing input 'drive_tau'" in msg and "missing output 'drive_w'" in msg
    for name in JOINT_INTERFACE:
        assert name in msg.split("Required:")[1]


def test_joint_argument_that_is_no_file(configs) -> None:
    with pytest.raises(ConfigError, match="neither a preset .bolted, bar, hard, soft. nor"):
        load_system(configs / "system.yaml", joint=str(configs / "missing.fmu"))


def test_unreadable_fmu(configs) -> None:
    bad = configs / "broken.fmu"
    bad.write_text("not a zip")
    with pytest.raises(ConfigError, match="cannot read the modelDescription"):
        load_system(configs / "system.yaml", joint=str(bad))


def test_unknown_override(configs) -> None:
    with pytest.raises(ConfigError, match="closest: jaws.k") as e:
        load_system(configs / "system.yaml", overrides={"hammer.jaws.kk": 1.0})
    assert e.value.key == "overrides[hammer.jaws.kk]"


def test_effect_for_another_joint_cannot_be_enabled(edit_cc2) -> None:
    path = edit_cc2(("    enabled: false\n    switch: joint.bolt.stribeck_thread",
                     "    enabled: true\n    switch: joint.bolt.stribeck_thread"))
    load_system(path)  # the default joint is the bolted one
    with pytest.raises(ConfigError, match="exists only with joint.s. bolted, the system's joint "
                       "is 'bar'"):
        load_system(path, joint="bar")

