"""The candidate vocabulary against the spec and the feature set: a signature row naming a
feature that is never computed would silently credit a candidate with nothing."""

from __future__ import annotations

from pathlib import Path

from impactsim.diagnosis.effects import EFFECTS, SIGNATURE_ROWS, SIGNATURES
from impactsim.diagnosis.features import DESCRIPTIONS

SPEC = Path(__file__).resolve().parents[3] / "shared" / "specs" / "diagnosis.md"


def test_every_effect_of_the_spec_and_only_those() -> None:
    names = set(EFFECTS)
    assert len(names) == 8 and set(SIGNATURES) == names and set(SIGNATURE_ROWS) == names
    if SPEC.is_file():  # the spec's table: | `name` | key element | ... |
        spec = {line.split("`")[1] for line in SPEC.read_text().splitlines()
                if line.startswith("| `") and line.count("|") >= 5}
        assert spec == names


def test_every_signature_row_is_a_computed_feature() -> None:
    # per-cycle features carry a state suffix internally (hf_energy_3c): DESCRIPTIONS has the
    # public (state, feature) names that the localisation table uses
    known = set(DESCRIPTIONS)
    for name, rows in SIGNATURE_ROWS.items():
        assert rows, name
        assert rows <= known, (name, sorted(rows - known))


def test_profiled_parameters_are_calibrated_base_parameters() -> None:
    from impactsim.calibration.bundles import DEFAULT_PARAMETERS

    for e in EFFECTS.values():
        assert set(e.profile) <= set(DEFAULT_PARAMETERS), e.name
