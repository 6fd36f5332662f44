"""A calibration problem: parameters (FMU parameters or Monte-Carlo draw magnitudes) in a
scaled coordinate x, the runs one point needs (speed, seeds), and the residuals of the pooled
features against the targets."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
from pydantic import BaseModel, Field, model_validator

from .execution import Evaluation, Task
from .features import pooled
from .reference import Target


class ParamSpec(BaseModel):
    """A calibration parameter. Names starting with 'draw:' are magnitudes (relative std) of a
    per-run Monte-Carlo draw of the FMU parameter after the colon (see scatter.py); all others
    are FMU parameters set before initialisation."""
    start: float
    min: float
    max: float
    scale: Literal["log", "linear"] = "log"
    step: float = Field(0.05, gt=0, description="finite-difference step in x (log: relative)")
    element: str = ""
    scatter: bool = Field(False, description="a scatter magnitude: fitted only in Monte-Carlo steps")

    @model_validator(mode="after")
    def _ok(self) -> ParamSpec:
        if not (self.min <= self.start <= self.max):
            raise ValueError(f"start {self.start} outside [{self.min}, {self.max}]")
        if self.scale == "log" and self.min <= 0:
            raise ValueError("log-scaled parameter needs min > 0")
        return self

    def to_x(self, v: float) -> float:
        return math.log(v / self.start) if self.scale == "log" else (v - self.start) / self.span

    def from_x(self, x: float) -> float:
        return self.start * math.exp(x) if self.scale == "log" else self.start + x * self.span

    @property
    def span(self) -> float:
        return max(self.max - self.min, 1e-300)

    def x_bounds(self) -> tuple[float, float]:
        return self.to_x(self.min), self.to_x(self.max)


@dataclass
class Problem:
    names: list[str]
    specs: dict[str, ParamSpec]
    targets: list[Target]
    speed: str
    duration: float
    seeds: list[int | None]
    base: dict[str, float] = field(default_factory=dict)  # other calibrated values held fixed
    # standard error of each simulated feature (finite number of simulated impacts); added in
    # quadrature to the target's sigma, fixed for a fit so the objective does not move with it
    sim_sigma: dict[str, float] = field(default_factory=dict)
    uniform: dict[str, tuple[float, float]] = field(default_factory=dict)  # per-run draws

    def values(self, x: np.ndarray) -> dict[str, float]:
        return {n: self.specs[n].from_x(float(xi)) for n, xi in zip(self.names, x)}

    def x_of(self, values: dict[str, float]) -> np.ndarray:
        return np.array([self.specs[n].to_x(values[n]) for n in self.names])

    def tasks(self, x: np.ndarray) -> list[Task]:
        from .scatter import fmu_params_for_seed

        vals = {**self.base, **self.values(x)}
        return [Task(params=fmu_params_for_seed(vals, seed, self.uniform), speed=self.speed,
                     duration=self.duration, seed=seed) for seed in self.seeds]

    def sigma(self, t: Target) -> float:
        return math.hypot(t.sigma, self.sim_sigma.get(t.name, 0.0))

    def features(self, evals: list[Evaluation]) -> dict[str, float]:
        good = [(np.array(e.peaks), e.features) for e in evals if e.ok]
        if not good:
            return {}
        return pooled(good)

    def residuals(self, evals: list[Evaluation]) -> np.ndarray:
        f = self.features(evals)
        r = np.array([t.residual(f.get(t.name, float("nan"))) * t.sigma / self.sigma(t)
                      for t in self.targets])
        # a failed or impact-free run: a large, finite residual keeps the optimiser away from it
        return np.where(np.isfinite(r), r, 1e3)

    def measure_sim_sigma(self, evals: list[Evaluation]) -> None:
        self.sim_sigma = simulated_sigma(evals)

    def restricted(self, names: list[str]) -> Problem:
        """The same runs and targets with only `names` free (the others held at `base`)."""
        return replace(self, names=list(names), sim_sigma=dict(self.sim_sigma))


@dataclass
class Levels:
    """One problem over several power levels: the same free parameters, each level with its own
    runs and targets (a `Problem` per level); runs and residuals are the levels' in order. A
    parameter that acts differently at different levels is determined only here."""
    parts: list[Problem]

    @property
    def names(self) -> list[str]:
        return self.parts[0].names

    @property
    def specs(self) -> dict[str, ParamSpec]:
        return self.parts[0].specs

    @property
    def seeds(self) -> list[int | None]:
        return [s for p in self.parts for s in p.seeds]

    @property
    def targets(self) -> list[Target]:
        return [t for p in self.parts for t in p.targets]

    def values(self, x: np.ndarray) -> dict[str, float]:
        return self.parts[0].values(x)

    def x_of(self, values: dict[str, float]) -> np.ndarray:
        return self.parts[0].x_of(values)

    def tasks(self, x: np.ndarray) -> list[Task]:
        return [t for p in self.parts for t in p.tasks(x)]

    def _split(self, evals: list[Evaluation]) -> list[list[Evaluation]]:
        out, i = [], 0
        for p in self.parts:
            out.append(evals[i:i + len(p.seeds)])
            i += len(p.seeds)
        return out

    def residuals(self, evals: list[Evaluation]) -> np.ndarray:
        return np.concatenate([p.residuals(e) for p, e in zip(self.parts, self._split(evals))])

    def features(self, evals: list[Evaluation]) -> dict[str, dict[str, float]]:
        return {p.speed: p.features(e) for p, e in zip(self.parts, self._split(evals))}

    def measure_sim_sigma(self, evals: list[Evaluation]) -> None:
        for p, e in zip(self.parts, self._split(evals)):
            p.measure_sim_sigma(e)

    def restricted(self, names: list[str]) -> Levels:
        return Levels([p.restricted(names) for p in self.parts])


def simulated_sigma(evals: list[Evaluation]) -> dict[str, float]:
    """Standard errors of the pooled simulated features of one point."""
    good = [e for e in evals if e.ok]
    out: dict[str, float] = {}
    for feat, attr in (("peak_mean", "peaks"), ("width_mean", "widths"), ("interval_mean", "intervals")):
        x = np.concatenate([np.asarray(getattr(e, attr), float) for e in good]) if good else np.array([])
        if x.size > 1:
            out[feat] = float(x.std(ddof=1) / math.sqrt(x.size))
    peaks = np.concatenate([np.asarray(e.peaks, float) for e in good]) if good else np.array([])
    if peaks.size > 2:
        out["peak_std"] = float(peaks.std(ddof=1) / math.sqrt(2.0 * (peaks.size - 1)))
    return out
