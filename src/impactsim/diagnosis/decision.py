"""Rank and decide: the fitted candidates ranked on the holdout against the base and the
control (ranking.py, where the significance rule is), and what the report shows of them."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import pandas as pd

from ..measurement.case import Case
from . import report
from .candidates import CandidateResults
from .effects import CONTROL
from .features import Features
from .identifiability import Identifiability
from .localisation import gap, localise
from .ranking import rank_candidates
from .segmentation import Segmentation


@dataclass
class Decision:
    """What the candidate stage found: the ranking and verdict, how sure the best one is, the
    control, every candidate's localisation table and its simulated holdout segmentations."""

    ranking: pd.DataFrame | None = None
    verdict: str = "none"
    stability: dict | None = None  # the redraws of the ranking's first candidate
    redraws: dict[str, dict | None] = field(default_factory=dict)  # every candidate drawn again
    control: dict | None = None
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    segmentations: dict[str, dict[str, Segmentation]] = field(default_factory=dict)
    identifiability: dict[str, Identifiability] = field(default_factory=dict)
    parameters: dict[str, dict[str, float]] = field(default_factory=dict)  # each candidate's fit


def decide(case: Case, measured: Mapping[str, Features], base: Mapping[str, Features],
           sigma: Mapping[str, pd.Series], fitted: CandidateResults,
           identifiability: Mapping[str, Identifiability], n_boot: int) -> Decision:
    """The ranking and verdict of the fitted candidates, every candidate's and the control's
    localisation table, the control's gaps."""
    fits = fitted.fits
    d = Decision(control=fits.control, segmentations=fits.segmentations,
                 identifiability=dict(identifiability), parameters=fitted.parameters)
    if fits.control:
        d.tables[CONTROL] = localise(measured, fits.control["features"], sigma)
        fits.control["gap"] = {r: gap(d.tables[CONTROL], case.names(r)) for r in report.SETS}
    if not fitted.features:
        return d
    control = fits.control["features"] if fits.control else None
    rk = rank_candidates(measured, base, fitted.features, diagnose=case.diagnose,
                         holdout=fits.hold, parameters=fitted.parameters, n_boot=n_boot,
                         sigma=sigma, control=control, references=fitted.references,
                         calibrate=case.calibrate)
    d.ranking, d.verdict = rk.table, rk.verdict
    d.tables.update({n: localise(measured, f, sigma) for n, f in fitted.features.items()})
    return d
