"""`impactsim simulate` / `make simulate`: build what is missing, run the configured system
(hammer mechanism + joint), classify the C&C² states, detect the torque pulses and write
`results/<run id>/` (see `impactsim.runs`) with a printed summary.

    from impactsim.simulate import simulate
    summary = simulate("medium", "bolted")      # until 25 kN preload
    print(summary.format())
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from contextlib import nullcontext
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, get_args

import numpy as np
import pandas as pd

from . import runs
from .drawing import Drawing
from .master.certificate import summarise as summarise_certificate
from .master.spec import Algorithm
from .pulses import detect_pulses
from .run_page import write_report
from .states import classify, jaw_parameters, state_durations

JAW_ANGLE = "jaws.e"  # recorded so the classifier need not rebuild the jaw angle
SIM_KEYS = ("duration", "algorithm", "certificate")  # --set keys that are not FMU parameters
ALGORITHMS = get_args(Algorithm)
PULSE_THRESHOLD, PULSE_MERGE_GAP = 20.0, 2e-3  # impactsim.pulses defaults, as the certificate's
# local: each impact re-run from its kept state (default for adaptive runs); doubling: the whole
# run again at rtol/10 (or half the step); reference: strong coupling of the same FMUs
CERTIFICATES = ("local", "doubling", "reference")


class SimulationFailed(RuntimeError):
    """The run failed; nothing was written but `<out>/failed/<run id>.json`."""


@dataclass
class RunSummary:
    run_id: str
    run_dir: Path
    speed: str
    joint: str
    simulated_time: float
    stop_reason: str
    wall_time: float
    cosim_wall_time: float
    certificate_wall_time: float
    impacts: int
    peak_mean: float
    peak_std: float
    width_mean: float
    width_std: float
    rise_mean: float
    impact_rate: float
    time_to_target: float | None
    target: float | None
    certificate: dict[str, Any]
    kinds: dict[str, int] = field(default_factory=dict)
    cycles_complete: int = 0
    cycles_in_order: int = 0
    state_means: dict[str, float] = field(default_factory=dict)
    reused: bool = False

    def to_json(self) -> dict[str, Any]:
        return {**asdict(self), "run_dir": str(self.run_dir)}

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> RunSummary:
        return cls(**{**d, "run_dir": Path(d["run_dir"])})

    def format(self) -> str:
        c = self.certificate
        lines = [
            f"run {self.run_id}  ({self.speed}, {self.joint}){'  [reused]' if self.reused else ''}",
            f"  results      {self.run_dir}",
            f"  simulated    {self.simulated_time:.4f} s (stop: {self.stop_reason}), "
            f"wall time {self.wall_time:.1f} s (co-simulation {self.cosim_wall_time:.1f} s, "
            f"certificate {self.certificate_wall_time:.1f} s)",
            f"  impacts      {self.impacts}, rate {self.impact_rate:.1f} /s",
            f"  peak torque  {self.peak_mean:.1f} ± {self.peak_std:.1f} N·m "
            f"({self.certificate.get('signal', 'torque')})",
            f"  pulse width  {1e3 * self.width_mean:.3f} ± {1e3 * self.width_std:.3f} ms "
            f"(10 % of peak), rise {1e3 * self.rise_mean:.3f} ms",
        ]
        if self.target is not None:
            reached = (f"{self.time_to_target:.4f} s" if self.time_to_target is not None
                       else "not reached")
            lines.append(f"  time to {self.target / 1e3:g} kN  {reached}")
        kinds = ", ".join(f"{k} {n}" for k, n in self.kinds.items() if n)
        lines.append(f"  C&C² states  kinds: {kinds or '-'}; {self.cycles_in_order}/"
                     f"{self.cycles_complete} complete cycles in the paper's order")
        if self.state_means:
            lines.append("  mean state durations [ms]: " + ", ".join(
                f"{s} {1e3 * v:.2f}" for s, v in self.state_means.items() if v > 0))
        tail = (f"impacts, the run replayed within {_pct(c.get('max_rel_replay_difference'))}"
                if "max_rel_replay_difference" in c else
                f"reported peaks, {c.get('unmatched')} unmatched")
        lines.append(f"  certificate  {c.get('method')}: peak error max {_num(c.get('max_abs_error'))} "
                     f"N·m ({_pct(c.get('max_rel_error'))}, mean {_pct(c.get('mean_rel_error'))})"
                     f" over {c.get('n_peaks')} {tail}")
        return "\n".join(lines)


def _num(x: float | None) -> str:
    return "n/a" if x is None or not np.isfinite(x) else f"{x:.3g}"


def _pct(x: float | None) -> str:
    return "n/a" if x is None or not np.isfinite(x) else f"{100 * x:.3g} %"


def parse_sets(items: list[str]) -> dict[str, float | str]:
    """CLI `--set key=value` pairs; numbers become floats."""
    out: dict[str, float | str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--set {item!r}: expected key=value, e.g. hammer.jaws.k=3e10")
        try:
            out[key.strip()] = float(value)
        except ValueError:
            out[key.strip()] = value.strip()
    return out


def ensure_fmus(paths: Mapping[str, Path], jobs: int = 2) -> dict[str, float | None]:
    """If a manifest FMU among `paths` is missing or its inputs changed, run the manifest build
    (`impactsim fmus`, which rebuilds what changed); FMUs that are not in the manifest are used
    as they are. Returns the build's name -> seconds (None = up to date), {} if nothing to do."""
    from . import build

    entries = {e.fmu: e for e in build.load_manifest()}
    for path in paths.values():
        path = Path(path)
        e = entries.get(path.stem)
        if e is None or path.parent.resolve() != build.DEFAULT_OUT.resolve():
            continue
        digest = build.input_hash(e, (build.DEFAULT_MANIFEST.parent / e.library).resolve())
        stamp = build.DEFAULT_OUT / ".build" / f"{e.fmu}.sha256"
        if not (path.exists() and stamp.exists() and stamp.read_text() == digest):
            return build.build_all(jobs=jobs)
    return {}


