"""Shared fixtures of the diagnosis tests."""

from __future__ import annotations

import pytest

from .sides import side


@pytest.fixture(scope="module")
def sides() -> dict:
    return {"meas_sag": side(0.5, 0.0, 100), "meas_plain": side(0.0, 0.0, 200), "base": side(0.0, 0.0, 300),
            "sag": side(0.5, 0.0, 400), "ring": side(0.0, 25.0, 500), "tiny": side(0.02, 0.0, 600)}
