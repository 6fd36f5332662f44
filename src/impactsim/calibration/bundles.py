"""Base calibration on measurement bundles (Hopkinson bar), with a small evaluation budget: the
hook a diagnosis uses to fit the base model on a case's `calibrate` bundles only.

The targets come from `reference.bundle_targets` of each calibration bundle (mean and std of the
main peaks, mean width, mean impact interval); the steps are the state-focused sequence of
`steps.calibrate` (impact contact on peak height and width, spring relaxation / re-acceleration
on the impact interval), each preceded by the identifiability check that keeps (and names) the
parameters the targets do not determine. The engine sees the bundle's own measurement chain
(sample rate, Bessel filter), so simulated and measured pulses are detected alike.

Scope: the engine is the bar FMU, so only `hopkinson_bar` bundles are used (signal or
peak-statistics bundles); one bundle is fitted, the one at the medium speed (else the first), and
the others are named as unused, which keeps a diagnosis' base calibration to a few simulations
(`steps.calibrate_levels` would fit several levels at once).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..config.presets import DEFAULT_SYSTEM, rig_joints
from ..measurement.chain import SIMULATED_OUTPUT_INTERVAL
from ..measurement.peaks import is_peaks_bundle, read_peaks
from .config import CalibrationConfig, load_config
from .engine import FmuEngine, MasterEngine
from .execution import Runner
from .problem import ParamSpec
from .reference import ReferenceError, bundle_chain, bundle_targets, read_signals
from .steps import calibrate

# the base parameters a diagnosis fits: impact contact (3a-3c), spring preload and the motor's
# loaded-speed droop (1, 5: the impact interval). spring.k and spring.mu_guide are left out on
# purpose: the one interval target cannot separate them from spring.F0, and mu_guide's configured
# start (0.1) is not the base model's 0. Measured at medium (HammerOnBar, 0.45 s): x1.25 of
# motor.d_m shortens the interval by 1.7 %, of spring.F0 by 0.03 % (the example data need -3 %).
DEFAULT_PARAMETERS = ("socket.k", "jaws.c", "spring.F0", "motor.d_m")
# parameters calibration.yaml does not configure (it calibrates on Table 1, which has no timing)
EXTRA_PARAMETERS = {
    "motor.d_m": ParamSpec(start=0.0012, min=3e-4, max=5e-3, scale="log", step=0.1,
                           element="C motor: speed-torque droop (loaded speed, hence impact interval)"),
}
CONTACT = ("socket", "jaws")
SPEED_PREFERENCE = ("medium", "fast", "slow")


@dataclass
class BundleCalibration:
    """Fitted values of the determined parameters (`parameters`), those kept because the targets
    do not determine them (`kept`), the bundles used and the targets before/after."""
    parameters: dict[str, float]
    calibrated_on: list[str]
    kept: list[str]
    targets: list[dict[str, Any]]
    before: dict[str, float]
    after: dict[str, float]
    simulated_runs: int
    notes: list[str] = field(default_factory=list)
    result: dict[str, Any] = field(default_factory=dict)

    def cost(self, features: Mapping[str, float], names: Sequence[str] | None = None) -> float:
        """Sum of squared normalised residuals of the targets `names` (default: those the steps
        fitted on) at `features`; a missing feature counts as infinitely far."""
        names = self.fitted_targets if names is None else names
        r = [((features.get(t["name"], math.nan) - t["value"]) / t["sigma"]) for t in self.targets
             if t["name"] in names]
        return float(sum(x * x if math.isfinite(x) else math.inf for x in r))

    @property
    def fitted_targets(self) -> list[str]:
        return sorted({t for s in self.result.get("steps", []) for t in s["targets"]})


def diagnosis_config(parameters: Sequence[str] = DEFAULT_PARAMETERS, *, base: CalibrationConfig | None = None,
                     max_nfev: int = 3, duration: float = 0.45, refine: bool = False,
                     engine: str = "master", system: Path | None = None) -> CalibrationConfig:
    """The package's calibration configuration reduced to a small, deterministic budget: the
    chosen parameters, no Monte-Carlo step (the diagnosis' base model runs without per-passage
    scatter, so peak_std is not a target it can meet), `max_nfev` least-squares evaluations."""
    cfg = base or load_config()
    known = {**{k: v.model_dump() for k, v in EXTRA_PARAMETERS.items()}, **cfg.model_dump()["parameters"]}
    unknown = [p for p in parameters if p not in known]
    if unknown:
        raise KeyError(f"calibration parameters {unknown} are not configured in calibration.yaml "
                       f"nor in calibration.bundles.EXTRA_PARAMETERS (have {sorted(known)})")
    raw = cfg.model_dump()
    raw["parameters"] = {p: known[p] for p in parameters}
    contact = [p for p in parameters if p.split(".")[0] in CONTACT]
    timing = [p for p in parameters if p.split(".")[0] not in CONTACT]
    # timing first: the hammer speed at impact follows the loaded motor speed, and the peak
    # follows the hammer speed; a short joint refinement then trades the two off
    raw["steps"] = [s for s in (
        {"name": "spring relaxation and re-acceleration", "states": ["1", "5"], "parameters": timing,
         "targets": ["interval_mean"], "monte_carlo": False},
        {"name": "impact contact", "states": ["3a", "3b", "3c"], "parameters": contact,
         "targets": ["peak_mean", "width_mean"], "monte_carlo": False},
        {"name": "joint refinement", "parameters": "fitted",
         "targets": ["interval_mean", "peak_mean", "width_mean"], "monte_carlo": False})
        if s["parameters"] and (refine or s["parameters"] != "fitted")]
    raw["scatter_draws"] = {}
    raw["max_nfev"] = max_nfev
    raw["runs"] = {**raw["runs"], "duration": duration, "monte_carlo_runs": 1}
    # the engine the diagnosis simulates with (diagnosis/simulation.py), on the bar: its base
    # calibration fits a Hopkinson-bar bundle
    raw["engine"] = {**raw["engine"], "kind": engine, "system": system,
                     "joint": rig_joints(system or DEFAULT_SYSTEM)["hopkinson_bar"]}
    return CalibrationConfig.model_validate(raw)


def _meta(bundle: Path) -> dict[str, Any]:
    """meta.yaml of a signal or peak-statistics bundle, as a dict."""
    if is_peaks_bundle(Path(bundle)):
        return read_peaks(bundle).meta.model_dump()
    return read_signals(bundle)[0]


def choose_bundle(bundles: Mapping[str, Path]) -> tuple[str | None, list[str]]:
    """The bar bundle to calibrate on and notes about the others (read: meta only)."""
    bar: dict[str, str] = {}
    notes: list[str] = []
    for name, path in bundles.items():
        meta = _meta(path)
        if meta.get("rig") == "hopkinson_bar":
            bar[name] = str(meta["speed"])
        else:
            notes.append(f"{name}: rig {meta.get('rig')!r} is not used for the base calibration "
                         "(the calibration engine is the Hopkinson-bar FMU)")
    if not bar:
        return None, notes
    pick = min(bar, key=lambda n: (SPEED_PREFERENCE.index(bar[n]) if bar[n] in SPEED_PREFERENCE else 9, n))
    notes += [f"{n}: not used (one speed per calibration; calibrated on {pick})" for n in bar if n != pick]
    return pick, notes


def bundle_engine(cfg: CalibrationConfig, bundle: Path, fmu: Path | None = None
                  ) -> FmuEngine | MasterEngine:
    """The engine of `cfg` as it simulates a calibration on `bundle`: its torque recorded every
    SIMULATED_OUTPUT_INTERVAL (fine enough for the chain, as the diagnosis' own runs are) and
    passed through the bundle's measurement chain (rate, filter, noise floor); `fmu`: the
    combined FMU an `fmu` engine runs instead of its configured one."""
    return dataclasses.replace(cfg.make_engine(), measurement=bundle_chain(bundle),
                               output_interval=SIMULATED_OUTPUT_INTERVAL,
                               **({"fmu": fmu} if fmu else {}))


def calibrate_bundles(bundles: Mapping[str, Path], *, parameters: Sequence[str] = DEFAULT_PARAMETERS,
                      config: CalibrationConfig | None = None, max_nfev: int = 3, duration: float = 0.45,
                      scheduler: str = "threads", workers: int = 2, progress: bool = False,
                      fmu: Path | None = None, engine: str = "master", system: Path | None = None
                      ) -> BundleCalibration:
    """Calibrate the base model on `bundles` (name -> bundle folder); nothing else is read."""
    name, notes = choose_bundle(bundles)
    if name is None:
        raise ReferenceError(f"no Hopkinson-bar bundle among {list(bundles)}: nothing to calibrate on")
    cfg = diagnosis_config(parameters, base=config, max_nfev=max_nfev, duration=duration,
                           engine=engine, system=system)
    speed, targets = bundle_targets(bundles[name], t_min=cfg.engine.t_settle)
    eng = bundle_engine(cfg, bundles[name], fmu)
    with Runner(eng, scheduler=scheduler, workers=workers, progress=progress) as runner:
        res = calibrate(cfg, targets, speed, runner)
        before = _features(cfg, targets, speed, runner, {n: cfg.parameters[n].start for n in parameters})
    fitted = [n for s in res.steps for n in s.fitted]
    kept = [n for n in parameters if n not in fitted]
    for s in res.steps:
        if s.kept:
            notes.append(f"[{s.name}] not determined by the targets {s.targets}, kept: {s.kept}")
        if s.note:
            notes.append(f"[{s.name}] {s.note}")
    return BundleCalibration({n: float(res.values[n]) for n in fitted}, [name], kept,
                             res.targets, before, dict(res.features), res.simulated, notes, res.as_dict())


def _features(cfg: CalibrationConfig, targets: list, speed: str, runner: Runner,
              values: dict[str, float]) -> dict[str, float]:
    from .problem import Problem

    p = Problem([], cfg.parameters, targets, speed, cfg.runs.duration, [None], base=values)
    return p.features(runner.run(p.tasks(p.x_of({})), desc="start point"))
