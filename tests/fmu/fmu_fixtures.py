"""Fixtures shared by tests/fmu and tests/runtime: the contact oscillator FMUs (FMI 2 and 3).

Each conftest star-imports this module; the builds are cached per process, so both folders
share one build of each FMU.
"""

from __future__ import annotations

import atexit
import functools
import shutil
import sys
import tempfile
from pathlib import Path

import pytest

FIXTURE = Path(__file__).resolve().parent / "fixtures" / "contact_oscillator"
if str(FIXTURE) not in sys.path:
    sys.path.insert(0, str(FIXTURE))

from contact_model import contact_oscillator  # noqa: E402

from impactsim.fmu.packaging import build_fmu  # noqa: E402


@functools.cache
def built_fmu(version: int) -> Path:
    out = Path(tempfile.mkdtemp(prefix="impactsim-test-fmus-"))
    atexit.register(shutil.rmtree, out, ignore_errors=True)
    return build_fmu(contact_oscillator(), version, out / f"ContactOscillator{version}.fmu")


@pytest.fixture(scope="session")
def fmu2() -> Path:
    return built_fmu(2)


@pytest.fixture(scope="session")
def fmu3() -> Path:
    return built_fmu(3)


@pytest.fixture(scope="session", params=[2, 3], ids=["fmi2", "fmi3"])
def fmu_any(request: pytest.FixtureRequest) -> tuple[int, Path]:
    return request.param, built_fmu(request.param)
