"""One candidate of a benchmark case diagnosed alone with the benchmark's options, every
evaluation of its search (and of the control's) written to JSON: where a fit stopped and why.

    .venv/bin/python benchmarks/trace_search.py CASE_DIR OUT_DIR EFFECT [--max-evaluations N]

writes OUT_DIR (the diagnosis) and OUT_DIR/search_trace.json: per evaluation the search's
thread, its budget, the point in the unit box (the fit's own parameters first, then the
re-fitted base ones) and the objective (chi²/N on the fitting bundles)."""

from __future__ import annotations

import argparse
import json
import sys
import threading
from pathlib import Path

from bench_diagnosis import add_run_options, diagnose_case

import impactsim.diagnosis.fit as fit
from impactsim.atomic import write_text
from impactsim.diagnosis.effects import EFFECTS


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("case", type=Path)
    p.add_argument("out", type=Path)
    p.add_argument("effect", choices=sorted(EFFECTS))
    add_run_options(p)
    a = p.parse_args(argv)
    if not (a.case / "case.yaml").is_file():
        p.error(f"{a.case}: not a diagnosis case (no case.yaml)")
    calls: list[dict] = []
    lock = threading.Lock()
    search = fit.grid_search

    def traced(f, x0, budget, **kw):  # noqa: ANN001, ANN202 - grid_search's own signature
        def logged(u):  # noqa: ANN001, ANN202
            v = f(u)
            with lock:
                calls.append({"thread": threading.current_thread().name, "budget": budget,
                              "u": [round(float(x), 6) for x in u], "value": float(v)})
            return v
        return search(logged, x0, budget, **kw)

    fit.grid_search = traced  # the diagnosis runs its fits on threads of this process
    try:
        diagnose_case(a.case, a.out, [a.effect], max_evaluations=a.max_evaluations, boot=a.boot,
                      calibration_evaluations=a.calibration_evaluations, scheduler="threads")
    finally:
        fit.grid_search = search
    write_text(a.out / "search_trace.json", json.dumps(calls, indent=1))
    top = json.loads((a.out / "diagnosis.json").read_text())["ranking"]
    print(json.dumps(top[0]["parameters"] if top else {}), f"{len(calls)} evaluations", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
