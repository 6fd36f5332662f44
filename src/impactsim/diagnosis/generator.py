"""Benchmark diagnosis cases from the project's own models: a chosen effect (or none) switched on,
per-bundle scatter of the jaw contact (the models' scatter sources), the measurement chain
(5th-order Bessel 20 kHz, 50 / 150 kHz sampling, sensor noise) and the standard split. The answer
is written beside the case folder (`<case>.answer.json`), never inside it.

    .venv/bin/python -m impactsim.diagnosis.generator OUT_DIR/case_name --effect stribeck_thread
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import yaml

from ..atomic import write_text
from ..config.presets import speed_levels
from ..measurement import measurement_chain
from ..measurement.chain import DEFAULT_FILTER
from .effects import EFFECTS
from .replicates import draw_phases
from .simulation import DEFAULT_ENGINE, ENGINES, BundleRun, FmuSimulator

LAYOUT = {  # bundle: (rig, speed, sample rate, duration; bolted joint: the maximum)
    "hb_slow": ("hopkinson_bar", "slow", 50000.0, 1.0),
    "hb_medium": ("hopkinson_bar", "medium", 50000.0, 1.0),
    "hb_fast": ("hopkinson_bar", "fast", 50000.0, 1.0),
    # the base model reaches 25 kN after ~0.6 / ~0.54 s; an effect that slows the tightening must
    # still get there (else its strongest evidence, the time to preload, is censored), so the rig
    # runs until the target preload and stops only then, or at twice the base time
    "bj_medium": ("bolted_joint", "medium", 150000.0, 1.25),
    "bj_fast": ("bolted_joint", "fast", 150000.0, 1.1),
}
SPLIT = {"calibrate": ["hb_medium"], "diagnose": ["hb_fast", "bj_medium"], "holdout": ["hb_slow", "bj_fast"]}
# log-normal sigmas of the per-passage jaw stiffness, damping and top friction factors
SCATTER = {"jaws.scatter_k": 0.2, "jaws.scatter_c": 0.2, "jaws.scatter_mu": 0.3}
NOISE = 0.01  # of full scale, as the example data
# The truth's structure. "own": the base model exactly, but for the effect (the project's own
# benchmark, which flatters the diagnosis). "foreign": other laws switched in, none of which the
# diagnosis' base model has or fits, as a system made by another simulator differs: a linear
# (flat-faced) jaw contact instead of the Hertzian one, with a stiffness that gives peaks of the
# same size; a motor current limit (another level law: the torque ceiling cuts the fast level's
# re-acceleration); friction at the cam balls; a drive train half as stiff (an extra
# compliance). Each effect goes on top, the control has none.
STRUCTURES: dict[str, dict[str, float]] = {
    "own": {},
    "foreign": {"jaws.n": 1.0, "jaws.k": 2e8, "motor.tau_max": 0.5, "cam.mu_ball": 0.05,
                "gear.k": 1500.0},
}
STOP_AFTER_PRELOAD_N = 25000.0
STOP_MARGIN_S = 0.015
# The rig stops on the settled preload, as the examples' rig does: during the impact that brings
# the bolt close to the target the pulse itself lifts the preload over it for a fraction of a
# millisecond, and it settles 0.1-0.8 kN below. Stopping on that transient cut the record before
# the impact that really reaches the target, so time and impacts to 25 kN were censored in 9 of
# the 10 bolted bundles of the project's own benchmark.
STATIC_HOLD_S = 3e-3  # the (1 ms median-smoothed) preload must stay at the target this long
STATIC_SMOOTH_S = 1e-3
NEXT_IMPACT_S = 0.04  # the impact after a transient crossing comes within this (bolted: 23-26 ms)
DECIMALS = {"time_s": 7, "torque_Nm": 2, "preload_N": 1, "thread_torque_Nm": 2, "reaction_torque_Nm": 3}
UNITS = {"time_s": "s", "torque_Nm": "N*m", "preload_N": "N", "thread_torque_Nm": "N*m",
         "reaction_torque_Nm": "N*m"}


def _runs(seed: int, duration_scale: float) -> dict[str, BundleRun]:
    rng = np.random.default_rng(seed)
    runs = {}
    for name, (rig, speed, _, dur) in LAYOUT.items():
        phases = draw_phases(rng)
        # the simulation runs a little past the cut (margin + 5 ms for the filter's delay)
        # the simulation stops on the first (maybe transient) crossing: it runs on long enough
        # for the next impact, margin and filter delay
        stop = ((STOP_AFTER_PRELOAD_N, NEXT_IMPACT_S + STOP_MARGIN_S + 5e-3) if rig == "bolted_joint"
                else (None, 0.0))
        runs[name] = BundleRun(rig, speed, dur * duration_scale, {**SCATTER, **phases}, *stop)
    return runs


def settled_crossing(t: np.ndarray, preload: np.ndarray, level: float = STOP_AFTER_PRELOAD_N) -> int | None:
    """Index of the first sample from which the median-smoothed preload stays at `level` or
    above for STATIC_HOLD_S (a pulse's transient lift above it does not count), None if never."""
    from scipy.ndimage import median_filter

    dt = float(np.median(np.diff(t)))
    smooth = median_filter(preload, size=max(1, int(round(STATIC_SMOOTH_S / dt))), mode="nearest")
    hold = max(1, int(round(STATIC_HOLD_S / dt)))
    above = (smooth >= level).astype(int)
    if above.size < hold:
        return None
    runs = np.flatnonzero(np.convolve(above, np.ones(hold, dtype=int), mode="valid") == hold)
    return int(runs[0]) if runs.size else None


def _write_bundle(folder: Path, name: str, t: np.ndarray, sig: Mapping[str, np.ndarray], seed: int) -> int:
    rig, speed, fs, _ = LAYOUT[name]
    folder.mkdir(parents=True)
    cols = {"time_s": t, **sig}
    fmt = ",".join(f"%.{DECIMALS[c]}f" for c in cols)
    np.savetxt(folder / "signals.csv", np.column_stack(list(cols.values())), fmt=fmt, delimiter=",",
               header=",".join(cols), comments="")
    from ..pulses import detect_pulses
    n = int((detect_pulses(t, sig["torque_Nm"]).peak > 60.0).sum())
    meta = {"format": "impact-measurement/1", "rig": rig, "speed": speed,
            "motor_speed_rpm": int(speed_levels()[speed]), "sample_rate_hz": int(fs),
            "filter": dict(DEFAULT_FILTER),
            "columns": {c: {"unit": UNITS[c]} for c in cols},
            "duration_s": float(round(t[-1], 6)), "n_impacts": n,
            "notes": f"impactsim benchmark case, seed {seed}"}
    if rig == "bolted_joint":
        meta["joint"] = {"thread": "M10x1.5", "strength_class": "8.8", "mu_thread": 0.0923,
                         "viscous_thread_Nm_per_rad_s": 0.6}
    (folder / "meta.yaml").write_text(yaml.safe_dump(meta, sort_keys=False))
    return n


def record_bundles(params: Mapping[str, float], *, seed: int = 0, duration_scale: float = 1.0,
                   simulator: FmuSimulator | None = None, bundles: list[str] | None = None,
                   reaction: bool = False, engine: str = DEFAULT_ENGINE, system: Path | None = None
                   ) -> tuple[dict[str, BundleRun], dict[str, tuple[np.ndarray, dict[str, np.ndarray]]]]:
    """The bundles of one case as the rig records them, unwritten: the runs (with the scatter
    phases drawn from `seed`) and per bundle the time and signals after the measurement chain,
    a bolted record cut where the rig stops the tool. `bundles`: a subset of the standard five;
    `reaction`: the rigs had a reaction-torque sensor at the grip (column reaction_torque_Nm).
    `engine`, `system`: what simulates the rigs (simulation.ENGINES), unless `simulator` is given."""
    runs = _runs(seed, duration_scale)
    if bundles is not None:
        runs = {b: r for b, r in runs.items() if b in bundles}
    sim = simulator or FmuSimulator(runs, engine=engine, system=system)
    sims = {b: v for b, v in sim(params).items() if b in runs}
    if not reaction:
        sims = {b: (t, {k: y for k, y in sig.items() if k != "reaction_torque_Nm"})
                for b, (t, sig) in sims.items()}
    out = {}
    for i, (name, (t, sig)) in enumerate(sims.items()):
        rig, _, fs, _ = LAYOUT[name]
        ts, ms = measurement_chain(t, sig, fs, noise=NOISE, seed=seed * 100 + i)
        if rig == "bolted_joint":
            hit = settled_crossing(ts, ms["preload_N"])
            if hit is not None:  # the rig stops the tool after the target preload
                keep = ts <= ts[hit] + STOP_MARGIN_S
                ts, ms = ts[keep], {k: v[keep] for k, v in ms.items()}
        out[name] = (ts, ms)
    return runs, out


def answer_path(case: Path) -> Path:
    """Where a generated case's answer lies: beside the case folder, never inside it."""
    return case.with_name(case.name + ".answer.json")


def generate_case(out: Path, effect: str | None, *, parameters: Mapping[str, float] | None = None,
                  seed: int = 0, duration_scale: float = 1.0, simulator: FmuSimulator | None = None,
                  bundles: list[str] | None = None, reaction: bool = False,
                  engine: str = DEFAULT_ENGINE, system: Path | None = None,
                  structure: str = "own") -> Path:
    """Write the case folder `out` (atomically: built beside it, then renamed) and
    `<out>.answer.json` beside it. `effect=None` is the control. `bundles`: a subset of the
    standard five (quick tests); the split keeps each bundle's standard role. `reaction`: every
    bundle carries the reaction torque on the holder (reaction_torque_Nm). `engine`: the rigs'
    combined FMUs ("fmu") or the system `system` through the co-simulation master ("master").
    `structure`: the truth's laws besides the effect (STRUCTURES)."""
    out = Path(out)
    if effect is not None and effect not in EFFECTS:
        raise ValueError(f"unknown effect {effect!r}; expected one of {sorted(EFFECTS)} or None")
    if structure not in STRUCTURES:
        raise ValueError(f"unknown structure {structure!r}; expected one of {sorted(STRUCTURES)}")
    # `parameters` without an effect: a control case whose base parameters differ from the FMU
    # defaults (what a base calibration must recover)
    params: dict[str, float] = {**STRUCTURES[structure], **(parameters or {})}
    if effect is not None:
        # magnitudes drawn around the models' defaults (0.6-1.4x, inside the fit bounds), so a
        # diagnosis that starts its fit at the defaults still has to find them
        e = EFFECTS[effect]
        rng = np.random.default_rng(seed + 7)
        drawn = {k: float(np.clip(d * rng.uniform(0.6, 1.4), lo, hi))
                 for k, (d, lo, hi) in e.parameters.items()}
        params = {**STRUCTURES[structure], e.flag: 1.0, **drawn, **(parameters or {})}
    runs, signals = record_bundles(params, seed=seed, duration_scale=duration_scale, simulator=simulator,
                                   bundles=bundles, reaction=reaction, engine=engine, system=system)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}."))
    counts = {}
    try:
        for name, (ts, ms) in signals.items():
            counts[name] = _write_bundle(tmp / name, name, ts, ms, seed)
        (tmp / "case.yaml").write_text("format: impact-diagnosis-case/2\n" + "".join(
            f"{k}: [{', '.join(b for b in v if b in runs)}]\n" for k, v in SPLIT.items()))
        if out.exists():
            shutil.rmtree(out)
        tmp.replace(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    answer = {"case": out.name, "effect": effect or "none", "structure": structure,
              "reaction": reaction, "parameters": params, "seed": seed,
              "scatter": SCATTER, "noise": NOISE, "duration_scale": duration_scale,
              "engine": engine if simulator is None else type(simulator).__name__,
              "scatter_phases": {n: dict(r.fixed) for n, r in runs.items()}, "n_impacts": counts}
    write_text(answer_path(out), json.dumps(answer, indent=2))
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", type=Path, help="case folder to create")
    p.add_argument("--effect", default="none", help=f"none or one of {sorted(EFFECTS)}")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--duration-scale", type=float, default=1.0, help="shorter bundles for quick tests")
    p.add_argument("--reaction", action="store_true",
                   help="the rigs had a reaction-torque sensor at the grip: write reaction_torque_Nm")
    p.add_argument("--engine", choices=ENGINES, default=DEFAULT_ENGINE,
                   help="what simulates the rigs: their combined FMUs, or the system through the master")
    p.add_argument("--system", type=Path, help="engine master: the system file (default configs/system.yaml)")
    p.add_argument("--structure", choices=sorted(STRUCTURES), default="own",
                   help="the truth's laws besides the effect: own (the base model's) or foreign "
                        "(other contact, motor, friction laws and an extra compliance)")
    a = p.parse_args(argv)
    path = generate_case(a.out, None if a.effect == "none" else a.effect, seed=a.seed,
                         duration_scale=a.duration_scale, reaction=a.reaction, engine=a.engine,
                         system=a.system, structure=a.structure)
    print(f"wrote {path} (answer: {path.name}.answer.json beside it)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
