"""State-focused calibration (the paper's C&C²-Sequence approach, Sect. 3.2.2): each step fits
the parameters of the key elements acting in a few states, on the features those states
produce, in the configured order; a joint least-squares refinement ends the sequence.

Before each step the sensitivities at the current point decide which of the step's parameters
the targets determine; the others are kept at their current value and named in the report
(never fitted silently)."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .config import CalibrationConfig, StepConfig
from .execution import Runner
from .features import FEATURE_STATES
from .lsq import fit, global_search, identifiability, jacobian
from .problem import Levels, Problem
from .reference import Target
from .scatter import DRAW, seeds


@dataclass
class StepResult:
    name: str
    states: list[str]
    parameters: list[str]
    fitted: list[str]
    kept: list[str]
    targets: list[str]
    before: dict[str, float]
    after: dict[str, float]
    fit: dict[str, Any] = field(default_factory=dict)
    identifiability: dict[str, Any] = field(default_factory=dict)
    pre_identifiability: dict[str, Any] = field(default_factory=dict)
    note: str = ""


@dataclass
class CalibrationResult:
    speed: str
    values: dict[str, float]
    steps: list[StepResult]
    targets: list[dict[str, Any]]
    features: dict[str, float]
    failures: list[dict[str, Any]]
    simulated: int

    def as_dict(self) -> dict[str, Any]:
        return {"speed": self.speed, "values": self.values, "targets": self.targets,
                "features": self.features, "failures": self.failures, "simulated_runs": self.simulated,
                "steps": [s.__dict__ for s in self.steps]}


def signature(cfg: CalibrationConfig, targets: list[Target], speed: str) -> str:
    """Identity of a calibration run for its checkpoint: configuration, targets, speed and the
    content of the engine's files (a rebuilt FMU or an edited system invalidates cached
    evaluations)."""
    hashes = [hashlib.sha1(f.read_bytes()).hexdigest() if f.is_file() else "missing"
              for f in cfg.engine_files()]
    blob = json.dumps({"cfg": cfg.model_dump(mode="json"), "targets": [t.model_dump() for t in targets],
                       "speed": speed, "fmu": hashes}, sort_keys=True)
    return hashlib.sha1(blob.encode()).hexdigest()


def base_values(cfg: CalibrationConfig, fmu_defaults: dict[str, float | bool]) -> dict[str, float]:
    """Start values of every configured parameter, plus the FMU default of each drawn parameter."""
    vals = {n: p.start for n, p in cfg.parameters.items()}
    for n in cfg.parameters:
        if n.startswith(DRAW):
            p = n[len(DRAW):]
            if p not in vals:
                if p not in fmu_defaults:
                    raise KeyError(f"scatter draw '{n}': FMU has no parameter '{p}'")
                vals[p] = float(fmu_defaults[p])
    return vals


def calibrate(cfg: CalibrationConfig, targets: list[Target], speed: str, runner: Runner,
              *, values: dict[str, float] | None = None) -> CalibrationResult:
    """The state-focused sequence on one power level's targets."""
    return calibrate_levels(cfg, {speed: targets}, runner, values=values)


def _problem(names: list[str], cfg: CalibrationConfig, targets: dict[str, list[Target]],
             tnames: list[str], run_seeds: list[int | None], current: dict[str, float]
             ) -> Problem | Levels:
    parts = []
    for speed, ts in targets.items():
        by_name = {t.name: t for t in ts}
        chosen = [by_name[n] for n in tnames if n in by_name]  # in the step's order
        if chosen:
            parts.append(Problem(names, cfg.parameters, chosen, speed, cfg.runs.duration, run_seeds,
                                 base=current, uniform=cfg.uniform()))
    return parts[0] if len(targets) == 1 else Levels(parts)


def _check(cfg: CalibrationConfig, engine: object) -> None:
    fmu_names = [n for n in cfg.parameters if not n.startswith(DRAW)]
    if hasattr(engine, "check"):
        engine.check(fmu_names + [n[len(DRAW):] for n in cfg.parameters if n.startswith(DRAW)]
                     + list(cfg.scatter_draws))


