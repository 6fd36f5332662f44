"""Least squares with parallel finite-difference sensitivities, and the identifiability report.

Residuals are (simulated − target)/sigma, parameters are in the scaled coordinate x of each
ParamSpec (log: relative). The Jacobian J = dr/dx is one batch of forward differences (all
parameters in parallel). Identifiability from J at the optimum:
- SVD of J: directions with singular value below `rel_tol`·s_max (or beyond the number of
  targets) are not determined; the parameters that dominate them are named;
- covariance = s²·(JᵀJ)⁺ with s² = max(1, χ²/dof) (targets carry their own uncertainty; a poor
  fit inflates it), 95 % intervals mapped back through the scale, and correlations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import linalg, optimize

from .execution import Runner
from .problem import Problem

Z95 = 1.959963984540054


@dataclass
class Sensitivity:
    x: np.ndarray
    r: np.ndarray
    J: np.ndarray


def jacobian(problem: Problem, runner: Runner, x: np.ndarray, desc: str = "sensitivities") -> Sensitivity:
    """r(x) and forward differences r(x + h_i e_i) in one parallel batch."""
    steps = np.array([problem.specs[n].step for n in problem.names])
    lo, hi = (np.array(b) for b in zip(*(problem.specs[n].x_bounds() for n in problem.names)))
    # step backwards at an upper bound so the perturbed point stays feasible
    h = np.where(x + steps > hi, -steps, steps)
    points = [x] + [x + h[i] * np.eye(len(x))[i] for i in range(len(x))]
    ns = len(problem.seeds)
    tasks = [t for p in points for t in problem.tasks(p)]
    evals = runner.run(tasks, desc=desc)
    rs = [problem.residuals(evals[k * ns:(k + 1) * ns]) for k in range(len(points))]
    J = np.column_stack([(rs[i + 1] - rs[0]) / h[i] for i in range(len(x))]) if len(x) else \
        np.zeros((len(rs[0]), 0))
    return Sensitivity(x=np.array(x, float), r=rs[0], J=J)


@dataclass
class Identifiability:
    names: list[str]
    values: dict[str, float]
    determined: list[str]
    undetermined: list[str]
    singular_values: list[float]
    std_x: dict[str, float]
    ci95: dict[str, tuple[float, float]]
    correlation: list[list[float]]
    chi2: float
    dof: int
    notes: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return {"parameters": self.names, "values": self.values, "determined": self.determined,
                "undetermined": self.undetermined, "singular_values": self.singular_values,
                "std_x": self.std_x, "ci95": {k: list(v) for k, v in self.ci95.items()},
                "correlation": self.correlation, "chi2": self.chi2, "dof": self.dof, "notes": self.notes}


def identifiability(problem: Problem, sens: Sensitivity, rel_tol: float = 1e-2,
                    max_std: float = 1.0, inflate: bool = True) -> Identifiability:
    """Which parameters the targets determine at sens.x (see module docstring). A parameter
    whose standard error in x exceeds `max_std` (log: a factor e) is also reported undetermined.
    `inflate=False`: standard errors from the targets' uncertainties alone (s² = 1), the question
    before a fit, where the misfit of the start point says nothing about what the targets
    can determine."""
    J, r, names = sens.J, sens.r, problem.names
    m, n = J.shape
    notes: list[str] = []
    if n == 0:
        return Identifiability(names, {}, [], [], [], {}, {}, [], float(r @ r), m, notes)
    U, s, Vt = np.linalg.svd(J, full_matrices=True)
    s_full = np.zeros(n)
    s_full[:len(s)] = s
    smax = float(s_full.max()) if s_full.size else 0.0
    weak = [i for i in range(n) if s_full[i] <= rel_tol * max(smax, 1e-300) or s_full[i] == 0.0]
    rank = n - len(weak)
    # identifiable subset: QR with column pivoting picks the `rank` most independent parameters;
    # the others lie (nearly) in the span of those and are named, not fitted
    _, _, piv = linalg.qr(J, mode="economic", pivoting=True)
    undetermined: set[str] = {names[j] for j in piv[rank:]}
    for i in weak:
        notes.append(f"direction {i} (singular value {s_full[i]:.3g}) not determined: "
                     + " ".join(f"{v_:+.2f}·{nm}" for v_, nm in zip(Vt[i], names) if abs(v_) > 0.1))
    if m < n:
        notes.append(f"{m} targets for {n} parameters: at most {m} combinations can be determined")
    chi2 = float(r @ r)
    dof = m - n
    s2 = max(1.0, chi2 / dof) if dof > 0 and inflate else 1.0
    # covariance of the determined subset with the others held fixed (as they are in the fit)
    det_idx = [j for j in range(n) if names[j] not in undetermined]
    cov = np.zeros((n, n))
    if det_idx:
        Jd = J[:, det_idx]
        cov[np.ix_(det_idx, det_idx)] = s2 * np.linalg.pinv(Jd.T @ Jd)
    std = np.sqrt(np.clip(np.diag(cov), 0, None))
    for j, nm in enumerate(names):
        if nm in undetermined:
            std[j] = math.inf
        elif std[j] > max_std:
            undetermined.add(nm)
            notes.append(f"{nm}: standard error {std[j]:.3g} in x exceeds {max_std}")
            std[j] = math.inf
    with np.errstate(invalid="ignore", divide="ignore"):
        d = np.sqrt(np.clip(np.diag(cov), 0, None))
        corr = cov / np.outer(d, d)
    corr = np.where(np.isfinite(corr), corr, 0.0)
    values = problem.values(sens.x)
    ci = {}
    for j, nm in enumerate(names):
        spec = problem.specs[nm]
        if math.isfinite(std[j]):
            a, b = spec.from_x(sens.x[j] - Z95 * std[j]), spec.from_x(sens.x[j] + Z95 * std[j])
            ci[nm] = (max(min(a, b), spec.min), min(max(a, b), spec.max))  # within the admissible range
        else:
            ci[nm] = (spec.min, spec.max)
    det = [nm for nm in names if nm not in undetermined]
    return Identifiability(names, values, det, sorted(undetermined, key=names.index),
                           [float(x) for x in s_full], {nm: float(std[j]) for j, nm in enumerate(names)},
                           ci, corr.round(4).tolist(), chi2, dof, notes)


@dataclass
class Fit:
    x: np.ndarray
    values: dict[str, float]
    residuals: np.ndarray
    cost: float
    nfev: int
    status: str


def fit(problem: Problem, runner: Runner, x0: np.ndarray, *, max_nfev: int = 12,
        desc: str = "least squares") -> tuple[Fit, Sensitivity]:
    """Trust-region least squares (scipy) on the scaled parameters; function values and
    Jacobians are runner batches (cached, checkpointed, parallel)."""
    cache: dict[bytes, Sensitivity] = {}

    def sens_at(x: np.ndarray) -> Sensitivity:
        key = np.asarray(x, float).tobytes()
        if key not in cache:
            cache[key] = jacobian(problem, runner, np.asarray(x, float), desc=desc)
        return cache[key]

    def fun(x: np.ndarray) -> np.ndarray:
        key = np.asarray(x, float).tobytes()
        if key in cache:
            return cache[key].r
        ns = len(problem.seeds)
        return problem.residuals(runner.run(problem.tasks(np.asarray(x, float)), desc=desc)[:ns])

    lo, hi = (np.array(b) for b in zip(*(problem.specs[n].x_bounds() for n in problem.names)))
    x0 = np.clip(np.asarray(x0, float), lo, hi)
    res = optimize.least_squares(fun, x0, jac=lambda x: sens_at(x).J, bounds=(lo, hi),
                                 method="trf", x_scale=1.0, max_nfev=max_nfev, xtol=1e-3, ftol=1e-3)
    s = sens_at(res.x)
    f = Fit(x=res.x, values=problem.values(res.x), residuals=s.r, cost=float(0.5 * s.r @ s.r),
            nfev=int(res.nfev), status=str(res.message))
    return f, s


def global_search(problem: Problem, runner: Runner, x0: np.ndarray, *, generations: int, popsize: int,
                  seed: int = 1, desc: str = "global search") -> tuple[np.ndarray, dict[str, Any]]:
    """Differential evolution (scipy) on the sum of squared residuals within the parameters'
    bounds, each generation one runner batch (parallel, cached, checkpointed); `x0` is one member
    of the first population. Returns the best point seen and what the search did."""
    lo, hi = (np.array(b) for b in zip(*(problem.specs[n].x_bounds() for n in problem.names)))
    ns = len(problem.seeds)
    seen: list[tuple[float, np.ndarray]] = []

    def costs(xs: np.ndarray) -> np.ndarray:  # one column per member
        members = [np.asarray(x, float) for x in xs.T]
        evals = runner.run([t for x in members for t in problem.tasks(x)], desc=desc)
        out = []
        for k, x in enumerate(members):
            r = problem.residuals(evals[k * ns:(k + 1) * ns])
            out.append(float(r @ r))
            seen.append((out[-1], x))
        return np.array(out)

    rng = np.random.default_rng(seed)
    n = len(problem.names)
    init = lo + (hi - lo) * rng.random((max(5, popsize * n), n))
    init[0] = np.clip(x0, lo, hi)
    res = optimize.differential_evolution(costs, list(zip(lo, hi)), maxiter=generations, init=init,
                                          seed=seed, vectorized=True, polish=False, tol=0,
                                          updating="deferred")
    cost, best = min(seen, key=lambda c: c[0])
    return best, {"cost": cost, "evaluations": len(seen), "generations": generations,
                  "population": len(init), "message": str(res.message)}
