"""Command line: `impactsim build MODEL`, `impactsim fmus`, ... (one subcommand per task)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .paths import FMUS, MODELICA


def _building(fn):  # noqa: ANN001, ANN202
    """A build command: the compiler and its errors are imported only here (casadi, pymoca)."""
    def run(args: argparse.Namespace) -> int:
        from . import build
        from .compiler.errors import CompilerError

        try:
            return fn(args, build)
        except (CompilerError, build.ManifestError) as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
    return run


@_building
def _cmd_build(args: argparse.Namespace, build) -> int:  # noqa: ANN001
    name = args.name or args.model.split(".")[-1] + ("" if args.fmi == 2 else f"_fmi{args.fmi}")
    path = build.build_one(Path(args.library), args.model, name, args.fmi, Path(args.out))
    print(f"built {path}")
    return 0


@_building
def _cmd_fmus(args: argparse.Namespace, build) -> int:  # noqa: ANN001
    result = build.build_all(Path(args.manifest), Path(args.out), force=args.force, jobs=args.jobs)
    built = {k: v for k, v in result.items() if v is not None}
    for name, seconds in built.items():
        print(f"  built {name}.fmu in {seconds:.2f} s")
    print(f"{len(built)} FMU(s) built, {len(result) - len(built)} up to date in {args.out}")
    return 0


def _cmd_export_ssp(args: argparse.Namespace) -> int:
    from .config import ConfigError, load_system
    from .ssp import export_ssp

    try:
        cs = load_system(Path(args.system) if args.system else None, speed=args.speed,
                         joint=args.joint, cc2_file=Path(args.cc2) if args.cc2 else None)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    path = export_ssp(cs, Path(args.out))
    print(f"wrote {path} (speed {cs.meta['presets']['speed']}, joint {cs.meta['presets']['joint']})")
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:
    from .config import ConfigError
    from .simulate import SimulationFailed, parse_sets, simulate

    try:
        simulate(args.speed, args.joint, system=Path(args.system) if args.system else None,
                 out_dir=Path(args.out), csv=args.csv,
                 progress=not args.no_progress, overrides=parse_sets(args.set or []),
                 resume=args.resume, build_missing=not args.no_build)
    except (ConfigError, SimulationFailed, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="impactsim", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("build", help="compile one Modelica model to an FMU")
    p.add_argument("model", help="full Modelica path, e.g. ImpactWrench.Joints.HopkinsonBar")
    p.add_argument("--fmi", type=int, choices=(2, 3), default=2)
    p.add_argument("--name", help="FMU name / model identifier (default: last path element)")
    p.add_argument("--library", default=str(MODELICA / "ImpactWrench"))
    p.add_argument("--out", default=str(FMUS))
    p.set_defaults(func=_cmd_build)

    p = sub.add_parser("fmus", help="build every FMU of the manifest that changed")
    p.add_argument("--manifest", default=str(MODELICA / "fmus.yaml"))
    p.add_argument("--out", default=str(FMUS))
    p.add_argument("--force", action="store_true", help="rebuild even if up to date")
    p.add_argument("--jobs", type=int, default=2)
    p.set_defaults(func=_cmd_fmus)

    p = sub.add_parser("export-ssp", help="write the configured system as an SSP (.ssp) file")
    p.add_argument("out", help="output .ssp path")
    p.add_argument("--system", help="system file (default configs/system.yaml)")
    p.add_argument("--speed", help="SPEED preset: slow | medium | fast")
    p.add_argument("--joint", help="JOINT preset (bolted | bar | hard | soft) or joint FMU path")
    p.add_argument("--cc2", help="C&C2 file (default: the system file's cc2)")
    p.set_defaults(func=_cmd_export_ssp)

    p = sub.add_parser("simulate", help="run SPEED x JOINT, write results/<run id>/ and a summary")
    p.add_argument("--speed", help="slow | medium | fast (default: the system file's speed:)")
    p.add_argument("--joint", help="bolted | bar | hard | soft or a joint FMU path (default: the "
                   "system file's fmus: joint: line)")
    p.add_argument("--system", help="system file (default configs/system.yaml)")
    p.add_argument("--out", default="results", help="results directory")
    p.add_argument("--csv", action="store_true", help="also write the tables as CSV")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="FMU parameter (hammer.jaws.k=3e10) or duration=, algorithm=, "
                   "certificate=local|doubling|reference (local: each impact again from its kept "
                   "state at rtol/10, the default); repeatable")
    p.add_argument("--resume", action="store_true",
                   help="reuse a complete earlier run of the same configuration and FMUs")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--no-build", action="store_true", help="use the FMUs as they are")
    p.set_defaults(func=_cmd_simulate)

    from .calibration.commands import add_parsers as add_calibration_parsers  # calibrate, validate
    add_calibration_parsers(sub)
    from .diagnosis.commands import add_parsers as add_diagnosis_parsers  # diagnose
    add_diagnosis_parsers(sub)

    args = parser.parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
