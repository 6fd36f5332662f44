"""Copies of the shipped configs in tmp_path, edited by text replacement, so every test starts
from the real files and changes exactly one thing."""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path

import pytest

from impactsim.config import REPO_ROOT

CONFIGS = REPO_ROOT / "configs"

Edit = Callable[..., Path]


def _edit(src: Path, dst: Path, replacements: list[tuple[str, str]]) -> Path:
    text = src.read_text()
    for old, new in replacements:
        assert text.count(old) == 1, f"{old!r} must occur once in {src.name}"
        text = text.replace(old, new)
    dst.write_text(text)
    return dst


@pytest.fixture
def configs(tmp_path: Path) -> Path:
    for name in ("system.yaml", "cc2.yaml"):
        shutil.copy(CONFIGS / name, tmp_path / name)
    return tmp_path


@pytest.fixture
def edit_system(configs: Path) -> Edit:
    """edit_system((old, new), ...) -> path of the edited system.yaml (cc2.yaml next to it)."""
    def edit(*replacements: tuple[str, str]) -> Path:
        return _edit(CONFIGS / "system.yaml", configs / "system.yaml", list(replacements))
    return edit


@pytest.fixture
def edit_cc2(configs: Path) -> Edit:
    """edit_cc2((old, new), ...) -> path of the edited cc2.yaml (system.yaml next to it)."""
    def edit(*replacements: tuple[str, str]) -> Path:
        _edit(CONFIGS / "cc2.yaml", configs / "cc2.yaml", list(replacements))
        return configs / "system.yaml"
    return edit
