"""`impactsim diagnose CASE_DIR --out OUT_DIR`, as named stages, each in the module named after
it: read the case (inputs.py) -> calibrate and simulate the base (base.py) -> localise
(localisation.py) -> identifiability (identifiability.py) -> fit the candidates
(candidates.py) -> rank and decide (decision.py, the rule in ranking.py) -> stability
(stability.py) -> certificate (certificate.py) -> report (results.py). Input the tool cannot
read stops the run before anything is simulated; a later stage that cannot be done (a failing
calibration or simulation, no fitting) is listed in the report, which is then marked partial.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from pathlib import Path

import pandas as pd
from tqdm import tqdm

from ..measurement.case import Case
from ..measurement.chain import noise_floor
from ..measurement.peaks import PeaksBundle
from . import report
from .base import BaseRun, Calibrator, calibrated_base, reference_base
from .candidates import fit_candidates
from .certificate import certificates
from .checkpoint import Checkpoint, signature
from .decision import Decision, decide
from .effects import EFFECTS
from .features import Features
from .identifiability import checked
from .inputs import read_inputs
from .localisation import gap, localise
from .pipeline import OPTIONAL_SIGNALS, SIGNALS
from .progress import FitProgress
from .replicates import replicated
from .results import Outcome, finish
from .simulation import DEFAULT_ENGINE, RTOL, BundleRun, FmuSimulator, record_length
from .stability import redraw_verdict
from .stats import sigmas

SimulatorFactory = Callable[[Case], Callable]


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
    ones. `engine` "master": the system of `system` (default configs/system.yaml), each bundle on
    the joint preset that is its rig (`presets.joint.<name>.rig`)."""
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
        base = reference_base(inputs.reference, measured, missing)
        fit = False
    elif simulator_factory is None:
        missing.append("no simulator: localisation and ranking need simulated bundles")
        base = BaseRun()
    else:
        simulate = simulator_factory(case)
        options = {"fit": fit, "max_evaluations": max_evaluations, "effects": effects, "n_boot": n_boot,
                   "refit_base": refit_base}
        ckpt = _checkpoint(case_dir, out_dir, simulate, calibrator, options, resume, progress)
        base = calibrated_base(case, simulate, calibrator, ckpt, metas, noise, measured, progress,
                               missing)
    # sigma of every row from the measurement and the base simulation, fixed for all candidates
    sigma_base = sigmas(measured, base.features)
    loc = localise(measured, base.features, sigma_base)
    gaps = {r: gap(loc, case.names(r)) for r in report.SETS}
    d = Decision()
    if fit and base.simulate is not None:
        d = _candidate_effects(case, measured, metas, noise, base, sigma_base, missing,
                               effects=effects, max_evaluations=max_evaluations,
                               refit_base=refit_base, workers=workers, scheduler=scheduler,
                               progress=progress, n_boot=n_boot, stability=stability)
    elif base.simulate is not None:
        missing.append("candidate effects not fitted (--no-fit)")
    engine = _engine_meta(base.simulate)
    if engine is not None and base.simulate is not None:
        engine["certificate"] = certificates(case, base, d, progress)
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


def _candidate_effects(case: Case, measured: Mapping[str, Features], metas: Mapping,
                       noise: Mapping, base: BaseRun, sigma: Mapping[str, pd.Series],
                       missing: list[str], *, effects: list[str] | None, max_evaluations: int,
                       refit_base: bool, workers: int, scheduler: str, progress: bool,
                       n_boot: int, stability: bool) -> Decision:
    """The stages from identifiability to stability, on the candidates that act on a fitting
    bundle's rig."""
    status = FitProgress()
    rigs = {metas[b].rig for b in case.names("calibrate", "diagnose") if b in measured}
    names = effects or list(EFFECTS)
    missing += [f"{n}: acts on no fitting bundle's rig, not tried" for n in names
                if not rigs & set(EFFECTS[n].rigs)]
    names = [n for n in names if rigs & set(EFFECTS[n].rigs)]
    ident = checked(case, names, base, measured, metas, noise, status)
    fitted = fit_candidates(case, measured, metas, noise, base, sigma,
                            [n for n in names if ident[n].identifiable], missing, rigs=rigs,
                            status=status,
                            max_evaluations=max_evaluations, refit_base=refit_base,
                            workers=workers, scheduler=scheduler, progress=progress)
    d = decide(case, measured, base.features, sigma, fitted, ident, n_boot)
    if d.ranking is None:
        return d
    if stability:
        redraw_verdict(d, fitted, n_boot, progress, missing)
    elif d.verdict != "none":
        missing.append(f"{d.verdict} not drawn again (stability): the verdict rests on one draw")
    return d


def _checkpoint(case_dir: Path, out_dir: Path, simulate: Callable, calibrator: Calibrator | None,
                options: Mapping, resume: bool, progress: bool) -> Checkpoint:
    """The run's checkpoint, keyed by the case, the FMUs, the options and the code."""
    options = {"simulator": _describe(simulate), "calibrator": _describe(calibrator), **options}
    ckpt = Checkpoint(out_dir / "checkpoint", signature(case_dir, _fmus_of(simulate), options,
                                                        exclude=out_dir), resume=resume)
    if resume and ckpt.done() and progress:
        tqdm.write(f"resuming from {ckpt.folder}: {', '.join(ckpt.done())} already done")
    return ckpt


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