def _load(system: Path | None, speed: str | None, joint: str | None, params: dict[str, float],
          build_missing: bool) -> Any:
    """The configured system; SPEED and JOINT given here override the system file's. A
    configuration error stands as it is, unless a manifest FMU it may name is not built yet."""
    from . import build
    from .config import ConfigError, load_system

    try:
        cfg = load_system(system, speed=speed, joint=joint, overrides=params or None)
    except ConfigError:
        unbuilt = [e.fmu for e in build.load_manifest()
                   if not (build.DEFAULT_OUT / f"{e.fmu}.fmu").is_file()]
        if not (build_missing and unbuilt):
            raise
        build.build_all()
        return load_system(system, speed=speed, joint=joint, overrides=params or None)
    if build_missing and ensure_fmus(cfg.fmu_paths):
        cfg = load_system(system, speed=speed, joint=joint, overrides=params or None)
    return cfg


def _joint_label(cfg: Any) -> str:
    """The joint as run: its preset name, or the file name of a joint FMU given as a path."""
    from .config.presets import CUSTOM

    name = cfg.meta["presets"]["joint"]
    return Path(cfg.fmu_paths["joint"]).stem if name == CUSTOM else str(name)


def _with_jaw_angle(spec: Any, signals: dict[str, str]) -> tuple[Any, dict[str, str]]:
    """Record the hammer's jaw angle (a local variable) beside the outputs, if the FMU has it."""
    from fmpy import read_model_description

    inst = signals["jaw_torque"].split(".", 1)[0]
    names = {v.name for v in read_model_description(str(spec.fmus[inst])).modelVariables}
    if JAW_ANGLE not in names:
        return spec, signals
    ref = f"{inst}.{JAW_ANGLE}"
    outputs = list(dict.fromkeys([*spec.outputs, ref])) if spec.outputs else []
    if not outputs:  # empty = all outputs: keep them, add the angle
        outputs = [ref]
        for i, path in spec.fmus.items():
            md = read_model_description(str(path))
            outputs += [f"{i}.{v.name}" for v in md.modelVariables if v.causality == "output"]
    return spec.model_copy(update={"outputs": outputs}), {**signals, "jaw_angle": ref}


