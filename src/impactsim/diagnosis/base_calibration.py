"""The diagnosis' base calibration: the calibration issue's machinery (`calibration.bundles`) fitted
on the case's `calibrate` bundles only. It is given the bundle folders of those bundles and
nothing else, so it cannot see a diagnose or holdout bundle; its fitted values become the base for
the localisation and for every candidate fit."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from ..calibration.bundles import DEFAULT_PARAMETERS, BundleCalibration, calibrate_bundles
from ..measurement.case import Case
from .simulation import DEFAULT_ENGINE, record_length


@dataclass
class BaseCalibrator:
    """`diagnose(..., calibrator=BaseCalibrator())`. `max_nfev`: least-squares evaluations per
    step (a case stays minutes); `duration`: simulated seconds per run, at most the bundle's."""
    parameters: Sequence[str] = DEFAULT_PARAMETERS
    max_nfev: int = 3
    duration: float = 0.45
    workers: int = 2
    progress: bool = False
    engine: str = DEFAULT_ENGINE  # simulation.ENGINES: the one the diagnosis simulates with
    system: Path | None = None  # engine "master": the system file

    def __call__(self, case: Case, simulate: Callable | None = None) -> BundleCalibration:
        names = list(case.calibrate)
        if not names:
            raise ValueError(f"{case.path / 'case.yaml'}: key 'calibrate' lists no bundle")
        usable = [n for n in names if n in case.bundles]
        if not usable:
            raise ValueError(f"none of the calibrate bundles {names} could be read: {dict(case.errors)}")
        duration = min([self.duration] + [record_length(case.bundles[n]) for n in usable])
        return calibrate_bundles({n: case.path / n for n in usable}, parameters=self.parameters,
                                 max_nfev=self.max_nfev, duration=duration, workers=self.workers,
                                 progress=self.progress, engine=self.engine, system=self.system)
