"""`impactsim diagnose CASE_DIR --out OUT_DIR` (registered in cli.py)."""

from __future__ import annotations

import argparse
import sys
from functools import partial
from pathlib import Path

from ..cluster import add_cluster_options
from ..errors import InputErrors
from ..runs import record_failure
from .effects import EFFECTS
from .simulation import DEFAULT_ENGINE, ENGINES, RTOL, rtol_error


def add_parsers(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("diagnose", help="locate and explain the sim-to-real gap of a diagnosis case")
    p.add_argument("case", help="case folder (impact-diagnosis-case/2)")
    p.add_argument("--out", required=True, help="output folder for diagnosis.json, report.html, figures")
    p.add_argument("--reference", help="compare against another measured case instead of simulating "
                   "(localisation only)")
    p.add_argument("--no-fit", action="store_true", help="locate the gap only, do not fit candidates")
    p.add_argument("--no-calibrate", action="store_true",
                   help="do not fit the base model on the calibrate bundles (FMU defaults are the base)")
    p.add_argument("--calibration-evaluations", type=int, default=3,
                   help="least-squares evaluations per base-calibration step")
    p.add_argument("--effects", help=f"comma-separated subset of {','.join(EFFECTS)}")
    p.add_argument("--max-evaluations", type=int, default=6, help="simulations per candidate fit")
    p.add_argument("--jaw-scatter", type=float, default=0.0,
                   help="simulate with the jaw contact's per-passage scatter on, this log-normal sigma "
                        "on its stiffness, damping and top friction (0: off; replicates.py)")
    p.add_argument("--replicates", type=int, default=1,
                   help="with --jaw-scatter: runs per bar bundle, with different scatter phases, pooled")
    p.add_argument("--rtol", type=float, default=RTOL,
                   help=f"relative tolerance of the FMUs' solver (default {RTOL:g}; `make bench-tolerance` "
                        "shows what a tighter one changes)")
    p.add_argument("--engine", choices=ENGINES, default=DEFAULT_ENGINE,
                   help="master: the configured system (configs/system.yaml, the rig's joint preset) "
                        "through the co-simulation master, as `impactsim simulate`; fmu: the rig's "
                        f"combined FMU (default {DEFAULT_ENGINE})")
    p.add_argument("--system", type=Path, help="--engine master: the system file (default "
                   "configs/system.yaml); the joint preset whose `rig:` is a bundle's rig runs that "
                   "bundle, so a joint FMU of your own goes in there")
    add_cluster_options(p)
    p.add_argument("--boot", type=int, default=200, help="bootstrap replicates of the significance rule")
    p.add_argument("--no-stability", action="store_true",
                   help="skip the best candidate's holdout predicted again at its parameters changed by "
                        "a few parts in 1e5 (stability.py; four holdout runs)")
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted run into the same --out: the calibration, control and "
                        "candidate fits it finished are taken from OUT/checkpoint (only if case, FMUs, "
                        "options and code are unchanged); without it a new run starts afresh")
    p.add_argument("--skip-bad-bundles", action="store_true",
                   help="leave unreadable bundles out and diagnose with the rest (the report names "
                        "them on its first line); without it any unreadable bundle stops the run "
                        "before it simulates anything")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=_diagnose)


def failure_record(out: Path, error: BaseException, options: dict) -> Path:
    """`<out's folder>/failed/<out's name>.json`: a diagnosis that fails leaves this record and
    nothing in `out` (as `impactsim simulate` leaves `results/failed/<run id>.json`)."""
    out = out.resolve()
    return record_failure(out.parent, out.name, error,
                          {"command": "diagnose", "options": {k: v for k, v in options.items()
                                                              if k != "func"}})


def _diagnose(args: argparse.Namespace) -> int:
    from .base_calibration import BaseCalibrator
    from .checkpoint import CheckpointError
    from .replicates import options_error
    from .report import ReportError
    from .run import default_simulator, diagnose

    effects = [e.strip() for e in args.effects.split(",")] if args.effects else None
    unknown = [e for e in effects or [] if e not in EFFECTS]
    if unknown:
        print(f"error: --effects: unknown {unknown}; expected names from {list(EFFECTS)}", file=sys.stderr)
        return 2
    bad = options_error(args.jaw_scatter, args.replicates)
    if bad:
        print(f"error: {bad}", file=sys.stderr)
        return 2
    bad = rtol_error(args.rtol)
    if bad:
        print(f"error: {bad}", file=sys.stderr)
        return 2
    factory = partial(default_simulator, jaw_scatter=args.jaw_scatter, replicates=args.replicates,
                      rtol=args.rtol, engine=args.engine, system=args.system)
    try:
        o = diagnose(Path(args.case), Path(args.out),
                     reference=Path(args.reference) if args.reference else None, fit=not args.no_fit,
                     effects=effects, max_evaluations=args.max_evaluations,
                     calibrator=None if args.no_calibrate else BaseCalibrator(
                         max_nfev=args.calibration_evaluations, progress=not args.no_progress,
                         engine=args.engine, system=args.system),
                     n_boot=args.boot, progress=not args.no_progress, simulator_factory=factory,
                     resume=args.resume, stability=not args.no_stability,
                     scheduler=args.scheduler, workers=args.workers,
                     skip_bad_bundles=args.skip_bad_bundles)
    except (InputErrors, ReportError, CheckpointError, OSError) as e:
        record = failure_record(Path(args.out), e, vars(args))
        print(f"error: {e}\nno diagnosis written; error recorded in {record}", file=sys.stderr)
        return 2
    for bundle, why in o.doc["left_out"].items():
        print(f"left out (--skip-bad-bundles): {bundle}: {why}", file=sys.stderr)
    print(f"verdict: {o.doc['verdict']}  (gap {o.doc['baseline']['gap']})")
    print(f"wrote {o.json_path} and {o.html_path}")
    for m in o.missing:
        print(f"  not done: {m}", file=sys.stderr)
    # a partial report that still locates the gap is a result; one that compares nothing is not
    return 0 if o.doc["localization"] else 1