def _summary_stats(t: np.ndarray, pulses: pd.DataFrame, cycles: pd.DataFrame
                   ) -> dict[str, Any]:
    pk, wd = pulses["peak"].to_numpy(), pulses["width"].to_numpy()
    tp = pulses["t_peak"].to_numpy()
    complete = cycles[cycles["complete"]] if len(cycles) else cycles
    kinds = {k: 0 for k in ("3a", "3b", "3c", "6a", "6b")}
    for _, row in cycles.iterrows():
        for k in filter(None, str(row["kinds"]).split("+")):
            kinds[k] += 1
        if row["jump"]:
            kinds[row["jump"]] += 1
    state_cols = ["1", "2", "3a", "3b", "3c", "4", "5", "6a", "6b"]
    return {
        "impacts": int(len(pulses)),
        "peak_mean": float(pk.mean()) if pk.size else float("nan"),
        "peak_std": float(pk.std(ddof=1)) if pk.size > 1 else float("nan"),
        "width_mean": float(wd.mean()) if wd.size else float("nan"),
        "width_std": float(wd.std(ddof=1)) if wd.size > 1 else float("nan"),
        "rise_mean": float(pulses["rise_time"].mean()) if len(pulses) else float("nan"),
        "impact_rate": float((tp.size - 1) / (tp[-1] - tp[0])) if tp.size > 1 else float("nan"),
        "kinds": kinds,
        "cycles_complete": int(len(complete)),
        "cycles_in_order": int(complete["follows_order"].sum()) if len(complete) else 0,
        "state_means": {s: float(complete[s].mean()) for s in state_cols} if len(complete) else {},
    }


def _run_settings(sim: Mapping[str, Any], params: Mapping[str, Any]) -> dict[str, float]:
    """Check the run keys; FMU parameter values must be numbers."""
    d = sim.get("duration")
    if d is not None and not (isinstance(d, float) and math.isfinite(d) and d > 0):
        raise ValueError(f"--set duration={d}: expected a finite positive number of seconds")
    if "algorithm" in sim and sim["algorithm"] not in ALGORITHMS:
        raise ValueError(f"algorithm={sim['algorithm']!r}: expected one of {list(ALGORITHMS)}")
    if "certificate" in sim and sim["certificate"] not in CERTIFICATES:
        raise ValueError(f"certificate={sim['certificate']!r}: expected one of "
                         f"{list(CERTIFICATES)}")
    bad = {k: v for k, v in params.items() if not isinstance(v, int | float)}
    if bad:
        raise ValueError(f"parameter value(s) {bad}: expected numbers (FMU parameters, e.g. "
                         f"hammer.jaws.k=3e10; run keys: {list(SIM_KEYS)})")
    bad = {k: v for k, v in params.items() if not math.isfinite(v)}
    if bad:
        raise ValueError(f"--set {', '.join(f'{k}={v}' for k, v in bad.items())}: expected a "
                         "finite number")
    return {k: float(v) for k, v in params.items()}


