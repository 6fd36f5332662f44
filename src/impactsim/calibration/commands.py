"""`impactsim calibrate` and `impactsim validate` (registered in impactsim/cli.py)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

from ..cluster import add_cluster_options
from ..paths import RESULTS
from .protocols import PROTOCOLS


def _errors() -> tuple[type[Exception], ...]:
    """What a command reports as a located error (exit 2), imported with the command."""
    from ..config.errors import ConfigError as SystemConfigError
    from ..measurement import MeasurementError
    from .config import ConfigError
    from .engine import EngineError
    from .execution import CheckpointError
    from .reference import ReferenceError

    return (ConfigError, SystemConfigError, ReferenceError, CheckpointError, EngineError, KeyError,
            MeasurementError)


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", type=Path, help="calibration YAML (default: the package's calibration.yaml)")
    p.add_argument("--system", type=Path, help="system file the engine runs (default: the calibration "
                   "file's engine.system, else configs/system.yaml)")
    p.add_argument("--joint", help="the rig: a joint preset (bar, ...) or any joint FMU's path "
                   "(default: the calibration file's engine.joint, bar)")
    add_cluster_options(p)
    p.add_argument("--resume", action="store_true",
                   help="continue from the checkpoint (a finished one is replayed without simulating)")
    p.add_argument("--fresh", action="store_true", help="delete an existing checkpoint and start over")
    p.add_argument("--no-progress", action="store_true")


def add_parsers(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("calibrate", help="state-focused calibration against Table 1 or a measurement bundle")
    _common(p)
    p.add_argument("--speed", default="medium", choices=("slow", "medium", "fast"),
                   help="Table 1 row to calibrate on (ignored with --bundle)")
    p.add_argument("--bundle", type=Path, help="measurement bundle folder (impact-measurement/1)")
    p.add_argument("--out", type=Path, default=RESULTS / "calibration")
    p.set_defaults(func=cmd_calibrate)

    p = sub.add_parser("validate", help="Table 1 by two protocols: calibrated on medium only, and each "
                       "level predicted from the other two; plus the bolted joint")
    _common(p)
    p.add_argument("--out", type=Path, default=RESULTS / "validation")
    p.add_argument("--prediction-runs", type=int, default=30, help="Monte-Carlo runs per speed")
    p.add_argument("--no-bolted", action="store_true", help="skip the bolted-joint run")
    p.add_argument("--protocol", choices=["both", *PROTOCOLS], default="both",
                   help="medium: calibrated on medium only (the paper's); leave-one-out: each level "
                   "from a calibration on the other two")
    p.set_defaults(func=cmd_validate)


def _guarded(fn):  # noqa: ANN001, ANN202
    def run(args: argparse.Namespace) -> int:
        errors = _errors()
        try:
            return fn(args)
        except errors as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
    return run


def _config(args: argparse.Namespace):  # noqa: ANN202 - a CalibrationConfig
    """The calibration file with --system / --joint applied to its engine."""
    from .config import load_config

    cfg = load_config(args.config)
    upd = {k: v for k, v in (("system", args.system), ("joint", args.joint)) if v is not None}
    if upd:
        cfg = cfg.model_copy(update={"engine": cfg.engine.model_copy(update={"kind": "master",
                                                                            **upd})})
    return cfg


def _calibrate(args: argparse.Namespace) -> int:
    from ..atomic import write_text
    from .certificate import certificate_line, final_certificates
    from .execution import Runner, _json_safe
    from .reference import bundle_chain, bundle_targets, table1_targets
    from .steps import calibrate, signature

    cfg = _config(args)
    engine = cfg.make_engine()
    if args.bundle:  # the simulated torque goes through the bundle's measurement chain
        speed, targets = bundle_targets(args.bundle, t_min=cfg.engine.t_settle)
        engine = dataclasses.replace(engine, measurement=bundle_chain(args.bundle))
    else:
        speed, targets = args.speed, table1_targets(args.speed)
    args.out.mkdir(parents=True, exist_ok=True)
    ck = args.out / f"checkpoint_{speed}.json"
    if args.fresh:
        ck.unlink(missing_ok=True)
    with Runner(engine, checkpoint=ck,
                scheduler=args.scheduler, workers=args.workers, progress=not args.no_progress,
                signature=signature(cfg, targets, speed), resume=args.resume) as runner:
        res = calibrate(cfg, targets, speed, runner)
    certs = final_certificates(cfg, res.values, [speed])
    path = args.out / f"calibration_{speed}.json"
    write_text(path, json.dumps(_json_safe({**res.as_dict(), "engine": cfg.engine_meta(),
                                            "certificate": certs[speed]}), indent=2))
    for s in res.steps:
        print(f"[{s.name}] fitted {s.fitted or '-'}; not determined by the data: {s.kept or '-'}"
              + (f" ({s.note})" if s.note else ""))
    for t in res.targets:
        sim = res.features.get(t["name"], float("nan"))
        print(f"  {t['name']:<14} target {t['value']:.5g}  simulated {sim:.5g}")
    print(certificate_line(certs))
    print(f"values: {json.dumps(res.values)}\n{len(res.failures)} failed evaluation(s); wrote {path}")
    return 0


def _validate(args: argparse.Namespace) -> int:
    from .validate import table_text, validate

    cfg = _config(args)
    if args.fresh:
        (args.out / "checkpoint.json").unlink(missing_ok=True)
    summary = validate(cfg, out=args.out, scheduler=args.scheduler, workers=args.workers,
                       resume=args.resume, prediction_runs=args.prediction_runs,
                       progress=not args.no_progress, bolted=not args.no_bolted,
                       protocols=PROTOCOLS if args.protocol == "both" else (args.protocol,))
    print(table_text(summary))
    print(f"wrote {args.out}")
    return 0


cmd_calibrate = _guarded(_calibrate)
cmd_validate = _guarded(_validate)
