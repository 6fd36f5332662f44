"""The candidate-fit stage of a diagnosis: the control (the base re-fit without an effect) and
every candidate effect fitted on the calibrate + diagnose bundles, each then predicted on the
holdout, checkpointed one by one. Which bundles a fit runs, and with how many evaluations, is
decided here; which candidate wins is ranking.py's."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import pandas as pd
from tqdm import tqdm

from ..cluster import Cluster
from ..measurement.bundle import BundleMeta
from ..measurement.case import Case
from .base import BaseRun
from .checkpoint import Checkpoint
from .effects import CONTROL, EFFECTS, refit_space
from .features import Features
from .fit import fit_effect
from .pipeline import simulated_bundle
from .progress import FitProgress
from .segmentation import Segmentation
from .simulation import DEFAULT_ENGINE, SimulationError, fmu_defaults

# a candidate's fit as saved: its features on every bundle, its parameters, its holdout
# segmentations and, for a profiled fit, the features of its magnitude-0 point; or why it failed
Fitted = tuple[dict[str, Features], dict[str, float], dict[str, Segmentation], dict[str, Features] | None]


@dataclass
class CandidateFits:
    """What every fit of one diagnosis shares: the measured side, the base calibration and its
    features, the rule's sigma, the simulator, the checkpoint, the re-fitted base parameters."""

    case: Case
    measured: Mapping[str, Features]
    metas: Mapping[str, BundleMeta]
    noise: Mapping[str, Mapping[str, float]]
    base: Mapping[str, Features]
    base_params: Mapping[str, float]
    sigma: Mapping[str, pd.Series]
    simulate: Callable
    ckpt: Checkpoint
    max_evaluations: int
    refit: dict[str, tuple[float, float, float]]
    workers: int = 2
    progress: bool = True
    status: FitProgress = field(default_factory=FitProgress)
    missing: list[str] = field(default_factory=list)
    control: dict | None = None
    segmentations: dict[str, dict[str, Segmentation]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.fit_b = [b for b in self.case.names("calibrate", "diagnose") if b in self.measured]
        self.hold = [b for b in self.case.holdout if b in self.measured]
        self.refit_rigs = {k.split(":", 1)[0] for k in self.refit}

    def acting(self, rigs: set[str], bundles: list[str]) -> tuple[list[str], dict[str, Features]]:
        """The bundles on rigs the fit can change, and the base features of the others: a run
        on a rig neither the effect nor the re-fit acts on is the base run (the FMU drops
        parameters it does not have), so it is not simulated again."""
        on = [b for b in bundles if self.metas[b].rig in rigs]
        return on, {b: self.base[b] for b in bundles if b not in on and b in self.base}

    def budget(self, fit_on: list[str], n_own: int = 1, n_refit: int = 0) -> int:
        """max_evaluations counts simulations of all fitting bundles: a fit that simulates
        only some of them (the others are base runs) gets as many more evaluations as that
        saves, e.g. 3x for an effect of the bolted rig alone; and at least max_evaluations
        per own parameter and half that per re-fitted base one. Six for two parameters is a
        3-point grid on each and nothing else: the anvil torsion mode, which acts on both
        rigs, stopped on that cross at the grid's k_t and jaw_fraction's bound on both
        benchmark sets; with 12, its re-fitted bolt-head inertia never moved from the
        control's value, which had absorbed part of the mode (0.68 of the truth); with 18
        it reached 0.81 and the fit's chi²/N went from 20.0 to 14.9 (24 found the same).
        Not max_evaluations per re-fitted one as well (tried on the first benchmark set,
        benchmarks/README.md): its TFP case came right (the fit's rise 0.094 -> 0.152, truth
        0.22), but every case took 5-37 % longer (the anvil's 652 s; ex_none 17 min against
        12.8, its bolted runs are the slow ones) and the anvil fit, better on the fitting
        bundles, kept less of the holdout (reduction 0.72 -> 0.51, two runners-up within
        its margin)."""
        m = self.max_evaluations
        return max(1, m * len(self.fit_b) // max(1, len(fit_on)), m * n_own + m // 2 * n_refit)

    def holdout_run(self, params: Mapping[str, float], bundles: list[str]
                    ) -> tuple[dict[str, Segmentation], dict[str, Features]]:
        """Segmentations and features of the holdout `bundles` simulated with `params`."""
        segs, feats = {}, {}
        for b, out in self.simulate(params, bundles).items():
            segs[b], feats[b] = simulated_bundle(out, self.metas[b], noise_abs=self.noise[b])
        return segs, feats

    def _fit(self, effect: object, fit_on: list[str], params: Mapping[str, float], **kw: object):  # noqa: ANN202
        return fit_effect(effect, lambda p, bs=None: self.simulate(p, bs or fit_on), self.measured,
                          self.metas, fit_on, params, noise_abs=self.noise, sigma=self.sigma, **kw)

    def fit_control(self) -> None:
        """The control first (checkpointed): the same base re-fit, no effect; candidates start
        from its values. A failing control leaves the candidates without base re-fit."""
        saved = self.ckpt.load("control") if self.refit else None
        if saved is not None:
            self.control, segs0, self.refit, self.refit_rigs, ctl_missing = saved
            if segs0 is not None:  # None: the control had failed
                self.segmentations[CONTROL] = segs0
            self.missing += ctl_missing
            return
        if not self.refit:
            return
        bar = tqdm(total=1, desc=f"control {CONTROL} ({', '.join(self.refit)})", disable=not self.progress)
        self.status.bar = None if bar.disable else bar
        n0 = len(self.missing)
        try:
            fit_on, kept = self.acting(self.refit_rigs, self.fit_b)
            hold_on, kept_h = self.acting(self.refit_rigs, self.hold)
            res = self._fit(None, fit_on, self.base_params, max_evaluations=self.budget(fit_on),
                            refit=self.refit, workers=self.workers)
            self.segmentations[CONTROL], hold_f = self.holdout_run({**self.base_params, **res.parameters},
                                                                   hold_on)
            self.control = {"parameters": res.parameters, "chi2_fit": res.chi2_per_row,
                            "features": {**kept, **kept_h, **res.features, **hold_f}}
            self.refit = {n: (res.parameters[n], lo, hi) for n, (_, lo, hi) in self.refit.items()}
        except (SimulationError, ValueError) as e:
            self.missing.append(f"base re-fit control failed ({e}): candidates fitted without base re-fit")
            self.refit, self.refit_rigs = {}, set()
        self.ckpt.save("control", (self.control, self.segmentations.get(CONTROL), self.refit,
                                   self.refit_rigs, self.missing[n0:]))
        bar.update(1)
        self.status.bar = None
        bar.close()

    def best_control(self, fitted: list[Mapping[str, float]]) -> None:
        """The control at its own re-fitted base values or at any candidate's, whichever fits
        the fitting bundles best, without an effect. A candidate's search refines the same
        base parameters with a budget of its own; where it finds better values, the control
        could have had them too, and the candidate must not be credited with them. On
        ex_stribeck the hand reaction, at the same grip as before, moved the control's
        bolt-head inertia off its bound (3.6e-5 against 3e-5) and became significant by 163
        holdout delta chi², with the hand itself doing nothing at the socket."""
        ctl, names = self.control, list(self.refit)
        fit_on, kept = self.acting(self.refit_rigs, self.fit_b)
        hold_on, kept_h = self.acting(self.refit_rigs, self.hold)
        own = tuple(ctl["parameters"][k] for k in names)
        values = [v for v in dict.fromkeys(tuple(f.get(k, ctl["parameters"][k]) for k in names)
                                           for f in fitted) if v != own]

        def at(v: tuple[float, ...]) -> tuple[float, dict[str, float], dict[str, Features]]:
            try:
                r = self._fit(None, fit_on, {**self.base_params, **dict(zip(names, v))})
            except (SimulationError, ValueError):  # a corner only the candidate's effect runs in
                return float("inf"), dict(zip(names, v)), {}
            return r.chi2_per_row, dict(zip(names, v)), r.features

        with ThreadPoolExecutor(max_workers=max(1, self.workers)) as pool:  # ctypes drops the GIL
            runs = list(pool.map(at, values))
        best = min(runs, key=lambda r: r[0], default=None)
        if best is None or not best[0] < ctl["chi2_fit"]:
            return
        self.segmentations[CONTROL], hold_f = self.holdout_run({**self.base_params, **best[1]}, hold_on)
        self.control = {"parameters": best[1], "chi2_fit": best[0],
                        "features": {**kept, **kept_h, **best[2], **hold_f}}

    def plan(self, name: str) -> tuple[list[str], dict[str, Features], list[tuple[str, float]], int]:
        """A candidate's fitting bundles (those on rigs it or the re-fit acts on), the base
        features of the others, its profiled parameters and its budget."""
        eff = EFFECTS[name]
        fit_on, kept = self.acting(set(eff.rigs) | self.refit_rigs, self.fit_b)
        # only a calibrated value can have absorbed the effect (fit.py, above PROFILE_POINTS);
        # it is re-calibrated on the calibrate bundles with the effect on
        prof = [(n, float(self.base_params[n])) for n in eff.profile if n in self.base_params]
        # a profiled evaluation is itself a fit of the profiled parameters (7-17 runs of
        # the calibrate bundles): the re-fitted ones are not counted there
        n_refit = 0 if prof else len(self.refit)
        return fit_on, kept, prof, self.budget(fit_on, len(eff.parameters), n_refit)

    def cost(self, name: str) -> int:
        """Bundle simulations a candidate's fit is expected to take: its budget times the
        bundles it runs, and a profiled evaluation's profile (about 7 runs of the calibrate
        bundles per profiled parameter)."""
        fit_on, _, prof, n_eval = self.plan(name)
        return n_eval * (len(fit_on) + 7 * len(prof) * len(self.case.calibrate))

    def fit_all(self, names: list[str], cluster: Cluster) -> dict[str, Fitted | str]:
        """Every candidate's fit (or why it failed), from the checkpoint where it was finished
        before, the others on `cluster` (cluster.py), started in `names`' order, each
        checkpointed here as it arrives. A candidate whose worker died twice (a crashing FMU)
        fails alone, and is not checkpointed: a resumed run tries it again."""
        out: dict[str, Fitted | str] = {}
        for name in names:
            saved = self.ckpt.load(f"candidate_{name}")
            if saved is not None:
                out[name] = saved[1]
        todo = [n for n in names if n not in out]
        bar = tqdm(total=len(names), initial=len(out), desc="candidate effects",
                   disable=not self.progress)
        self.status.bar = None if bar.disable else bar
        for name, result, lasting in self._fits(todo, cluster):
            if lasting:
                self.ckpt.save(f"candidate_{name}", (name, result))
            out[name] = result
            self.status.finished(name)
            bar.update(1)
        self.status.bar = None
        bar.close()
        return {n: out[n] for n in names}

    def _fits(self, names: list[str], cluster: Cluster
              ) -> Iterator[tuple[str, Fitted | str, bool]]:
        """(name, fit or why it failed, whether that lasts: False for a worker that died)."""
        client = cluster.client
        if client is None:
            for n in names:
                self.status.started(n)
                yield (*self.fit_one(n), True)
            return
        from distributed import as_completed

        shared = client.scatter(self, broadcast=True)  # the measured data go once per worker
        # as many in flight as there are workers, the next submitted when one arrives: the
        # candidates start in `names`' order (Dask's own priorities do not keep it)
        n_workers = len(client.scheduler_info().get("workers", {})) or cluster.workers
        queued, futures = list(names), {}

        def submit() -> Any:
            name = queued.pop(0)
            self.status.started(name)
            fut = client.submit(_fit_one, shared, name, key=f"candidate-{name}-{id(self)}",
                                pure=False)
            futures[fut] = name
            return fut

        running = as_completed([submit() for _ in range(min(n_workers, len(queued)))])
        for fut in running:
            name = futures[fut]
            # the result is fetched before its worker is given the next fit: a worker that a
            # later fit crashes then cannot take a finished fit down with it
            try:
                done = (*fut.result(), True)
            except Exception as e:  # noqa: BLE001 - the worker died (a crashing FMU) twice
                done = name, f"{name}: fit failed: its worker died ({type(e).__name__}: {e})", False
            if queued:
                running.add(submit())
            yield done

    def fit_one(self, name: str) -> tuple[str, Fitted | str]:
        eff = EFFECTS[name]
        try:
            fit_on, kept, prof, n_eval = self.plan(name)
            hold_on, kept_h = self.acting(set(eff.rigs) | self.refit_rigs, self.hold)
            res = self._fit(eff, fit_on, self.base_params, max_evaluations=n_eval, refit=self.refit,
                            profile=prof, profile_bundles=self.case.calibrate)
            segs, hold_f = self.holdout_run(eff.on(self.base_params, res.parameters), hold_on)
            feats = {**kept, **kept_h, **res.features, **hold_f}
            ref = None
            if res.reference is not None:  # the magnitude-0 point of a profiled fit (ranking.py)
                _, zero = self.holdout_run(eff.on(self.base_params, res.reference), hold_on)
                ref = {**kept, **kept_h, **res.reference_features, **zero}
            return name, (feats, res.parameters, segs, ref)
        except (SimulationError, ValueError) as e:
            return name, f"{name}: fit failed: {e}"

    def __getstate__(self) -> dict:
        """What a worker needs: no checkpoint (the caller saves) and no progress bar."""
        return {**self.__dict__, "ckpt": None, "progress": False}

    def holdout_of(self, name: str) -> Callable[[Mapping[str, float]], dict[str, Features]]:
        """The holdout prediction of candidate `name` at its own parameters `p` (stability.py)."""
        eff = EFFECTS[name]
        hold_on, _ = self.acting(set(eff.rigs) | self.refit_rigs, self.hold)
        return lambda p: self.holdout_run(eff.on(self.base_params, p), hold_on)[1]


@dataclass
class CandidateResults:
    """What the candidate stage gives: the fits' shared state (control, segmentations) and,
    per candidate that was fitted, its features on every bundle, its parameters and, for a
    profiled fit, the features of its magnitude-0 point."""

    fits: CandidateFits
    features: dict[str, dict[str, Features]] = field(default_factory=dict)
    parameters: dict[str, dict[str, float]] = field(default_factory=dict)
    references: dict[str, dict[str, Features]] = field(default_factory=dict)


def refit_of(rigs: set[str], base_params: Mapping[str, float], engine: str
             ) -> dict[str, tuple[float, float, float]]:
    """The base parameters every fit of these rigs re-fits (effects.BASE_REFIT), with bounds."""
    defaults: dict[str, float] = {}
    for rig in rigs:
        defaults.update(fmu_defaults(rig, engine=engine))
    return refit_space(rigs, base_params, defaults)


def fit_candidates(case: Case, measured: Mapping[str, Features], metas: Mapping[str, BundleMeta],
                   noise: Mapping[str, Mapping[str, float]], base: BaseRun,
                   sigma: Mapping[str, pd.Series], names: list[str], missing: list[str], *,
                   rigs: set[str], status: FitProgress, max_evaluations: int, refit_base: bool,
                   workers: int, scheduler: str, progress: bool) -> CandidateResults:
    """The control, then every candidate of `names` (the costliest first, so that no worker
    idles at the end while one long fit runs alone) on the `scheduler`'s cluster, then the
    control at the best base values any fit found (CandidateFits.best_control). `rigs`: those
    of the fitting bundles, whose base structure the fits re-fit."""
    refit = (refit_of(rigs, base.parameters, getattr(base.simulate, "engine", DEFAULT_ENGINE))
             if refit_base else {})
    fits = CandidateFits(case, measured, metas, noise, base.features, base.parameters, sigma,
                         status.counting(base.simulate), base.ckpt, max_evaluations, refit,
                         workers=workers, progress=progress, status=status, missing=missing)
    fits.fit_control()
    with Cluster(scheduler, workers) as cluster:
        done = fits.fit_all(sorted(names, key=fits.cost, reverse=True), cluster)
    out = CandidateResults(fits)
    for name in names:
        if isinstance(done[name], str):
            missing.append(done[name])
            continue
        out.features[name], out.parameters[name], fits.segmentations[name], ref = done[name]
        if ref is not None:
            out.references[name] = ref
    if fits.control and out.features:
        fits.best_control([out.parameters[n] for n in names if n in out.parameters])
    return out


def _fit_one(fits: CandidateFits, name: str) -> tuple[str, Fitted | str]:
    """A worker's task: one candidate's fit."""
    return fits.fit_one(name)