def simulate(speed: str | None = None, joint: str | None = None, *, out_dir: Path = Path("results"),
             csv: bool = False, progress: bool = True,
             overrides: Mapping[str, float | str] | None = None, resume: bool = False,
             build_missing: bool = True, plots: bool = True, quiet: bool = False,
             system: Path | None = None) -> RunSummary:
    """Run SPEED x JOINT and write `out_dir/<run id>/`; either left None is the system file's
    (`system`, default configs/system.yaml: `speed:` and the `joint:` line under `fmus:`).
    `overrides`: FMU parameters ('hammer.jaws.k': 3e10) and the run keys 'duration' [s],
    'algorithm' and 'certificate' (CERTIFICATES; default 'local' for adaptive runs, else
    'doubling').
    With `resume`, an earlier complete run of the same configuration and FMUs is returned
    instead of running again.
    Raises SimulationFailed (with the FMU, time and variable) if the co-simulation fails."""
    from .master import CoSimulationError, LocalCheck, run

    wall0 = time.perf_counter()
    ov = dict(overrides or {})
    sim = {k: ov.pop(k) for k in SIM_KEYS if k in ov}
    params = _run_settings(sim, ov)
    cfg = _load(system, speed, joint, params, build_missing)
    speed, joint = cfg.meta["presets"]["speed"], _joint_label(cfg)
    spec = cfg.spec
    upd: dict[str, Any] = {}
    if "duration" in sim:
        upd["stop_time"] = spec.start_time + float(sim["duration"])
    if "algorithm" in sim:
        upd["algorithm"] = str(sim["algorithm"])
    if upd:
        spec = spec.model_copy(update=upd)
    spec, signals = _with_jaw_angle(spec, dict(cfg.signals))
    cert_method = str(sim.get("certificate", "local" if spec.algorithm == "adaptive"
                              else "doubling"))
    fmu_hashes = {inst: runs.sha256_file(Path(p)) for inst, p in spec.fmus.items()}
    chash = runs.config_hash({"spec": spec.model_dump(mode="json"), "certificate": cert_method},
                             fmu_hashes)
    if resume:
        found = runs.find_run(out_dir, chash)
        if found is not None:
            meta = json.loads((found / runs.METADATA).read_text(encoding="utf-8"))
            s = RunSummary.from_json(meta["summary"])
            s.reused, s.run_dir = True, found
            if not quiet:
                print(s.format())
            return s
    run_id = runs.make_run_id(speed, joint, chash)
    context = {"speed": speed, "joint": joint, "overrides": dict(overrides or {}),
               "config": cfg.meta, "fmu_sha256": fmu_hashes}
    try:
        with runs.open_run(out_dir, run_id, context) as rd, \
                (Drawing() if plots else nullcontext()) as drawing:
            local = (LocalCheck(signals["torque"], threshold=PULSE_THRESHOLD)
                     if cert_method == "local" else None)
            recorded: list[_Analysis] = []

            def analyse(t: np.ndarray, sig: dict[str, np.ndarray]) -> None:
                recorded.append(_analyse(spec, signals, pd.DataFrame({"time": t, **sig}),
                                         drawing, rd))

            result = run(spec, progress=progress, local=local, on_recorded=analyse)
            summary = _write(rd, cfg, spec, signals, result, recorded[0], cert_method,
                             fmu_hashes, csv, speed, joint, wall0, progress)
    except CoSimulationError as e:
        raise SimulationFailed(f"simulation {speed}/{joint} failed: {e}; no results written, "
                               f"error recorded in {Path(out_dir) / runs.FAILED / run_id}.json"
                               ) from e
    summary.run_dir = Path(out_dir) / run_id
    if not quiet:
        print(summary.format())
    return summary


@dataclass
class _Analysis:
    """The recorded run read as the C&C² Sequence: states, cycles, pulses, the target, and the
    figures being drawn of it."""

    df: pd.DataFrame
    labels: pd.DataFrame
    cycles: pd.DataFrame
    pulses: pd.DataFrame
    jaw: dict[str, float]
    t_hammer: float
    target: float | None
    time_to: float | None
    figures: list[Any]


def _analyse(spec: Any, signals: dict[str, str], df: pd.DataFrame, drawing: Drawing | None,
             rd: runs.RunDir) -> _Analysis:
    """States, cycles, pulses and the target of the recorded run; its figures started in
    `drawing`'s processes (they draw while the certificate re-runs the impacts)."""
    hammer = signals["jaw_torque"].split(".", 1)[0]
    jaw = jaw_parameters(spec.fmus[hammer], spec.parameters.get(hammer, {}))
    labels = classify(df, signals, jaw)
    cycles = state_durations(df["time"], labels)
    t = df["time"].to_numpy()
    hammer_phase = labels["phase"].to_numpy() == "hammer"
    t_hammer = float(t[hammer_phase][0]) if hammer_phase.any() else float(t[-1])
    pulses = detect_pulses(t, df[signals["torque"]].to_numpy(), threshold=PULSE_THRESHOLD,
                           t_min=t_hammer, merge_gap=PULSE_MERGE_GAP)
    target = time_to = None
    if "preload" in signals:
        stop = spec.stop_when
        target = float(stop.value) if stop is not None else 25e3
        reached = np.flatnonzero(df[signals["preload"]].to_numpy() >= target)
        time_to = float(t[reached[0]]) if reached.size else None
    figures = [] if drawing is None else _draw(drawing, rd, spec, signals, df, labels, pulses, jaw,
                                               hammer, target, time_to)
    return _Analysis(df, labels, cycles, pulses, jaw, t_hammer, target, time_to, figures)


