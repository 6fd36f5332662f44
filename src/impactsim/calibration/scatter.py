"""Scatter of the torque peaks (measured: 9-13 % of the mean) by Monte Carlo.

Two physical mechanisms can be configured, both as named parameters:
- FMU-side scatter (modelica/README.md: per-passage factors exp(sigma·g) of jaw contact
  stiffness/damping, anvil-top friction, spring-guidance friction; g is a quasi-random sequence
  of three harmonics): the magnitudes `*.scatter_*` are ordinary FMU parameters (default 0),
  the harmonic phases are drawn uniformly per Monte-Carlo run (config `scatter_draws`);
- per-run draws `draw:P`: the FMU parameter P is drawn log-normally per run,
  P = P0·exp(sigma·z), z ~ N(0, 1) from the run's seed (run-to-run variation of contact
  conditions, e.g. lubrication of the jaws or ball track between the paper's three experiments).
The magnitudes are calibrated on medium only (peak_std target) and then kept for slow and fast.
"""

from __future__ import annotations

import hashlib

import numpy as np

from .execution import Evaluation, Runner, Task
from .features import pooled

DRAW = "draw:"


def _salt(name: str) -> int:
    return int.from_bytes(hashlib.sha1(name.encode()).digest()[:4], "little")


def _z(seed: int, name: str) -> float:
    return float(np.random.default_rng([int(seed), _salt(name)]).standard_normal())


def fmu_params_for_seed(values: dict[str, float], seed: int | None,
                        uniform: dict[str, tuple[float, float]] | None = None) -> dict[str, float]:
    """FMU start values of one Monte-Carlo run: `draw:P` magnitudes replaced by the drawn P,
    and each parameter of `uniform` drawn from U(low, high) (no draw without a seed)."""
    out = {k: float(v) for k, v in values.items() if not k.startswith(DRAW)}
    if seed is not None:
        for p, (lo, hi) in (uniform or {}).items():
            u = np.random.default_rng([int(seed), 7, _salt(p)]).random()
            out[p] = float(lo + (hi - lo) * u)
    for k, sigma in values.items():
        if not k.startswith(DRAW):
            continue
        p = k[len(DRAW):]
        if p not in out:
            raise KeyError(f"scatter draw '{k}' needs a base value of FMU parameter '{p}'")
        if seed is not None and sigma > 0:
            out[p] = out[p] * float(np.exp(sigma * _z(seed, p)))
    return out


def seeds(n: int, seed0: int = 1000) -> list[int]:
    return [seed0 + i for i in range(n)]


def monte_carlo(runner: Runner, values: dict[str, float], speed: str, duration: float,
                n_runs: int, seed0: int = 1000, desc: str = "Monte Carlo",
                uniform: dict[str, tuple[float, float]] | None = None,
                ) -> tuple[np.ndarray, dict, list[Evaluation]]:
    """n_runs runs with independent draws (in parallel on the runner's Dask cluster): pooled peaks,
    pooled features and the evaluations (failed ones included, not fatal)."""
    tasks = [Task(params=fmu_params_for_seed(values, s, uniform), speed=speed, duration=duration, seed=s)
             for s in seeds(n_runs, seed0)]
    evals = runner.run(tasks, desc=f"{desc} {speed}")
    good = [(np.array(e.peaks), e.features) for e in evals if e.ok]
    peaks = np.concatenate([p for p, _ in good]) if good else np.array([])
    return peaks, (pooled(good) if good else {}), evals
