"""The first stage of a diagnosis: read the case (and a reference case), and compute every
measured bundle's features, before anything is simulated. Every problem found is reported at
once as `InputErrors`; a diagnosis never calibrates, fits or writes a verdict on data it could
not read. Leaving an unreadable bundle out is the user's explicit choice (`skip_bad_bundles`),
and then `Inputs.left_out` says which and why, for the report's first line."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from tqdm import tqdm

from ..errors import InputErrors
from ..measurement import read_case
from ..measurement.case import ROLES, Case
from ..measurement.peaks import PeaksBundle
from .features import Features
from .peaks import peak_features
from .pipeline import bundle_features
from .segmentation import Segmentation


@dataclass
class Inputs:
    case: Case
    measured: dict[str, Features]
    segmentations: dict[str, Segmentation]
    notes: list[str] = field(default_factory=list)  # what the features cannot show (not errors)
    left_out: dict[str, str] = field(default_factory=dict)  # bundle -> why, with skip_bad_bundles
    reference: Case | None = None


def _features(case: Case, progress: bool, desc: str
              ) -> tuple[dict[str, Segmentation], dict[str, Features], dict[str, str], list[str]]:
    segs: dict[str, Segmentation] = {}
    feats: dict[str, Features] = {}
    bad: dict[str, str] = {}
    notes: list[str] = []
    for name, b in tqdm(case.bundles.items(), desc=desc, disable=not progress):
        if isinstance(b, PeaksBundle):
            feats[name] = peak_features(b)  # compared on peak mean and coefficient of variation
            continue
        try:
            segs[name], feats[name] = bundle_features(b)
        except ValueError as e:
            bad[name] = f"{b.path}: features not computable: {e}"
            continue
        notes += [f"bundle {name}: {n}" for n in segs[name].notes]
    return segs, feats, bad, notes


def _emptied(case: Case, usable: set[str]) -> list[str]:
    """Role lists that had bundles and have none left that can be used."""
    return [f"{case.path / 'case.yaml'}: no bundle of the {role!r} list {getattr(case, role)} "
            f"is usable; a diagnosis needs at least one" for role in ROLES
            if getattr(case, role) and not usable & set(getattr(case, role))]


def read_inputs(case_dir: Path, *, reference: Path | None = None, skip_bad_bundles: bool = False,
                progress: bool = True) -> Inputs:
    """The case's bundles read and their features computed; `InputErrors` listing every problem
    of the case (and of `reference`) unless `skip_bad_bundles` leaves the bad bundles out. Even
    then a role list left without any usable bundle is an error."""
    case = read_case(case_dir, skip_bad_bundles=True)
    segs, measured, bad_feats, notes = _features(case, progress, "measured features")
    bad = {**case.errors, **bad_feats}
    problems = _emptied(case, set(measured)) if skip_bad_bundles else list(bad.values())
    ref = None
    if reference is not None:
        try:
            ref = read_case(reference)
        except InputErrors as e:
            problems += [f"reference case: {p}" for p in e.problems]
    if problems:
        raise InputErrors(f"diagnosis case {case_dir}", problems)
    for name in bad:
        case.bundles.pop(name, None)
    case.errors = bad
    return Inputs(case=case, measured=measured, segmentations=segs, notes=notes, left_out=bad,
                  reference=ref)
