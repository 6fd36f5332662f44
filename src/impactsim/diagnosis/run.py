"""`impactsim diagnose CASE_DIR --out OUT_DIR`: read the case, locate the gap, rank the candidate
effects, write diagnosis.json + report.html. Input the tool cannot read stops the run before
anything is simulated (inputs.py); a later step that cannot be done (a failing calibration or
simulation, no fitting) is listed in the report, which is then marked partial.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm import tqdm

from ..measurement.case import Case
from . import report
from .checkpoint import Checkpoint, signature
from .effects import CONTROL, EFFECTS, refit_space
from .features import Features
from .fit import fit_effect
from .inputs import read_inputs
from .localisation import gap, localise
from .pipeline import SIGNALS, bundle_features, simulated_bundle
from .progress import FitProgress
from .ranking import rank_candidates
from .replicates import replicated
from .results import Outcome, finish
from .segmentation import Segmentation
from .simulation import RIG_FMU, RTOL, BundleRun, FmuSimulator, SimulationError, fmu_defaults
from .stability import PERTURBATIONS, verdict_stability
from .stats import sigmas

SimulatorFactory = Callable[[Case], Callable]
# (case, simulate) -> fitted base parameters (a mapping, or an object with .parameters,
# .calibrated_on, .kept, .targets, .before, .after, .notes such as calibration.bundles'
# BundleCalibration); it must only use the case's calibrate bundles. The default of
# `impactsim diagnose` is base_calibration.BaseCalibrator.
Calibrator = Callable[[Case, Callable], object]


def noise_levels(case: Case) -> dict[str, dict[str, float]]:
    """Sensor noise standard deviation of each measured signal [its unit], from first differences
    (robust: 1.4826 MAD / sqrt 2; the examples' noise is white after the filter, lag-1
    autocorrelation < 0.05), so simulated signals get the same noise floor."""
    out = {}
    for name, b in case.bundles.items():
        lv = {}
        for c in SIGNALS:
            if c in b.data.columns:
                y = b.data[c].to_numpy()
                d = np.diff(y)
                sigma = 1.4826 * np.median(np.abs(d - np.median(d))) / np.sqrt(2)
                lv[c] = float(sigma)
        out[name] = lv
    return out


def default_simulator(case: Case, *, jaw_scatter: float = 0.0, replicates: int = 1,
                      seed: int = 0, rtol: float = RTOL) -> FmuSimulator:
    """One run per bundle of the bundle's duration, at the solver tolerance `rtol`. With
    `jaw_scatter` > 0 the jaw contact's per-passage scatter is on with that log-normal sigma, and
    every bar bundle is simulated `replicates` times with different phases and pooled
    (replicates.py); the phases, drawn from `seed`, are the same at every parameter value. A
    bolted bundle runs once: its record is one whole tightening, and its runs are the costlier
    ones."""
    runs = {n: BundleRun(b.meta.rig, b.meta.speed, float(b.data.time_s.iloc[-1]))
            for n, b in case.bundles.items()}
    if jaw_scatter > 0:
        runs = replicated(runs, {"hopkinson_bar": replicates}, jaw_scatter, seed)
    return FmuSimulator(runs, rtol=rtol)


def diagnose(case_dir: Path, out_dir: Path, *, simulator_factory: SimulatorFactory | None = default_simulator,
             calibrator: Calibrator | None = None,
             reference: Path | None = None, fit: bool = True, max_evaluations: int = 6,
             effects: list[str] | None = None, n_boot: int = 200, progress: bool = True,
             workers: int = 2, refit_base: bool = True, resume: bool = False,
             stability: bool = True, skip_bad_bundles: bool = False) -> Outcome:
    """Run the diagnosis of `case_dir` into `out_dir`. `reference`: instead of simulating, compare
    against the measured bundles of another case with the same bundle names (a sanity check of the
    localisation; no ranking then). `refit_base`: candidates re-fit the declared base parameters
    of the fitting bundles' rigs (effects.BASE_REFIT) and are judged against the control that
    re-fits only those. The calibration, the control and each candidate fit are checkpointed in
    `out_dir/checkpoint/` as they finish; `resume`: take the finished ones from there
    (checkpoint.py; CheckpointError if they were made with other inputs). `stability`: the best
    candidate's holdout predicted again at its parameters changed by a few parts in 1e5
    (stability.py; it informs the report and does not change the verdict). The case is read
    and every measured bundle's features computed before anything else (inputs.py): a case with
    any unreadable bundle raises `InputErrors` and nothing is written, unless
    `skip_bad_bundles`, which leaves those bundles out and names them first in the report."""
    # absolute before anything runs: nothing later may depend on the working directory
    case_dir, out_dir = Path(case_dir).resolve(), Path(out_dir).resolve()
    inputs = read_inputs(case_dir, reference=Path(reference).resolve() if reference else None,
                         skip_bad_bundles=skip_bad_bundles, progress=progress)
    case, measured, msegs = inputs.case, inputs.measured, inputs.segmentations
    missing: list[str] = list(inputs.notes)
    metas = {n: b.meta for n, b in case.bundles.items()}
    noise = noise_levels(case)

    base: dict[str, Features] = {}
    bsegs: dict[str, Segmentation] = {}
    simulate = None
    ckpt: Checkpoint | None = None
    base_label = "base"
    base_params: dict[str, float] = {}
    calibrated_on: list[str] = []
    calibration: dict = {}
    if inputs.reference is not None:
        ref = inputs.reference
        for name, b in ref.bundles.items():
            if name in measured:
                bsegs[name], base[name] = bundle_features(b)
        base_label = f"reference {ref.name}"
        missing.append(f"compared against the measured case {ref.name} instead of a simulation: "
                       "no calibration, no candidate ranking")
        fit = False
    elif simulator_factory is None:
        missing.append("no simulator: localisation and ranking need simulated bundles")
    else:
        simulate = simulator_factory(case)
        options = {"simulator": _describe(simulate), "calibrator": _describe(calibrator), "fit": fit,
                   "max_evaluations": max_evaluations, "effects": effects, "n_boot": n_boot,
                   "refit_base": refit_base}
        sig = signature(case_dir, _fmus_of(simulate), options, exclude=out_dir)
        ckpt = Checkpoint(out_dir / "checkpoint", sig, resume=resume)
        if resume and ckpt.done() and progress:
            tqdm.write(f"resuming from {ckpt.folder}: {', '.join(ckpt.done())} already done")
        saved, n0 = ckpt.load("calibration"), len(missing)
        if saved is not None:
            base_params, calibrated_on, calibration, cal_missing = saved
            missing += cal_missing
        elif calibrator is None:
            missing.append("base model not re-calibrated on the calibrate bundles (no calibrator, e.g. "
                           "--no-calibrate): FMU default parameters are the base")
        else:
            try:
                cal = calibrator(case, simulate)
                # a plain mapping, or a calibration result that says what it used and kept
                base_params = dict(getattr(cal, "parameters", cal))
                calibrated_on = list(getattr(cal, "calibrated_on", case.calibrate))
                if hasattr(cal, "kept"):
                    calibration = {"kept": list(cal.kept), "targets": cal.targets,
                                   "features_before": cal.before, "features_after": cal.after,
                                   "simulated_runs": cal.simulated_runs, "notes": list(cal.notes)}
            except Exception as e:  # noqa: BLE001 - any calibration failure ends in a partial report
                missing.append(f"base calibration failed ({type(e).__name__}: {e}): FMU defaults used")
        if saved is None:
            ckpt.save("calibration", (base_params, calibrated_on, calibration, missing[n0:]))
        try:
            sims = simulate(base_params)
            for name, out in tqdm(sims.items(), desc="base features", disable=not progress):
                if name in measured:
                    bsegs[name], base[name] = simulated_bundle(out, metas[name], noise_abs=noise[name])
        except (SimulationError, ValueError) as e:
            missing.append(f"base simulation failed: {e}")
            simulate = None
    # sigma of every row from the measurement and the base simulation, fixed for all candidates
    sigma_base = sigmas(measured, base)
    loc = localise(measured, base, sigma_base)
    gaps = {r: gap(loc, case.names(r)) for r in report.SETS}

    ranking = None
    verdict = "none"
    stab: dict | None = None
    control: dict | None = None
    cand_tables: dict[str, pd.DataFrame] = {}
    csegs: dict[str, dict[str, Segmentation]] = {}
    if fit and simulate is not None:
        status = FitProgress()
        simulate = status.counting(simulate)
        fit_b = [b for b in case.names("calibrate", "diagnose") if b in measured]
        hold = [b for b in case.holdout if b in measured]
        cands, params = {}, {}
        names = effects or list(EFFECTS)
        rigs = {metas[b].rig for b in fit_b}
        for name in [n for n in names if not rigs & set(EFFECTS[n].rigs)]:
            missing.append(f"{name}: acts on no fitting bundle's rig, not tried")
        names = [n for n in names if rigs & set(EFFECTS[n].rigs)]
        refit: dict[str, tuple[float, float, float]] = {}
        if refit_base:
            defaults: dict[str, float] = {}
            for rig in rigs:
                defaults.update(fmu_defaults(rig))
            refit = refit_space(rigs, base_params, defaults)
        def acting(rigs_: set[str], bundles: list[str]) -> tuple[list[str], dict[str, Features]]:
            """The bundles on rigs the fit can change, and the base features of the others: a run
            on a rig neither the effect nor the re-fit acts on is the base run (the FMU drops
            parameters it does not have), so it is not simulated again."""
            on = [b for b in bundles if metas[b].rig in rigs_]
            return on, {b: base[b] for b in bundles if b not in on and b in base}

        def budget(fit_on: list[str], n_own: int = 1, n_refit: int = 0) -> int:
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
            return max(1, max_evaluations * len(fit_b) // max(1, len(fit_on)),
                       max_evaluations * n_own + max_evaluations // 2 * n_refit)

        def holdout_run(params: Mapping[str, float], bundles: list[str]
                        ) -> tuple[dict[str, Segmentation], dict[str, Features]]:
            """Segmentations and features of the holdout `bundles` simulated with `params`."""
            segs, feats = {}, {}
            for b, out in simulate(params, bundles).items():
                segs[b], feats[b] = simulated_bundle(out, metas[b], noise_abs=noise[b])
            return segs, feats

        def best_control(ctl: dict, fitted: list[Mapping[str, float]], names_: list[str]) -> dict:
            """The control at its own re-fitted base values or at any candidate's, whichever fits
            the fitting bundles best, without an effect. A candidate's search refines the same
            base parameters with a budget of its own; where it finds better values, the control
            could have had them too, and the candidate must not be credited with them. On
            ex_stribeck the hand reaction, at the same grip as before, moved the control's
            bolt-head inertia off its bound (3.6e-5 against 3e-5) and became significant by 163
            holdout delta chi², with the hand itself doing nothing at the socket."""
            fit_on, kept = acting(refit_rigs, fit_b)
            hold_on, kept_h = acting(refit_rigs, hold)
            own = tuple(ctl["parameters"][k] for k in names_)
            values = [v for v in dict.fromkeys(tuple(f.get(k, ctl["parameters"][k]) for k in names_)
                                               for f in fitted) if v != own]

            def at(v: tuple[float, ...]) -> tuple[float, dict[str, float], dict[str, Features]]:
                try:
                    r = fit_effect(None, lambda p, bs=None: simulate(p, bs or fit_on), measured, metas,
                                   fit_on, {**base_params, **dict(zip(names_, v))}, noise_abs=noise,
                                   sigma=sigma_base)
                except (SimulationError, ValueError):  # a corner only the candidate's effect runs in
                    return float("inf"), dict(zip(names_, v)), {}
                return r.chi2_per_row, dict(zip(names_, v)), r.features

            with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:  # ctypes drops the GIL
                runs = list(pool.map(at, values))
            best = min(runs, key=lambda r: r[0], default=None)
            if best is None or not best[0] < ctl["chi2_fit"]:
                return ctl
            csegs[CONTROL], hold_f = holdout_run({**base_params, **best[1]}, hold_on)
            return {"parameters": best[1], "chi2_fit": best[0],
                    "features": {**kept, **kept_h, **best[2], **hold_f}}

        refit_rigs = {k.split(":", 1)[0] for k in refit}
        saved = ckpt.load("control") if refit else None
        if saved is not None:
            control, segs0, refit, refit_rigs, ctl_missing = saved
            if segs0 is not None:  # None: the control had failed
                csegs[CONTROL] = segs0
            missing += ctl_missing
        elif refit:
            # the control first: the same base re-fit, no effect; candidates start from its values
            bar0 = tqdm(total=1, desc=f"control {CONTROL} ({', '.join(refit)})", disable=not progress)
            status.bar = None if bar0.disable else bar0
            n0 = len(missing)
            try:
                fit_on, kept = acting(refit_rigs, fit_b)
                hold_on, kept_h = acting(refit_rigs, hold)
                res0 = fit_effect(None, lambda p, bs=None: simulate(p, bs or fit_on), measured, metas, fit_on,
                                  base_params, max_evaluations=budget(fit_on), noise_abs=noise,
                                  refit=refit, sigma=sigma_base, workers=workers)
                csegs[CONTROL], hold_f = holdout_run({**base_params, **res0.parameters}, hold_on)
                control = {"parameters": res0.parameters, "chi2_fit": res0.chi2_per_row,
                           "features": {**kept, **kept_h, **res0.features, **hold_f}}
                refit = {n: (res0.parameters[n], lo, hi) for n, (_, lo, hi) in refit.items()}
            except (SimulationError, ValueError) as e:
                missing.append(f"base re-fit control failed ({e}): candidates fitted without base re-fit")
                refit = {}
                refit_rigs = set()
            ckpt.save("control", (control, csegs.get(CONTROL), refit, refit_rigs, missing[n0:]))
            bar0.update(1)
            status.bar = None
            bar0.close()

        def plan(name: str) -> tuple[list[str], dict[str, Features], list[tuple[str, float]], int]:
            """A candidate's fitting bundles (those on rigs it or the re-fit acts on), the base
            features of the others, its profiled parameters and its budget."""
            eff = EFFECTS[name]
            fit_on, kept = acting(set(eff.rigs) | refit_rigs, fit_b)
            # only a calibrated value can have absorbed the effect (fit.py, above PROFILE_POINTS);
            # it is re-calibrated on the calibrate bundles with the effect on
            prof = [(n, float(base_params[n])) for n in eff.profile if n in base_params]
            # a profiled evaluation is itself a fit of the profiled parameters (7-17 runs of
            # the calibrate bundles): the re-fitted ones are not counted there
            n_refit = 0 if prof else len(refit)
            return fit_on, kept, prof, budget(fit_on, len(eff.parameters), n_refit)

        def try_one(name: str) -> tuple[str, object]:
            saved = ckpt.load(f"candidate_{name}")
            if saved is None:
                status.started(name)
                try:
                    saved = fit_one(name)
                finally:
                    status.finished(name)
                ckpt.save(f"candidate_{name}", saved)
            return saved

        def fit_one(name: str) -> tuple[str, object]:
            eff = EFFECTS[name]
            try:
                fit_on, kept, prof, n_eval = plan(name)
                hold_on, kept_h = acting(set(eff.rigs) | refit_rigs, hold)
                res = fit_effect(eff, lambda p, bs=None: simulate(p, bs or fit_on), measured, metas, fit_on,
                                 base_params, max_evaluations=n_eval, noise_abs=noise, refit=refit,
                                 sigma=sigma_base, profile=prof, profile_bundles=case.calibrate)
                segs, hold_f = holdout_run({**base_params, eff.flag: 1.0, **res.parameters}, hold_on)
                feats = {**kept, **kept_h, **res.features, **hold_f}
                ref = None
                if res.reference is not None:  # the magnitude-0 point of a profiled fit (ranking.py)
                    _, zero = holdout_run({**base_params, eff.flag: 1.0, **res.reference}, hold_on)
                    ref = {**kept, **kept_h, **res.reference_features, **zero}
                return name, (feats, res.parameters, segs, ref)
            except (SimulationError, ValueError) as e:
                return name, f"{name}: fit failed: {e}"

        def cost(name: str) -> int:
            """Bundle simulations a candidate's fit is expected to take: its budget times the
            bundles it runs, and a profiled evaluation's profile (about 7 runs of the calibrate
            bundles per profiled parameter)."""
            fit_on, _, prof, n_eval = plan(name)
            return n_eval * (len(fit_on) + 7 * len(prof) * len(case.calibrate))

        def stability_of(name: str) -> dict:
            """stability.py for `name`, ranked as rank_candidates ranks it (alone: its row does
            not depend on the other candidates)."""
            eff = EFFECTS[name]
            hold_on, _ = acting(set(eff.rigs) | refit_rigs, hold)
            bar = tqdm(total=len(PERTURBATIONS), desc=f"stability of {name}", disable=not progress)

            def predict(p: Mapping[str, float]) -> dict[str, Features]:
                f = holdout_run({**base_params, eff.flag: 1.0, **p}, hold_on)[1]
                bar.update(1)
                return f

            def rank_one(f: Mapping[str, Features]) -> pd.Series:
                return rank_candidates(measured, base, {name: f}, diagnose=case.diagnose, holdout=hold,
                                       parameters={name: params[name]}, n_boot=n_boot, sigma=sigma_base,
                                       control=control["features"] if control else None,
                                       references={name: refs[name]} if name in refs else None).table.iloc[0]
            try:
                return verdict_stability(name, params[name], predict, rank_one, cands[name])
            finally:
                bar.close()

        refs: dict[str, dict[str, Features]] = {}
        # the costliest fits first, so that no worker idles at the end while one long fit runs
        # alone (the clearance, with two profiled parameters, had started last)
        done = dict(_parallel(try_one, sorted(names, key=cost, reverse=True), workers, progress, status))
        for name, out in ((n, done[n]) for n in names):
            if isinstance(out, str):
                missing.append(out)
            else:
                cands[name], params[name], csegs[name], ref = out
                if ref is not None:
                    refs[name] = ref
        if control and cands:
            control = best_control(control, [params[n] for n in names if n in params], list(refit))
        if cands:
            rk = rank_candidates(measured, base, cands, diagnose=case.diagnose, holdout=hold,
                                 parameters=params, n_boot=n_boot, sigma=sigma_base,
                                 control=control["features"] if control else None, references=refs)
            ranking, verdict = rk.table, rk.verdict
            cand_tables = {n: localise(measured, f, sigma_base) for n, f in cands.items()}
            if control:
                cand_tables[CONTROL] = localise(measured, control["features"], sigma_base)
                control["gap"] = {r: gap(cand_tables[CONTROL], case.names(r)) for r in report.SETS}
            top = str(ranking.effect.iloc[0])
            if stability and top in cands:
                try:
                    stab = stability_of(top)
                except (SimulationError, ValueError) as e:
                    missing.append(f"stability of {top} not checked: {e}")
    elif simulate is not None:
        missing.append("candidate effects not fitted (--no-fit)")
    out = finish(out_dir, case.name, case, measured, msegs, loc, ranking, verdict, missing,
                 {base_label: bsegs, **({verdict: csegs[verdict]} if verdict in csegs else {})},
                 gaps=gaps, cand_tables=cand_tables, base_params=base_params,
                 calibrated_on=calibrated_on, calibration=calibration, control=control,
                 stability=stab, left_out=inputs.left_out)
    if ckpt is not None:  # the report holds everything now
        ckpt.remove()
    return out


def _fmus_of(simulate: object) -> list[Path]:
    """The FMU files a simulator runs (none known for other simulators than FmuSimulator)."""
    if isinstance(simulate, FmuSimulator):
        return [simulate.fmu_dir / RIG_FMU[r.rig] for r in simulate.runs.values()]
    return []


def _describe(obj: object) -> str:
    """A simulator or calibrator as far as it decides results: its type and settings, not how
    many workers it uses or whether it shows progress."""
    if obj is None:
        return "none"
    if dataclasses.is_dataclass(obj):
        fields = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)
                  if f.name not in ("progress", "workers")}
        return f"{type(obj).__qualname__}({fields!r})"
    return f"{getattr(obj, '__module__', '')}.{getattr(obj, '__qualname__', type(obj).__qualname__)}"


def _parallel(fn: Callable, items: list[str], workers: int, progress: bool,
              status: FitProgress | None = None) -> list:
    """fn over items on Dask's threaded scheduler (the FMU runs are C code called through ctypes,
    which releases the GIL, so candidate fits overlap), started in the items' order, with a tqdm
    bar per finished item (and `status` on it)."""
    import dask
    from dask.callbacks import Callback

    bar = tqdm(total=len(items), desc="candidate effects", disable=not progress)
    if status is not None and not bar.disable:
        status.bar = bar
        status.show()

    class _Bar(Callback):
        def _posttask(self, key, result, dsk, state, id):  # noqa: A002, ANN001 - dask's signature
            if str(key[0] if isinstance(key, tuple) else key).startswith("try_one"):
                bar.update(1)

    # the threaded scheduler starts independent tasks by descending key: the first item gets
    # the largest, so they start in the items' order
    tasks = [dask.delayed(fn)(it, dask_key_name=f"try_one-{len(items) - i:03d}")
             for i, it in enumerate(items)]
    with _Bar():
        out = dask.compute(*tasks, scheduler="threads", num_workers=max(1, workers))
    if status is not None:
        status.bar = None
    bar.close()
    return list(out)
