"""YAML syntax errors and duplicate keys name the file and line."""

from __future__ import annotations

import pytest

from impactsim.config import ConfigError, load_system


def test_syntax_error_names_file_and_line(edit_system) -> None:
    path = edit_system(("  step: 5.0e-6", "  step: [5.0e-6"))
    line = next(i for i, s in enumerate(path.read_text().splitlines(), 1) if "[5.0e-6" in s)
    with pytest.raises(ConfigError, match="YAML syntax error") as e:
        load_system(path)
    assert str(path) in str(e.value)
    # PyYAML reports the flow sequence error at or just after the opening line
    assert e.value.line is not None and line <= e.value.line <= line + 2


def test_duplicate_key_is_an_error(edit_system) -> None:
    path = edit_system(("speed: medium ", "speed: slow\nspeed: medium "))
    with pytest.raises(ConfigError, match="duplicate key") as e:
        load_system(path)
    assert e.value.key == "speed" and f"{path}:" in str(e.value)


def test_missing_file(tmp_path) -> None:
    with pytest.raises(ConfigError, match="cannot read file") as e:
        load_system(tmp_path / "nope.yaml")
    assert "nope.yaml" in str(e.value)


def test_top_level_must_be_a_mapping(tmp_path) -> None:
    p = tmp_path / "list.yaml"
    p.write_text("- a\n- b\n")
    with pytest.raises(ConfigError, match="mapping"):
        load_system(p)
