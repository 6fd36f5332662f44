"""Fixtures shared by tests/fmu and tests/runtime: the contact oscillator FMUs (FMI 2 and 3).

Each conftest star-imports this module; the builds are cached per process, so both folders
share one build of each FMU.
"""

from __future__ import annotations

import atexit
import ctypes
import functools
import shutil
import sys
import tempfile
from pathlib import Path

import fmpy.fmi2
import pytest
from fmpy.fmi1 import printLogMessage
from fmpy.logging import addLoggerProxy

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


# fmpy's own default FMI 2 logger thunk, referenced here for the life of the process
_FMPY_DEFAULT_LOGGER = fmpy.fmi2.fmi2CallbackLoggerTYPE(printLogMessage)


@pytest.fixture(autouse=True)
def fmpy_logger_proxy_alive() -> None:
    """Point fmpy's FMI 2 logger proxy back at fmpy's default logger before each test.

    fmpy's native proxy (fmpy/logging, which formats the variadic FMI 2 message) forwards the
    messages of EVERY FMI 2 FMU in the process to one global Python logger: the one of the last
    callbacks struct passed to `addLoggerProxy`. An importer that registers a private struct and
    lets it be garbage-collected (impactsim.master's FMU wrapper does, per instance) leaves that
    global dangling; the next FMI 2 message of any FMU in the same pytest worker (errors are
    always logged) then jumps into freed memory and segfaults. Reproduced deterministically with
    `pytest -p no:xdist tests/master/test_slaves.py tests/runtime` before this fixture existed.
    """
    fmpy.fmi2.defaultCallbacks.logger = _FMPY_DEFAULT_LOGGER
    addLoggerProxy(ctypes.byref(fmpy.fmi2.defaultCallbacks))
