"""Fixtures shared by every test package."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _shared_dir() -> Path | None:
    """The workplace's read-only shared folder (paper, specs, example data): $IMPACTSIM_SHARED_DIR,
    else ../shared next to the repository, else /work/shared."""
    env = os.environ.get("IMPACTSIM_SHARED_DIR")
    for cand in ([Path(env)] if env else []) + [REPO.parent / "shared", Path("/work/shared")]:
        if (cand / "data" / "examples").is_dir():
            return cand
    return None


@pytest.fixture(scope="session")
def examples() -> Path:
    """The example diagnosis cases made by an independent simulator (shared/data/examples)."""
    shared = _shared_dir()
    if shared is None:
        pytest.skip("shared example data not found: set IMPACTSIM_SHARED_DIR to the shared folder")
    return shared / "data" / "examples"
