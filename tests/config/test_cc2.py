"""The C&C² file: key elements per joint, their parameters reach the FMUs (also physically:
a softer socket gives lower, longer torque pulses), effects switch on with their parameters."""

from __future__ import annotations

import pytest

from impactsim.config import ConfigError, load_system
from impactsim.master import Settings, run
from impactsim.pulses import detect_pulses

JAWS_K = "{var: hammer.jaws.k, value: 4.0e10, unit: N/m^1.5"


def test_changing_jaws_k_in_cc2_changes_the_parameter_passed(edit_cc2) -> None:
    path = edit_cc2((JAWS_K, JAWS_K.replace("4.0e10", "2.5e10")))
    cs = load_system(path)
    assert cs.spec.parameters["hammer"]["jaws.k"] == 2.5e10
    jaws = next(ke for ke in cs.key_elements if ke.name == "hammer jaws - anvil jaws")
    assert jaws.kind == "WSP" and jaws.states == ["3a", "3b", "3c", "4"]
    k = jaws.params["contact_stiffness"]
    assert (k.ref, k.value, k.given_unit, k.unit) == ("hammer.jaws.k", 2.5e10, "N/m^1.5", None)
    assert cs.parameter("hammer.jaws.k") == 2.5e10


def test_converted_values_are_recorded_with_both_units() -> None:
    cs = load_system(joint="bar")
    rec = cs.meta["parameters"]["hammer.jaws.h"]
    assert (rec["value"], rec["unit"], rec["fmu_value"], rec["fmu_unit"]) == (4.0, "mm", 0.004, "m")
    rec = cs.meta["parameters"]["joint.bar.G"]
    assert (rec["value"], rec["unit"], rec["fmu_value"], rec["fmu_unit"]) == (80, "GPa", 8e10, "Pa")
    rec = cs.meta["parameters"]["hammer.motor.n0_rpm"]
    assert (rec["unit"], rec["fmu_unit"], rec["origin"]) == ("rpm", "rev/min", "SPEED medium")


def test_key_elements_follow_the_joint() -> None:
    def names(joint: str) -> set[str]:
        return {ke.name for ke in load_system(joint=joint).key_elements}
    bolted, bar, hard = names("bolted"), names("bar"), names("hard")
    assert {"thread", "bolt head - clamped part"} <= bolted and "thread" not in bar
    assert "measuring bar (C clamp beyond)" in bar - bolted
    assert {"joint rate (ISO 5393, WSP thread/head lumped)", "hard joint angle"} <= hard
    assert "soft joint angle" not in hard
    kinds = {ke.kind for ke in load_system().key_elements}
    assert kinds == {"WSP", "CSS", "C"}


def test_effects_are_off_by_default_and_switch_on_with_parameters(edit_cc2) -> None:
    cs = load_system(joint="bar")
    assert not any(cs.effects.values()) and "stribeck_thread" not in cs.effects
    assert cs.spec.parameters["hammer"]["socket.socket_backlash"] == 0.0
    path = edit_cc2(("    enabled: false\n    switch: hammer.socket.socket_backlash",
                     "    enabled: true\n    switch: hammer.socket.socket_backlash"),
                    ("{var: hammer.socket.b, value: 0.02, unit: rad}",
                     "{var: hammer.socket.b, value: 2, unit: deg}"))
    cs = load_system(path, joint="bar")
    assert cs.effects["socket_backlash"] is True
    assert cs.spec.parameters["hammer"]["socket.socket_backlash"] == 1.0
    assert cs.spec.parameters["hammer"]["socket.b"] == pytest.approx(0.0349066, rel=1e-5)


def test_a_parameter_set_twice_is_an_error(edit_cc2) -> None:
    path = edit_cc2(("{var: hammer.anvil.J,", "{var: hammer.rotor.J,"))
    with pytest.raises(ConfigError, match="'hammer.rotor.J' is already set by key_elements.1"):
        load_system(path)


def test_overrides_win_over_cc2_and_presets() -> None:
    cs = load_system(speed="slow", overrides={"hammer.jaws.k": 3e10, "hammer.motor.n0_rpm": 11000})
    assert cs.spec.parameters["hammer"]["jaws.k"] == 3e10
    assert cs.spec.parameters["hammer"]["motor.n0_rpm"] == 11000
    assert cs.meta["parameters"]["hammer.jaws.k"]["replaces"].startswith("cc2 ")


def test_socket_stiffness_from_cc2_reaches_the_fmu(edit_cc2) -> None:
    """First impact on the bar (at ~18.6 ms): halving the socket stiffness in cc2.yaml lowers
    the torque peak and lengthens the pulse (the socket is in series with the bar)."""
    def first_pulse(path):  # noqa: ANN001, ANN202
        cs = load_system(path, joint="bar")
        spec = cs.spec.model_copy(update={"stop_time": 0.022, "algorithm": "jacobi",
                                          "settings": Settings(step=1e-5)})
        res = run(spec)
        return detect_pulses(res.time, res[cs.signals["torque"]]).iloc[0]
    stiff = first_pulse(edit_cc2())
    soft = first_pulse(edit_cc2(("{var: hammer.socket.k, value: 15000,",
                                 "{var: hammer.socket.k, value: 7500,")))
    assert 90.0 < stiff.peak < 130.0  # 113 N.m with the defaults
    assert soft.peak < 0.95 * stiff.peak and soft.width > 1.05 * stiff.width
