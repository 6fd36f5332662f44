"""Builds the test FMUs of `models/MasterTests` once per test run (about 0.5 s each)."""

from __future__ import annotations

from pathlib import Path

import pytest

from impactsim.build import build_one

LIB = Path(__file__).parent / "models" / "MasterTests"



@pytest.fixture(scope="session")
def fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("master_fmus")
    built = {}
    for model, versions in (("MassA", (2, 3)), ("MassB", (2, 3)), ("MassBFailing", (2,)),
                            ("Hammer", (2,)), ("Socket", (2,))):
        for v in versions:
            built[f"{model}{v}"] = build_one(LIB, f"MasterTests.{model}", f"{model}{v}", v, out)
    return built
