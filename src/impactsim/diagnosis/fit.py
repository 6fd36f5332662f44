"""Fitting a candidate effect's own parameters through a `simulate` callable.

The diagnosis does not know how simulations are run; it is given

    simulate(params: Mapping[str, float]) -> Mapping[str, tuple[t, signals]]

which runs the (calibrated) base model with the FMU parameters `params` (effect flags as 0/1 and
the effect's own parameters, names as in modelica/README.md) for every bundle it is asked about
and returns per bundle name the time vector and the signals named like the bundle's columns
(torque_Nm, preload_N, thread_torque_Nm). `fit_effect` turns the simulated signals into features
with the same measurement chain and rules as the measurement and minimises the gap over the
fitting bundles (calibrate + diagnose), never looking at the holdout bundles.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from functools import partial

import numpy as np
import pandas as pd

from ..measurement.bundle import BundleMeta
from .effects import CONTROL, Effect
from .features import Features
from .localisation import localise
from .pipeline import simulated_bundle
from .search import grid_search
from .stats import excess_gap, sigmas

# Why profile: a sagging battery slows the motor over the calibrate bundle as a stronger motor
# droop does, and the calibration, which has no sag, took the droop (motor.d_m 0.00067 against
# the true 0.0012 on the project's own sag case); a socket clearance lowers and widens the pulse
# as a softer socket does (socket.k 12600 against 15000); an edge contact takes energy out of
# the jaw impact as more jaw damping does (jaws.c 0.43 against 0.30). With the calibrated value
# held, the true magnitude then overshoots and the candidate loses to the base. A grid over the
# magnitude with the parameter held, then over the parameter, only walks along one side of that
# diagonal valley; re-fitting the parameter at every magnitude (profile) follows it.
# The profile starts from a grid over a factor 4, not from three points 1.5x apart: the chi² is
# rugged in these parameters, because a noise-free simulation sits on the boundaries of the
# impact regimes (a weak pre-impact or none) that the measured scatter smears. On the second
# benchmark set's sag case (sag 12.5 V/kJ) chi²/N on the fitting bundles is 1.42, 0.52, 0.57 at
# motor.d_m 0.0008, 0.0010, 0.0012. Three points and a vertex around the calibrated 0.00058
# stopped at 0.00079 there (chi²/N 1.30), and the fit at a third of the true sag (4.8 V/kJ, truth
# 15.4); from the grid the profile reaches 0.00116 (0.57), and the fit stays at 12.5.
PROFILE_POINTS = 2.0 ** np.linspace(-1.0, 1.0, 5)  # calibrated value x 1/2 ... 2, then vertices
PROFILE_RANGE = 4.0  # a vertex stays within calibrated value x [1/r, r]
# several profiled parameters: a second pass over each, around its value from the first (the
# first parameter was profiled with the others at their calibrated values: on a test train whose
# calibration bent peak level and pulse width, the level went to 0.94 of its truth that way)
PROFILE_REFINE = 2.0 ** np.array([-0.25, 0.0, 0.25])
# Tried and dropped: polishing the profiled values at the best point on all fitting bundles
# (x2^-1/4, 1, 2^1/4 and parabola vertices, later without the vertices; the calibrate bundle
# alone is as rugged in them as the fit). With the vertices, on the first set's clearance case
# it took socket.k from 17900 to 15300 (truth 15000) and the holdout reduction from 0.49 to
# 0.68; without them, on the first set's sag case, motor.d_m from 0.00114 to 0.00135 (truth
# 0.0012), better on the fitting bundles, worse on the holdout, and the verdict from
# battery_sag to none.


Signals = tuple[np.ndarray, Mapping[str, np.ndarray]]
Simulate = Callable[[Mapping[str, float]], Mapping[str, Signals]]


@dataclass
class FitResult:
    effect: str
    parameters: dict[str, float]
    gap_fit: float  # excess gap G (stats.py) on the fitting bundles
    evaluations: int
    features: dict[str, Features] = field(default_factory=dict)
    chi2_per_row: float = float("nan")  # the minimised objective
    # profiled fits: the magnitude-0 point with its own re-calibrated base parameter, what the
    # effect is judged against besides the control (ranking.py); parameters and fit features
    reference: dict[str, float] | None = None
    reference_features: dict[str, Features] = field(default_factory=dict)


def fit_effect(effect: Effect | None, simulate: Simulate, measured: Mapping[str, Features],
               metas: Mapping[str, BundleMeta], fit_bundles: Sequence[str], base: Mapping[str, float],
               *, max_evaluations: int = 8, noise_abs: Mapping[str, Mapping[str, float]] | None = None,
               seed: int = 0, refit: Mapping[str, tuple[float, float, float]] | None = None,
               sigma: Mapping[str, pd.Series] | None = None,
               profile: tuple[str, float] | Sequence[tuple[str, float]] | None = None,
               profile_bundles: Sequence[str] | None = None, workers: int = 1) -> FitResult:
    """Fit `effect`'s own parameters on `fit_bundles` by minimising chi² / N (stats.py) with the
    bounded grid search of search.py (first parameter = the effect's magnitude: a grid over its
    range, then the second, then parabolic refinements); `effect=None` evaluates the base model
    once. `refit` = {name: (start, lower, upper)}: base parameters (log scale) fitted too, held at
    `start` (the control's values) while the effect's own parameters are gridded and refined
    only with budget left; with `effect=None` that is the control fit (CONTROL), gridded from the
    start (the base value is one of the grid points). `sigma`: the per-row sigma, from the base
    simulation (stats.sigmas) so that no candidate is judged by its own noise; None: from the
    measurement alone. `simulate` must return at least the fitting bundles; `noise_abs[bundle]`
    gives the simulated signals the measured noise floor (see measurement_chain). `profile` =
    (name, calibrated value), or several: base parameters re-fitted (PROFILE_POINTS and a
    parabola's vertex, one after the other, each from the values chosen before it) at every
    point the search evaluates, on `profile_bundles` (the calibrate bundles: it re-does the base
    calibration of those parameters with the effect on; None: all fitting bundles), then the
    other fitting bundles run once with the chosen values. `simulate` is also called as
    simulate(params, bundles) (a profile, or runs of some bundles only where the others' runs
    are known: a bundle is never simulated twice with the parameters that reach it). `workers`
    > 1: each grid of the search is evaluated that many points at a time (the same fit; for a
    fit that runs alone, e.g. the control, whose runs are of one bundle)."""
    refit = dict(refit or {})
    # profiled name -> its calibrated value (the profile's start and the vertex clip's centre)
    profiles = dict([profile] if profile and isinstance(profile[0], str) else list(profile or []))
    runs = _Runs(simulate, measured, metas, list(fit_bundles), sigma, noise_abs, seed)
    if effect is None and not refit:
        f = runs.features_for(dict(base))
        q, g = runs.score(f)
        return FitResult("base", {}, g, 1, f, q)
    space = _Space.of(effect, refit, base)
    on = [b for b in (profile_bundles or []) if b in fit_bundles] or None  # the profile's bundles
    search = _Objective(runs, space, profiles, on)
    # the control grids its base parameters; a candidate its own, the base ones held at the
    # control's values and refined in turn with them
    n_own = len(space.names) - len(refit)
    _, _, nfev = grid_search(search, space.x0, max(1, max_evaluations), pinned=[False] * n_own
                             + [True] * len(refit), grid_dims=n_own or len(refit),
                             power=np.where(space.is_sq, 2.0, 1.0),
                             prefetch=partial(search.prefetch, workers) if workers > 1 else None)
    return search.result(effect.name if effect is not None else CONTROL, int(nfev))


Run = tuple[float, float, dict[str, Features]]  # chi²/N (FAILED if it failed), excess gap, features


@dataclass
class _Runs:
    """The fitting bundles' features at given parameters, each bundle simulated once per set of
    parameters that reach its run, and their score against the measurement."""

    simulate: Simulate
    measured: Mapping[str, Features]
    metas: Mapping[str, BundleMeta]
    fit_bundles: list[str]
    sigma: Mapping[str, pd.Series] | None
    noise_abs: Mapping[str, Mapping[str, float]] | None
    seed: int
    # a bundle's features by the parameters that reach its run: a "rig:name" of another rig
    # does not (simulation.py), so a probe of the bolted rig's re-fit, or the profile's runs of
    # the bar at values it has already tried, re-uses the bar runs instead of repeating them
    done: dict[tuple[str, tuple], Features] = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.sig = self.sigma if self.sigma is not None else sigmas(self.measured, {})
        self.rigs = {self.metas[b].rig for b in self.fit_bundles}

    def reaching(self, b: str, params: Mapping[str, float]) -> tuple:
        def reaches(k: str) -> bool:
            rig, scoped, _ = k.partition(":")
            return not scoped or rig == self.metas[b].rig or rig not in self.rigs
        return tuple(sorted((k, float(v)) for k, v in params.items() if reaches(k)))

    def features_for(self, params: Mapping[str, float], bundles: Sequence[str] | None = None
                     ) -> dict[str, Features]:
        want = list(self.fit_bundles if bundles is None else bundles)
        keys = {b: (b, self.reaching(b, params)) for b in want}
        todo = [b for b in want if keys[b] not in self.done]
        if todo:
            # a simulate of the whole fit set may take the parameters alone (tests, the control)
            out = (self.simulate(params) if bundles is None and len(todo) == len(want)
                   else self.simulate(params, todo))
            for b in todo:
                if b in out:
                    self.done[keys[b]] = simulated_bundle(out[b], self.metas[b], seed=self.seed,
                                                          noise_abs=(self.noise_abs or {}).get(b))[1]
        return {b: self.done[keys[b]] for b in want if keys[b] in self.done}

    def score(self, f: Mapping[str, Features], bundles: Sequence[str] | None = None
              ) -> tuple[float, float]:
        t = localise({b: self.measured[b] for b in (bundles or self.fit_bundles) if b in self.measured},
                     f, self.sig)
        z = t.z_se.to_numpy(dtype=float)
        z = z[np.isfinite(z)]
        return (float(np.mean(z * z)) if z.size else np.nan), excess_gap(z)

    def run(self, p: dict[str, float], bundles: Sequence[str] | None = None) -> Run:
        try:
            f = self.features_for(p, bundles)
        except (RuntimeError, ValueError) as e:  # a corner of the box the model cannot run
            self.failures.append(f"{p}: {e}")
            return FAILED, FAILED, {}
        q, g = self.score(f, bundles)
        return (q if np.isfinite(q) else FAILED), g, f


@dataclass
class _Space:
    """The searched parameters in the unit box. A scale-like parameter (positive range spanning
    a decade or more: stiffnesses, widths, forces) and the re-fitted base parameters in log; a
    magnitude from 0 (rise, sag, clearance, peak factor) on a square-root scale, value = lower +
    (upper - lower) u²: its range reaches 5-10x the typical value, so a linear 5-point grid put
    its first non-zero point at 2-4x a true sag (12.9 V/kJ against a grid step of 50) and the fit
    stayed at 0."""

    names: list[str]
    is_log: np.ndarray
    is_sq: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    x0: np.ndarray
    base: Mapping[str, float]
    flag: str | None

    @classmethod
    def of(cls, effect: Effect | None, refit: Mapping[str, tuple[float, float, float]],
           base: Mapping[str, float]) -> _Space:
        own = dict(effect.parameters) if effect is not None else {}
        is_log = np.array([lo_ > 0 and hi_ >= 10 * lo_ for _, lo_, hi_ in own.values()] + [True] * len(refit))
        is_sq = np.array([lo_ == 0 for _, lo_, _ in own.values()] + [False] * len(refit))
        bounds = [own[n] for n in own] + [refit[n] for n in refit]
        lo = np.array([np.log(b[1]) if lg else b[1] for b, lg in zip(bounds, is_log)])
        hi = np.array([np.log(b[2]) if lg else b[2] for b, lg in zip(bounds, is_log)])
        start = np.array([np.log(b[0]) if lg else b[0] for b, lg in zip(bounds, is_log)])
        x0 = (start - lo) / (hi - lo)
        x0 = np.where(is_sq, np.sqrt(np.clip(x0, 0, 1)), x0)
        return cls(list(own) + list(refit), is_log, is_sq, lo, hi, x0, base,
                   effect.flag if effect is not None else None)

    def params_of(self, u: np.ndarray) -> dict[str, float]:
        p = dict(self.base)
        if self.flag is not None:
            p[self.flag] = 1.0
        uc = np.clip(u, 0, 1)
        v = self.lo + np.where(self.is_sq, uc * uc, uc) * (self.hi - self.lo)
        p.update({n: float(np.exp(x) if lg else x) for n, x, lg in zip(self.names, v, self.is_log)})
        return p


@dataclass
class _Objective:
    """chi²/N at a point of the unit box, the profiled base parameters re-fitted there (comment
    at PROFILE_POINTS); every point evaluated once."""

    runs: _Runs
    space: _Space
    profiles: dict[str, float]
    on: list[str] | None  # the profile's bundles (None: all fitting bundles)
    cache: dict[tuple[float, ...], Run] = field(default_factory=dict)
    profiled: dict[tuple[float, ...], dict[str, float]] = field(default_factory=dict)

    def __call__(self, u: np.ndarray) -> float:
        key = tuple(np.round(np.clip(u, 0, 1), 6))
        if key not in self.cache:
            if not self.profiles:
                self.cache[key] = self.runs.run(self.space.params_of(np.array(key)))
            else:
                self.profiled[key], self.cache[key] = self.profile_run(self.space.params_of(np.array(key)))
        return self.cache[key][0]

    def prefetch(self, workers: int, points: list[np.ndarray]) -> None:
        with ThreadPoolExecutor(max_workers=workers) as pool:  # ctypes drops the GIL
            list(pool.map(self, points))

    def with_rigs(self, p: Mapping[str, float], chosen: Mapping[str, float]) -> dict[str, float]:
        """The profiled values, and a rig's own re-fitted value of a profiled parameter ("rig:name",
        effects.BASE_REFIT) scaled with it: the re-fit holds that rig's difference from the tool's
        calibrated value, so it moves with the re-calibration. Held instead, it overrode the
        profile on its rig: on the first set's clearance case the bolted runs kept the absorbed
        socket.k 12600 while the bar's went back to 15000."""
        out = dict(chosen)
        for k, v in p.items():
            _, _, n = k.partition(":")
            if n and n in chosen:
                out[k] = v * chosen[n] / self.profiles[n]
        return out

    def profile_one(self, p: dict[str, float], chosen: dict[str, float], name: str, v0: float,
                    points: np.ndarray, memo: dict[tuple[float, ...], Run]) -> tuple[float, Run]:
        """One profiled parameter's best value at p and that run: the grid v0 * points, then the
        vertex of the parabola through its best three points, once more if the first vertex lay
        outside them (a sharp chi² between two grid points, or beyond the grid's end: the
        calibration's value can be more than 2x off), the other profiled parameters at their
        `chosen` values, scored on the profile's bundles. `memo`: the runs at p on them so far,
        by the profiled parameters' values."""
        def at(xi: float) -> Run:
            values = {**chosen, name: xi}
            key = tuple(values[n] for n in self.profiles)
            if key not in memo:
                memo[key] = self.runs.run({**p, **self.with_rigs(p, values)}, self.on)
            return memo[key]

        x = [float(v) for v in v0 * points]
        runs = [at(xi) for xi in x]
        for _ in range(2):
            order = np.argsort([r[0] for r in runs])[:3]
            xs, qs = np.array(x)[order], np.array([runs[i][0] for i in order])
            if np.any(qs >= FAILED) or np.ptp(xs) <= 0:
                break
            a, b, _ = np.polyfit(xs, qs, 2)  # chi² is near quadratic in the value, not its log
            c0 = self.profiles[name]
            xv = float(np.clip(-b / (2 * a), c0 / PROFILE_RANGE, c0 * PROFILE_RANGE)) if a > 0 else np.nan
            if not np.isfinite(xv) or np.min(np.abs(np.array(x) - xv)) < 1e-3 * v0:
                break
            x.append(xv)
            runs.append(at(xv))
            if xs.min() <= xv <= xs.max():
                break
        i = int(np.argmin([r[0] for r in runs]))
        return x[i], runs[i]

    def profile_run(self, p: dict[str, float]) -> tuple[dict[str, float], Run]:
        """The profiled parameters' values at p and the run of all fitting bundles there. Each
        is profiled in turn on the profile's bundles from the values chosen before it; with more
        than one, a second pass re-profiles each on PROFILE_REFINE around its value (the first
        one was chosen with the others still at their calibrated values). Then the other fitting
        bundles run once with the chosen values."""
        chosen = dict(self.profiles)
        memo: dict[tuple[float, ...], Run] = {}
        best_run: Run = (FAILED, FAILED, {})
        passes = [PROFILE_POINTS] + ([PROFILE_REFINE] if len(self.profiles) > 1 else [])
        for points in passes:
            for name in self.profiles:
                chosen[name], best_run = self.profile_one(p, chosen, name, chosen[name], points, memo)
                if best_run[0] >= FAILED:
                    return chosen, best_run
        return chosen, (best_run if self.on is None else self.runs.run({**p, **self.with_rigs(p, chosen)}))

    def result(self, label: str, nfev: int) -> FitResult:
        """The best point searched, and for a profiled fit its magnitude-0 point: the grid's
        first point (the effect's lower bound, its base law, the rest at their starts), where a
        profiled candidate re-calibrates a base parameter too."""
        best = min(self.cache.items(), key=lambda kv: kv[1][0])
        if best[1][0] >= FAILED:
            raise ValueError(f"{label}: every fit evaluation failed, e.g. {self.runs.failures[0]}")
        p = self.space.params_of(np.array(best[0]))
        out = {n: p[n] for n in self.space.names}
        ref, ref_f = None, {}
        if self.profiles:
            out.update(self.with_rigs(p, self.profiled[best[0]]))
            x0 = self.space.x0
            zero = tuple(np.round(np.clip(np.where(np.arange(x0.size) == 0, 0.0, x0), 0, 1), 6))
            if zero in self.profiled and self.cache[zero][0] < FAILED:
                pz = self.space.params_of(np.array(zero))
                ref = {**{n: pz[n] for n in self.space.names}, **self.with_rigs(pz, self.profiled[zero])}
                ref_f = self.cache[zero][2]
        return FitResult(label, out, best[1][1], nfev, best[1][2], best[1][0], ref, ref_f)


FAILED = 1e12  # objective of a simulation that failed: worse than any real chi² / N