def _step(cfg: CalibrationConfig, step: StepConfig, targets: dict[str, list[Target]], runner: Runner,
          current: dict[str, float], done: list[StepResult], mc_seeds: list[int]) -> StepResult:
    """One step of the sequence: the identifiable subset of its parameters fitted on its targets
    (at every level that has them); `current` is updated in place."""
    names = cfg.step_parameters(step)
    if step.parameters == "fitted":
        fitted = {n for r in done for n in r.fitted}
        names = [n for n in names if n in fitted]
    have = list(dict.fromkeys(t.name for ts in targets.values() for t in ts))
    tnames = have if step.targets == "all" else [t for t in step.targets if t in have]
    run_seeds: list[int | None] = list(mc_seeds) if step.monte_carlo else [None]
    if not step.monte_carlo:
        # scatter magnitudes are fitted on Monte-Carlo statistics only
        names = [n for n in names if not (n.startswith(DRAW) or cfg.parameters[n].scatter)]
    states = step.states or sorted({s for t in tnames for s in FEATURE_STATES.get(t, ())})
    sr = StepResult(step.name, states, names, [], [], tnames, {n: current[n] for n in names}, {})
    if not tnames or not names:
        sr.kept = names
        sr.after = dict(sr.before)
        sr.note = ("no target of this step is available from the reference data "
                   f"(step wants {step.targets}, have {have}): parameters kept")
        return sr
    prob = _problem(names, cfg, targets, tnames, run_seeds, current)
    x0 = prob.x_of(current)
    if step.search == "global":
        # a response with several regimes: every parameter searched within its bounds first; the
        # ones the targets determine there are then refined locally
        x0, sr.fit["global"] = global_search(prob, runner, x0, generations=step.generations,
                                             popsize=step.popsize, desc=f"{step.name}: global search")
        current.update(prob.values(x0))
        sr.note = ("all parameters searched globally; those not determined at the point found keep "
                   "its value")
    prob.measure_sim_sigma(runner.run(prob.tasks(x0), desc=f"{step.name}: start"))
    pre = identifiability(prob, jacobian(prob, runner, x0, desc=f"{step.name}: sensitivities"),
                          inflate=False)
    sr.pre_identifiability = pre.as_dict()
    sr.kept = pre.undetermined
    sr.fitted = pre.determined
    if sr.fitted:
        sub = prob.restricted(sr.fitted)
        f, sens = fit(sub, runner, sub.x_of(current), max_nfev=cfg.max_nfev, desc=step.name)
        current.update(f.values)
        sr.fit.update({"values": f.values, "residuals": f.residuals.tolist(), "cost": f.cost,
                       "nfev": f.nfev, "status": f.status,
                       "features": sub.features(runner.run(sub.tasks(f.x), desc=step.name))})
        sr.identifiability = identifiability(sub, sens).as_dict()
    sr.after = {n: current[n] for n in names}
    return sr


def calibrate_levels(cfg: CalibrationConfig, targets: dict[str, list[Target]], runner: Runner,
                     *, values: dict[str, float] | None = None) -> CalibrationResult:
    """The state-focused sequence on the targets of one or several power levels at once (one
    parameter set for all of them); with several, the result's features are per level."""
    engine = runner.engine
    fmu_defaults = engine.parameters() if hasattr(engine, "parameters") else {}
    _check(cfg, engine)
    current = base_values(cfg, fmu_defaults) if values is None else dict(values)
    mc_seeds = seeds(cfg.runs.monte_carlo_runs, cfg.runs.seed0)
    results: list[StepResult] = []
    for step in cfg.steps:
        results.append(_step(cfg, step, targets, runner, current, results, mc_seeds))
    names = list(dict.fromkeys(t.name for ts in targets.values() for t in ts))
    final = _problem([], cfg, targets, names, list(mc_seeds), current)
    feats = final.features(runner.run(final.tasks(np.zeros(0)), desc="final point"))
    return CalibrationResult("+".join(targets), current, results,
                             [t.model_dump() | {"speed": sp} for sp, ts in targets.items() for t in ts],
                             feats, runner.failures(), runner.simulated)
