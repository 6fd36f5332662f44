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

from ..paths import REPO
from .config import CalibrationConfig
from .execution import Runner
from .features import FEATURE_STATES
from .lsq import fit, identifiability, jacobian
from .problem import Problem, simulated_sigma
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
    FMU's content (a rebuilt FMU invalidates cached evaluations)."""
    fmu = cfg.engine.fmu if cfg.engine.fmu.is_absolute() else REPO / cfg.engine.fmu
    fmu_hash = hashlib.sha1(fmu.read_bytes()).hexdigest() if fmu.is_file() else "missing"
    blob = json.dumps({"cfg": cfg.model_dump(mode="json"), "targets": [t.model_dump() for t in targets],
                       "speed": speed, "fmu": fmu_hash}, sort_keys=True)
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
    engine = runner.engine
    fmu_defaults = engine.parameters() if hasattr(engine, "parameters") else {}
    fmu_names = [n for n in cfg.parameters if not n.startswith(DRAW)]
    if hasattr(engine, "check"):
        engine.check(fmu_names + [n[len(DRAW):] for n in cfg.parameters if n.startswith(DRAW)]
                     + list(cfg.scatter_draws))
    current = base_values(cfg, fmu_defaults) if values is None else dict(values)
    by_name = {t.name: t for t in targets}
    results: list[StepResult] = []
    mc_seeds = seeds(cfg.runs.monte_carlo_runs, cfg.runs.seed0)
    for step in cfg.steps:
        names = cfg.step_parameters(step)
        if step.parameters == "fitted":
            done = {n for r in results for n in r.fitted}
            names = [n for n in names if n in done]
        tnames = list(by_name) if step.targets == "all" else [t for t in step.targets if t in by_name]
        run_seeds: list[int | None] = list(mc_seeds) if step.monte_carlo else [None] * 1
        if not step.monte_carlo:
            # scatter magnitudes are fitted on Monte-Carlo statistics only
            names = [n for n in names if not (n.startswith(DRAW) or cfg.parameters[n].scatter)]
        states = step.states or sorted({s for t in tnames for s in FEATURE_STATES.get(t, ())})
        sr = StepResult(step.name, states,
                        names, [], [], tnames, {n: current[n] for n in names}, {})
        if not tnames or not names:
            sr.kept = names
            sr.after = dict(sr.before)
            sr.note = ("no target of this step is available from the reference data "
                       f"(step wants {step.targets}, have {list(by_name)}): parameters kept")
            results.append(sr)
            continue
        prob = Problem(names, cfg.parameters, [by_name[t] for t in tnames], speed, cfg.runs.duration,
                       run_seeds, base=current, uniform=cfg.uniform())
        x0 = prob.x_of(current)
        prob.sim_sigma = simulated_sigma(runner.run(prob.tasks(x0), desc=f"{step.name}: start"))
        pre = identifiability(prob, jacobian(prob, runner, x0, desc=f"{step.name}: sensitivities"))
        sr.pre_identifiability = pre.as_dict()
        sr.kept = pre.undetermined
        sr.fitted = pre.determined
        if sr.fitted:
            sub = Problem(sr.fitted, cfg.parameters, prob.targets, speed, cfg.runs.duration, run_seeds,
                          base=current, sim_sigma=prob.sim_sigma, uniform=cfg.uniform())
            f, sens = fit(sub, runner, sub.x_of(current), max_nfev=cfg.max_nfev, desc=step.name)
            current.update(f.values)
            ident = identifiability(sub, sens)
            sr.fit = {"values": f.values, "residuals": f.residuals.tolist(), "cost": f.cost,
                      "nfev": f.nfev, "status": f.status,
                      "features": sub.features(runner.run(sub.tasks(f.x), desc=step.name))}
            sr.identifiability = ident.as_dict()
        sr.after = {n: current[n] for n in names}
        results.append(sr)
    final = Problem([], cfg.parameters, list(by_name.values()), speed, cfg.runs.duration,
                    list(mc_seeds), base=current, uniform=cfg.uniform())
    feats = final.features(runner.run(final.tasks(np.zeros(0)), desc="final point"))
    return CalibrationResult(speed, current, results, [t.model_dump() for t in targets], feats,
                             runner.failures(), runner.simulated)
