"""Unknown keys and wrong value types: file, key path, line and the allowed keys."""

from __future__ import annotations

import pytest

from impactsim.config import ConfigError, load_system


def test_unknown_top_level_key(edit_system) -> None:
    path = edit_system(("duration: 1.0 ", "durration: 1.0 "))
    with pytest.raises(ConfigError) as e:
        load_system(path)
    msg = str(e.value)
    assert str(path) in msg and "'durration'" in msg
    assert "allowed keys here:" in msg and "duration" in msg and "connections" in msg


def test_unknown_nested_key_in_preset(edit_system) -> None:
    path = edit_system(("      duration: 1.5\n", "      duraton: 1.5\n"))
    with pytest.raises(ConfigError) as e:
        load_system(path)
    assert e.value.key == "presets.joint.bolted.duraton"
    assert "stop_when" in str(e.value) and "signals" in str(e.value)
    lines = path.read_text().splitlines()
    assert "duraton" in lines[e.value.line - 1]


def test_unknown_master_setting_lists_settings_fields(edit_system) -> None:
    path = edit_system(("    step: 5.0e-6", "    stpe: 5.0e-6"))
    with pytest.raises(ConfigError) as e:
        load_system(path)
    assert e.value.key == "master.settings.stpe"
    assert "step" in str(e.value) and "extrapolation" in str(e.value)


def test_bad_setting_value(edit_system) -> None:
    path = edit_system(("    step: 5.0e-6", "    step: -5.0e-6"))
    with pytest.raises(ConfigError, match="greater than 0") as e:
        load_system(path)
    assert e.value.key == "master.settings.step"


def test_unknown_key_in_cc2_key_element(edit_cc2, configs) -> None:
    path = edit_cc2(("    name: hammer spring (WSP seats)\n",
                     "    name: hammer spring (WSP seats)\n    stiffnes: 3\n"))
    with pytest.raises(ConfigError) as e:
        load_system(path)
    assert str(configs / "cc2.yaml") in str(e.value)
    assert e.value.key == "key_elements[5].stiffnes"
    assert "params" in str(e.value) and "states" in str(e.value)


def test_unknown_state_and_kind(edit_cc2) -> None:
    with pytest.raises(ConfigError, match="unknown state") as e:
        load_system(edit_cc2(("states: [1, 4, 5, 6a, 6b]", "states: [1, 4, 5, 7]")))
    assert "3a" in str(e.value) and e.value.key == "key_elements[4].states"


def test_wrong_kind(edit_cc2) -> None:
    with pytest.raises(ConfigError, match="WSP") as e:
        load_system(edit_cc2(("  - kind: CSS\n    name: hammer\n", "  - kind: XYZ\n    name: hammer\n")))
    assert e.value.key == "key_elements[6].kind"
