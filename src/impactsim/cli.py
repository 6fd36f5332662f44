"""Command line: `impactsim build MODEL`, `impactsim fmus`, ... (one subcommand per task)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import build
from .compiler.errors import CompilerError


def _cmd_build(args: argparse.Namespace) -> int:
    name = args.name or args.model.split(".")[-1] + ("" if args.fmi == 2 else f"_fmi{args.fmi}")
    path = build.build_one(Path(args.library), args.model, name, args.fmi, Path(args.out))
    print(f"built {path}")
    return 0


def _cmd_fmus(args: argparse.Namespace) -> int:
    result = build.build_all(Path(args.manifest), Path(args.out), force=args.force, jobs=args.jobs)
    built = {k: v for k, v in result.items() if v is not None}
    for name, seconds in built.items():
        print(f"  built {name}.fmu in {seconds:.2f} s")
    print(f"{len(built)} FMU(s) built, {len(result) - len(built)} up to date in {args.out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="impactsim", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("build", help="compile one Modelica model to an FMU")
    p.add_argument("model", help="full Modelica path, e.g. ImpactWrench.Joints.HopkinsonBar")
    p.add_argument("--fmi", type=int, choices=(2, 3), default=2)
    p.add_argument("--name", help="FMU name / model identifier (default: last path element)")
    p.add_argument("--library", default=str(build.DEFAULT_LIBRARY))
    p.add_argument("--out", default=str(build.DEFAULT_OUT))
    p.set_defaults(func=_cmd_build)

    p = sub.add_parser("fmus", help="build every FMU of the manifest that changed")
    p.add_argument("--manifest", default=str(build.DEFAULT_MANIFEST))
    p.add_argument("--out", default=str(build.DEFAULT_OUT))
    p.add_argument("--force", action="store_true", help="rebuild even if up to date")
    p.add_argument("--jobs", type=int, default=2)
    p.set_defaults(func=_cmd_fmus)

    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except (CompilerError, build.ManifestError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
