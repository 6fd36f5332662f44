"""Fixtures shared by every test package."""

from __future__ import annotations

from pathlib import Path

import pytest

from impactsim.paths import shared_dir


@pytest.fixture(scope="session")
def examples() -> Path:
    """The example diagnosis cases made by an independent simulator (shared/data/examples)."""
    shared = shared_dir()
    if shared is None:
        pytest.skip("shared example data not found: set IMPACTSIM_SHARED_DIR to the shared folder")
    return shared / "data" / "examples"
