"""The base model a diagnosis compares with: calibrated on the case's calibrate bundles
(checkpointed) and simulated on every bundle through each bundle's measurement chain, or a
measured reference case in its place."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from tqdm import tqdm

from ..measurement.case import Case
from ..measurement.peaks import PeaksBundle
from .checkpoint import Checkpoint
from .features import Features
from .peaks import peak_features
from .pipeline import bundle_features, simulated_bundle
from .segmentation import Segmentation
from .simulation import SimulationError

# (case, simulate) -> fitted base parameters (a mapping, or an object with .parameters,
# .calibrated_on, .kept, .targets, .before, .after, .notes such as calibration.bundles'
# BundleCalibration); it must only use the case's calibrate bundles. The default of
# `impactsim diagnose` is base_calibration.BaseCalibrator.
Calibrator = Callable[[Case, Callable], object]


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
                               "simulated_runs": cal.simulated_runs, "notes": list(cal.notes),
                               "states": per_state(getattr(cal, "result", {}) or {})}
        except Exception as e:  # noqa: BLE001 - any calibration failure ends in a partial report
            missing.append(f"base calibration failed ({type(e).__name__}: {e}): FMU defaults used")
    ckpt.save("calibration", (params, on, calibration, missing[n0:]))
    return params, on, calibration


def calibrated_base(case: Case, simulate: Callable, calibrator: Calibrator | None, ckpt: Checkpoint,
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


def per_state(result: Mapping) -> list[dict]:
    """Per step of a calibration result (calibration.steps: one per group of C&C² states), what
    its targets determine: the states, targets, the parameters fitted, those the targets leave
    undetermined (kept at the model's values), and the fitted ones' 95 % intervals."""
    out = []
    for s in result.get("steps", []):
        ident = s.get("identifiability") or {}
        out.append({"step": s["name"], "states": list(s.get("states", [])),
                    "targets": list(s.get("targets", [])), "fitted": list(s.get("fitted", [])),
                    "undetermined": list(s.get("kept", [])),
                    "ci95": {k: list(v) for k, v in (ident.get("ci95") or {}).items()}})
    return out


def reference_base(ref: Case, measured: Mapping[str, Features], missing: list[str]) -> BaseRun:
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
