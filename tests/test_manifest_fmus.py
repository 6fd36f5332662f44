"""Every FMU of the manifest builds and passes FMPy's validation without a single message."""

from __future__ import annotations

import pytest
from fmpy.validation import validate_fmu

from impactsim.build import DEFAULT_MANIFEST, DEFAULT_OUT, build_all, load_manifest

ENTRIES = load_manifest(DEFAULT_MANIFEST)


@pytest.fixture(scope="session")
def built() -> None:
    build_all(DEFAULT_MANIFEST, DEFAULT_OUT)  # no-op when `make fmus` ran already


def test_manifest_has_fmi2_and_fmi3_of_every_model() -> None:
    by_model: dict[str, set[int]] = {}
    for e in ENTRIES:
        by_model.setdefault(e.model, set()).add(e.fmi)
    assert all(v == {2, 3} for v in by_model.values()), by_model


@pytest.mark.parametrize("entry", ENTRIES, ids=[e.fmu for e in ENTRIES])
def test_fmu_validates_without_messages(built: None, entry) -> None:  # noqa: ANN001
    path = DEFAULT_OUT / f"{entry.fmu}.fmu"
    assert validate_fmu(str(path)) == []