def _draw(drawing: Drawing, rd: runs.RunDir, spec: Any, signals: dict[str, str],
          df: pd.DataFrame, labels: pd.DataFrame, pulses: pd.DataFrame, jaw: dict[str, float],
          hammer: str, target: float | None, time_to: float | None) -> list[Any]:
    """The run's figures, started: the futures of their PNG paths."""
    ratio = jaw_parameters(spec.fmus[hammer], spec.parameters.get(hammer, {}),
                           names=("gear.ratio",)).get("gear.ratio")
    figures = [drawing.draw("plot_torque", rd.path / "torque_states.png", df, signals, labels,
                            pulses),
               drawing.draw("plot_hammer", rd.path / "hammer.png", df, signals, labels,
                            jaw_height=jaw["jaws.h"], gear_ratio=ratio)]
    if "preload" in signals:
        figures.append(drawing.draw("plot_joint", rd.path / "joint.png", df, signals, target,
                                    time_to))
    return figures


def _write(rd: runs.RunDir, cfg: Any, spec: Any, signals: dict[str, str], result: Any,
           a: _Analysis, cert_method: str, fmu_hashes: dict[str, str], csv: bool, speed: str,
           joint: str, wall0: float, progress: bool) -> RunSummary:
    """Tables, figures, certificate, summary and metadata of the finished run."""
    t = a.df["time"].to_numpy()
    stats = _summary_stats(t, a.pulses, a.cycles)
    # a certificate that re-runs the system is C code that releases the GIL: it runs beside
    # the tables (the figures are drawn in their own processes)
    with ThreadPoolExecutor(max_workers=1) as pool:
        pending = pool.submit(summarise_certificate, spec, result, signals["torque"], cert_method,
                              a.t_hammer, progress)
        _write_tables(rd, a, csv)
        certificate = pending.result()
    summary = RunSummary(
        run_id=rd.run_id, run_dir=rd.final, speed=speed, joint=joint,
        simulated_time=float(t[-1] - t[0]), stop_reason=str(result.info.get("stop_reason")),
        wall_time=time.perf_counter() - wall0,
        cosim_wall_time=result.wall_time - (result.info["local_certificate"]["wall_time"]
                                             if "local_certificate" in result.info else 0.0),
        certificate_wall_time=float(certificate["reference_wall_time"]),
        time_to_target=a.time_to, target=a.target,
        certificate={k: v for k, v in certificate.items() if k != "peaks"}, **stats)
    if a.figures:
        rd.add(write_report(rd.path / "report.html", f"impactsim run {rd.run_id}",
                            summary.format(), [f for f in rd.files if f.endswith(".png")],
                            a.cycles).name)
    runs.finish(rd, {
        "summary": summary.to_json(),
        "config": cfg.meta,
        "spec": spec.model_dump(mode="json"),  # as run: duration/algorithm overrides, outputs
        "signals": signals,
        "jaw_parameters": a.jaw,
        "fmu_sha256": fmu_hashes,
        "versions": runs.versions(),
        "master": {"algorithm": spec.algorithm, "settings": spec.settings.model_dump(mode="json"),
                   "macro_steps": result.macro_steps, "rejected_steps": result.rejected_steps,
                   "energy_residual": result.energy_residual, "wall_time": result.wall_time,
                   "start_time": spec.start_time, "stop_time": spec.stop_time,
                   "stop_when": spec.stop_when.model_dump() if spec.stop_when else None},
        "stop_reason": result.info.get("stop_reason"),
        "stopped_at": result.info.get("stopped_at"),
        "certificate": certificate,
        "wall_time": summary.wall_time,
    })
    return summary


def _write_tables(rd: runs.RunDir, a: _Analysis, csv: bool) -> None:
    """The run's tables (Parquet, optionally CSV) into the run folder, then the figures as
    they are drawn."""
    series = pd.concat([a.df, a.labels.reset_index(drop=True)], axis=1)
    rd.add(*runs.write_table(rd.path, "timeseries", series, csv))
    rd.add(*runs.write_table(rd.path, "pulses", a.pulses, csv))
    rd.add(*runs.write_table(rd.path, "cycles", a.cycles, csv))
    for f in a.figures:
        rd.add(f.result().name)
