"""`impactsim diagnose CASE_DIR --out OUT_DIR`: read the case, locate the gap, rank the candidate
effects, write diagnosis.json + report.html. Input the tool cannot read stops the run before
anything is simulated (inputs.py); a later step that cannot be done (a failing calibration or
simulation, no fitting) is listed in the report, which is then marked partial.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd
from tqdm import tqdm

from ..cluster import Cluster
from ..measurement.case import Case
from ..measurement.chain import noise_floor
from ..measurement.peaks import PeaksBundle
from . import report
from .candidates import CandidateFits
from .checkpoint import Checkpoint, signature
from .effects import CONTROL, EFFECTS, refit_space
from .features import Features
from .identifiability import Identifiability
from .identifiability import check as check_identifiability
from .inputs import read_inputs
from .localisation import gap, localise
from .peaks import peak_features
from .pipeline import OPTIONAL_SIGNALS, SIGNALS, bundle_features, simulated_bundle
from .progress import FitProgress
from .ranking import rank_candidates
from .replicates import replicated
from .results import Outcome, finish
from .segmentation import Segmentation
from .simulation import (
    DEFAULT_ENGINE,
    RTOL,
    BundleRun,
    FmuSimulator,
    SimulationError,
    fmu_defaults,
    record_length,
)
from .stability import PERTURBATIONS, first_that_holds, verdict_stability
from .stats import sigmas

SimulatorFactory = Callable[[Case], Callable]
# (case, simulate) -> fitted base parameters (a mapping, or an object with .parameters,
# .calibrated_on, .kept, .targets, .before, .after, .notes such as calibration.bundles'
# BundleCalibration); it must only use the case's calibrate bundles. The default of
# `impactsim diagnose` is base_calibration.BaseCalibrator.
Calibrator = Callable[[Case, Callable], object]


def _simulated_meta(b: object) -> object:
    """The meta the simulated side of bundle `b` is measured with: the bundle's, with every
    optional signal its record holds declared (a reaction torque only where it was measured)."""
    data = getattr(b, "data", None)
    extra = [c for c in OPTIONAL_SIGNALS
             if data is not None and c in data.columns and c not in b.meta.columns]
    if not extra:
        return b.meta
    return b.meta.model_copy(update={"columns": {**b.meta.columns, **{c: None for c in extra}}})


def noise_levels(case: Case) -> dict[str, dict[str, float]]:
    """Sensor noise standard deviation of each measured signal [its unit]
    (measurement.noise_floor), so simulated signals get the same noise floor."""
    out: dict[str, dict[str, float]] = {}
    for name, b in case.bundles.items():
        # a peak-statistics bundle has no signals: its statistics are of the maxima
        out[name] = {} if isinstance(b, PeaksBundle) else {
            c: noise_floor(b.data[c].to_numpy()) for c in SIGNALS if c in b.data.columns}
    return out


def default_simulator(case: Case, *, jaw_scatter: float = 0.0, replicates: int = 1,
                      seed: int = 0, rtol: float = RTOL, engine: str = DEFAULT_ENGINE,
                      system: Path | None = None) -> FmuSimulator:
    """One run per bundle of the bundle's duration, at the solver tolerance `rtol`. With
    `jaw_scatter` > 0 the jaw contact's per-passage scatter is on with that log-normal sigma, and
    every bar bundle is simulated `replicates` times with different phases and pooled
    (replicates.py); the phases, drawn from `seed`, are the same at every parameter value. A
    bolted bundle runs once: its record is one whole tightening, and its runs are the costlier
    ones. `engine` "master": the system of `system` (default configs/system.yaml), whose joint
    presets are the rigs."""
    runs = {n: BundleRun(b.meta.rig, b.meta.speed, record_length(b)) for n, b in case.bundles.items()}
    if jaw_scatter > 0:
        runs = replicated(runs, {"hopkinson_bar": replicates}, jaw_scatter, seed)
    return FmuSimulator(runs, rtol=rtol, engine=engine, system=system)


def diagnose(case_dir: Path, out_dir: Path, *, simulator_factory: SimulatorFactory | None = default_simulator,
             calibrator: Calibrator | None = None,
             reference: Path | None = None, fit: bool = True, max_evaluations: int = 6,
             effects: list[str] | None = None, n_boot: int = 200, progress: bool = True,
             workers: int = 2, scheduler: str = "local", refit_base: bool = True,
             resume: bool = False,
             stability: bool = True, skip_bad_bundles: bool = False) -> Outcome:
    """Run the diagnosis of `case_dir` into `out_dir`. `reference`: instead of simulating, compare
    against the measured bundles of another case with the same bundle names (a sanity check of the
    localisation; no ranking then). `refit_base`: candidates re-fit the declared base parameters
    of the fitting bundles' rigs (effects.BASE_REFIT) and are judged against the control that
    re-fits only those. The calibration, the control and each candidate fit are checkpointed in
    `out_dir/checkpoint/` as they finish; `resume`: take the finished ones from there
    (checkpoint.py; CheckpointError if they were made with other inputs). `stability`: the best
    candidate's holdout predicted again at its parameters changed by a few parts in 1e5
    (stability.py; a best candidate significant in fewer than 4 of its 5 predictions is not the
    verdict). `scheduler`, `workers`: where the candidate fits run (cluster.py: a LocalCluster
    of `workers` processes by default, or a Dask scheduler's address); `workers` also bounds
    the threads of the other stages. The case is read
    and every measured bundle's features computed before anything else (inputs.py): a case with
    any unreadable bundle raises `InputErrors` and nothing is written, unless
    `skip_bad_bundles`, which leaves those bundles out and names them first in the report."""
    # absolute before anything runs: nothing later may depend on the working directory
    case_dir, out_dir = Path(case_dir).resolve(), Path(out_dir).resolve()
    inputs = read_inputs(case_dir, reference=Path(reference).resolve() if reference else None,
                         skip_bad_bundles=skip_bad_bundles, progress=progress)
    case, measured = inputs.case, inputs.measured
    missing: list[str] = list(inputs.notes)
    metas = {n: _simulated_meta(b) for n, b in case.bundles.items()}
    noise = noise_levels(case)
    if inputs.reference is not None:
        base = _reference_base(inputs.reference, measured, missing)
        fit = False
    elif simulator_factory is None:
        missing.append("no simulator: localisation and ranking need simulated bundles")
        base = BaseRun()
    else:
        simulate = simulator_factory(case)
        options = {"fit": fit, "max_evaluations": max_evaluations, "effects": effects, "n_boot": n_boot,
                   "refit_base": refit_base}
        ckpt = _checkpoint(case_dir, out_dir, simulate, calibrator, options, resume, progress)
        base = _calibrated_base(case, simulate, calibrator, ckpt, metas, noise, measured, progress, missing)
    # sigma of every row from the measurement and the base simulation, fixed for all candidates
    sigma_base = sigmas(measured, base.features)
    loc = localise(measured, base.features, sigma_base)
    gaps = {r: gap(loc, case.names(r)) for r in report.SETS}
    d = Decision()
    if fit and base.simulate is not None:
        d = _fit_and_rank(case, measured, metas, noise, base, sigma_base, missing, effects=effects,
                          max_evaluations=max_evaluations, refit_base=refit_base, workers=workers,
                          scheduler=scheduler,
                          progress=progress, n_boot=n_boot, stability=stability)
    elif base.simulate is not None:
        missing.append("candidate effects not fitted (--no-fit)")
    engine = _engine_meta(base.simulate)
    if engine is not None and base.simulate is not None:
        engine["certificate"] = _certificates(case, base, d, progress)
    shown = {base.label: base.segmentations,
             **({d.verdict: d.segmentations[d.verdict]} if d.verdict in d.segmentations else {})}
    out = finish(out_dir, case.name, case, measured, inputs.segmentations, loc, d.ranking, d.verdict,
                 missing, shown, gaps=gaps, cand_tables=d.tables, base_params=base.parameters,
                 calibrated_on=base.calibrated_on, calibration=base.calibration, control=d.control,
                 stability=d.stability, redraws=d.redraws, left_out=inputs.left_out,
                 identifiability={n: i.as_dict() for n, i in d.identifiability.items()},
                 engine=engine)
    if base.ckpt is not None:  # the report holds everything now
        base.ckpt.remove()
    return out


@dataclass
class BaseRun:
    """The base model a diagnosis compares with: its features and segmentations per bundle, how
    it was made (a calibration's parameters, or a measured reference case), and the simulator
    and checkpoint the later stages use (None without a simulator, or when the base failed)."""

    features: dict[str, Features] = field(default_factory=dict)
    segmentations: dict[str, Segmentation] = field(default_factory=dict)
    label: str = "base"
    parameters: dict[str, float] = field(default_factory=dict)
    calibrated_on: list[str] = field(default_factory=list)
    calibration: dict = field(default_factory=dict)
    simulate: Callable | None = None
    ckpt: Checkpoint | None = None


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


def _certificates(case: Case, base: BaseRun, d: Decision, progress: bool) -> dict[str, dict]:
    """The coupling-error certificate of the runs the verdict is judged on: the holdout bundles
    of the base and of the verdict (at its fitted parameters), so that no reported gap is a
    co-simulation artefact."""
    sim = base.simulate
    hold = [b for b in case.holdout if b in getattr(sim, "runs", {})]
    if not hasattr(sim, "certificate") or not hold:
        return {"base": {"method": "none", "reason": "the simulator certifies no runs"}}
    runs = {"base": dict(base.parameters)}
    if d.verdict in d.parameters:
        runs[d.verdict] = {**base.parameters, EFFECTS[d.verdict].flag: 1.0, **d.parameters[d.verdict]}
    out: dict[str, dict] = {}
    for label, params in tqdm(runs.items(), desc="coupling-error certificate", disable=not progress):
        try:
            out[label] = sim.certificate(params, hold)
        except SimulationError as e:
            out[label] = {"method": "failed", "reason": str(e)}
    return out


def _reference_base(ref: Case, measured: Mapping[str, Features], missing: list[str]) -> BaseRun:
    """A measured case with the same bundle names in place of the simulation."""
    base = BaseRun(label=f"reference {ref.name}")
    for name, b in ref.bundles.items():
        if name in measured:
            if isinstance(b, PeaksBundle):
                base.features[name] = peak_features(b)
            else:
                base.segmentations[name], base.features[name] = bundle_features(b)
    missing.append(f"compared against the measured case {ref.name} instead of a simulation: "
                   "no calibration, no candidate ranking")
    return base


def _checkpoint(case_dir: Path, out_dir: Path, simulate: Callable, calibrator: Calibrator | None,
                options: Mapping, resume: bool, progress: bool) -> Checkpoint:
    """The run's checkpoint, keyed by the case, the FMUs, the options and the code."""
    options = {"simulator": _describe(simulate), "calibrator": _describe(calibrator), **options}
    ckpt = Checkpoint(out_dir / "checkpoint", signature(case_dir, _fmus_of(simulate), options,
                                                        exclude=out_dir), resume=resume)
    if resume and ckpt.done() and progress:
        tqdm.write(f"resuming from {ckpt.folder}: {', '.join(ckpt.done())} already done")
    return ckpt


def _calibration(case: Case, simulate: Callable, calibrator: Calibrator | None, ckpt: Checkpoint,
                 missing: list[str]) -> tuple[dict[str, float], list[str], dict]:
    """The base calibration on the calibrate bundles (checkpointed): its parameters, the bundles
    it used and what it kept and moved. A failing calibration leaves the FMU defaults."""
    saved, n0 = ckpt.load("calibration"), len(missing)
    if saved is not None:
        params, on, calibration, cal_missing = saved
        missing += cal_missing
        return params, on, calibration
    params, on, calibration = {}, [], {}
    if calibrator is None:
        missing.append("base model not re-calibrated on the calibrate bundles (no calibrator, e.g. "
                       "--no-calibrate): FMU default parameters are the base")
    else:
        try:
            cal = calibrator(case, simulate)
            # a plain mapping, or a calibration result that says what it used and kept
            params = dict(getattr(cal, "parameters", cal))
            on = list(getattr(cal, "calibrated_on", case.calibrate))
            if hasattr(cal, "kept"):
                calibration = {"kept": list(cal.kept), "targets": cal.targets,
                               "features_before": cal.before, "features_after": cal.after,
                               "simulated_runs": cal.simulated_runs, "notes": list(cal.notes)}
        except Exception as e:  # noqa: BLE001 - any calibration failure ends in a partial report
            missing.append(f"base calibration failed ({type(e).__name__}: {e}): FMU defaults used")
    ckpt.save("calibration", (params, on, calibration, missing[n0:]))
    return params, on, calibration


def _calibrated_base(case: Case, simulate: Callable, calibrator: Calibrator | None, ckpt: Checkpoint,
                     metas: Mapping, noise: Mapping, measured: Mapping[str, Features], progress: bool,
                     missing: list[str]) -> BaseRun:
    """The calibrated base simulated on every bundle, through each bundle's measurement chain."""
    params, on, calibration = _calibration(case, simulate, calibrator, ckpt, missing)
    base = BaseRun(parameters=params, calibrated_on=on, calibration=calibration, simulate=simulate,
                   ckpt=ckpt)
    try:
        sims = simulate(params)
        for name, out in tqdm(sims.items(), desc="base features", disable=not progress):
            if name in measured:
                base.segmentations[name], base.features[name] = simulated_bundle(
                    out, metas[name], noise_abs=noise[name])
    except (SimulationError, ValueError) as e:
        missing.append(f"base simulation failed: {e}")
        base.simulate = None
    return base


def _refit(rigs: set[str], base_params: Mapping[str, float], engine: str
           ) -> dict[str, tuple[float, float, float]]:
    defaults: dict[str, float] = {}
    for rig in rigs:
        defaults.update(fmu_defaults(rig, engine=engine))
    return refit_space(rigs, base_params, defaults)


def _fit_and_rank(case: Case, measured: Mapping[str, Features], metas: Mapping, noise: Mapping,
                  base: BaseRun, sigma: Mapping[str, pd.Series], missing: list[str], *,
                  effects: list[str] | None, max_evaluations: int, refit_base: bool, workers: int,
                  progress: bool, n_boot: int, stability: bool, scheduler: str) -> Decision:
    """The control and every candidate that acts on a fitting bundle's rig fitted
    (candidates.py; the candidates on the `scheduler`'s cluster, cluster.py), ranked on the
    holdout (ranking.py), the best one drawn again (stability.py)."""
    status = FitProgress()
    fit_b = [b for b in case.names("calibrate", "diagnose") if b in measured]
    rigs = {metas[b].rig for b in fit_b}
    names = effects or list(EFFECTS)
    missing += [f"{n}: acts on no fitting bundle's rig, not tried" for n in names
                if not rigs & set(EFFECTS[n].rigs)]
    names = [n for n in names if rigs & set(EFFECTS[n].rigs)]
    ident = _identifiability(case, names, base, measured, metas, noise, status)
    names = [n for n in names if ident[n].identifiable]
    fits = CandidateFits(case, measured, metas, noise, base.features, base.parameters, sigma,
                         status.counting(base.simulate), base.ckpt, max_evaluations,
                         _refit(rigs, base.parameters, getattr(base.simulate, "engine", DEFAULT_ENGINE))
                         if refit_base else {}, workers=workers,
                         progress=progress, status=status, missing=missing)
    fits.fit_control()
    # the costliest fits first, so that no worker idles at the end while one long fit runs
    # alone (the clearance, with two profiled parameters, had started last)
    with Cluster(scheduler, workers) as cluster:
        done = fits.fit_all(sorted(names, key=fits.cost, reverse=True), cluster)
    cands: dict[str, dict[str, Features]] = {}
    params: dict[str, dict[str, float]] = {}
    refs: dict[str, dict[str, Features]] = {}
    for name, out in ((n, done[n]) for n in names):
        if isinstance(out, str):
            missing.append(out)
            continue
        cands[name], params[name], fits.segmentations[name], ref = out
        if ref is not None:
            refs[name] = ref
    if fits.control and cands:
        fits.best_control([params[n] for n in names if n in params])
    d = Decision(control=fits.control, segmentations=fits.segmentations, identifiability=ident,
                 parameters=params)
    if fits.control:
        d.tables[CONTROL] = localise(measured, fits.control["features"], sigma)
        fits.control["gap"] = {r: gap(d.tables[CONTROL], case.names(r)) for r in report.SETS}
    if not cands:
        return d
    control = fits.control["features"] if fits.control else None
    rk = rank_candidates(measured, base.features, cands, diagnose=case.diagnose, holdout=fits.hold,
                         parameters=params, n_boot=n_boot, sigma=sigma, control=control, references=refs)
    d.ranking, d.verdict = rk.table, rk.verdict
    d.tables.update({n: localise(measured, f, sigma) for n, f in cands.items()})
    if stability:
        _redraw_verdict(d, fits, cands, params, refs, n_boot, progress, missing)
    elif d.verdict != "none":
        missing.append(f"{d.verdict} not drawn again (stability): the verdict rests on one draw")
    return d


def _redraw_verdict(d: Decision, fits: CandidateFits, cands: Mapping, params: Mapping,
                    refs: Mapping, n_boot: int, progress: bool, missing: list[str]) -> None:
    """stability.first_that_holds over the ranking: the verdict is the first significant
    candidate whose redraws hold, moved to the ranking's top; the best is drawn again even when
    nothing is significant, for the report."""
    def redraw(name: str) -> dict | None:
        try:
            return _stability(name, fits, cands, params, refs, n_boot, progress)
        except (SimulationError, ValueError) as e:
            missing.append(f"stability of {name} not checked: {e}")
            return None

    order = [n for n in d.ranking.effect if n in cands]
    significant = dict(zip(d.ranking.effect, d.ranking.significant.astype(bool)))
    if d.verdict == "none":
        d.redraws = {order[0]: redraw(order[0])} if order else {}
    else:
        d.verdict, d.redraws = first_that_holds(order, significant, redraw)
    if d.verdict != "none":
        if d.redraws.get(d.verdict) is None:
            missing.append(f"{d.verdict} not drawn again (stability): the verdict rests on one draw")
        first = d.ranking.effect == d.verdict
        d.ranking = pd.concat([d.ranking[first], d.ranking[~first]], ignore_index=True)
    top = str(d.ranking.effect.iloc[0])
    d.stability = d.redraws.get(top)


def _identifiability(case: Case, names: list[str], base: BaseRun, measured: Mapping[str, Features],
                     metas: Mapping, noise: Mapping, status: FitProgress) -> dict[str, Identifiability]:
    """identifiability.py on every bundle (checkpointed); only the identifiable are fitted."""
    saved = base.ckpt.load("identifiability") if base.ckpt is not None else None
    if saved is not None and set(saved) >= set(names):
        return {n: saved[n] for n in names}
    out = check_identifiability(names, status.counting(base.simulate), base.parameters, base.features,
                                measured, metas, noise, [b for b in case.names() if b in measured])
    if base.ckpt is not None:
        base.ckpt.save("identifiability", out)
    return out


def _stability(name: str, fits: CandidateFits, cands: Mapping, params: Mapping, refs: Mapping,
               n_boot: int, progress: bool) -> dict:
    """stability.py for `name`, ranked as rank_candidates ranks it (alone: its row does not
    depend on the other candidates)."""
    bar = tqdm(total=len(PERTURBATIONS), desc=f"stability of {name}", disable=not progress)
    holdout = fits.holdout_of(name)

    def predict(p: Mapping[str, float]) -> dict[str, Features]:
        f = holdout(p)
        bar.update(1)
        return f

    def rank_one(f: Mapping[str, Features]) -> pd.Series:
        return rank_candidates(fits.measured, fits.base, {name: f}, diagnose=fits.case.diagnose,
                               holdout=fits.hold, parameters={name: params[name]}, n_boot=n_boot,
                               sigma=fits.sigma, control=fits.control["features"] if fits.control else None,
                               references={name: refs[name]} if name in refs else None).table.iloc[0]
    try:
        return verdict_stability(name, params[name], predict, rank_one, cands[name])
    finally:
        bar.close()


def _fmus_of(simulate: object) -> list[Path]:
    """The FMU files a simulator runs (none known for other simulators than FmuSimulator)."""
    return simulate.files() if isinstance(simulate, FmuSimulator) else []


def _engine_meta(simulate: object) -> dict | None:
    """What simulated the bundles, for diagnosis.json: the engine and its files' SHA-256."""
    if not isinstance(simulate, FmuSimulator):
        return None
    from ..runs import sha256_file

    return {"kind": simulate.engine,
            "files": {str(f): sha256_file(f) for f in simulate.files() if f.is_file()}}


def _describe(obj: object) -> str:
    """A simulator or calibrator as far as it decides results: its type and settings, not how
    many workers it uses or whether it shows progress."""
    if obj is None:
        return "none"
    if dataclasses.is_dataclass(obj):
        fields = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)
                  if f.name not in ("progress", "workers") and not f.name.startswith("_")}
        return f"{type(obj).__qualname__}({fields!r})"
    return f"{getattr(obj, '__module__', '')}.{getattr(obj, '__qualname__', type(obj).__qualname__)}"
