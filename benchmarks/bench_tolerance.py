"""Benchmark of the solver tolerance against the diagnosis' resolution: the base model (FMU
defaults) simulated for every bundle of a case at several Co-Simulation tolerances, each run
measured like the case's bundle. Per bundle and tolerance: chi²/N of the feature differences to
the tightest run in units of the diagnosis' sigma (stats.sigmas: measured and simulated standard
errors), against what two independent simulations of that length would give from their own
standard errors (their sampling error, which sigma already holds). The impacts are chaotic: any
change of the numerics, like a new draw of the scatter, moves every impact after a while, so
the question is whether the tolerance adds more than a new draw would. `--explicit` adds runs
with Dormand-Prince alone (`solver.method` 1) at the given tolerances, against the same
reference: what the automatic stiff steps (RODAS4, the default) change.

Writes benchmarks/results/tolerance.json (atomically).

    .venv/bin/python benchmarks/bench_tolerance.py [--case ../shared/data/examples/ex_none] \
        [--rtols 1e-8,1e-9,1e-10] [--explicit 1e-8]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from impactsim.atomic import write_text
from impactsim.diagnosis.localisation import localise
from impactsim.diagnosis.pipeline import bundle_features, simulated_bundle
from impactsim.diagnosis.run import default_simulator
from impactsim.diagnosis.stats import sigmas, standard_errors
from impactsim.measurement import read_case
from impactsim.paths import REPO, shared_dir

HERE = Path(__file__).resolve().parent
DEFAULT_CASE = (shared_dir() or REPO.parent / "shared") / "data" / "examples" / "ex_none"
METHODS = {0: "automatic", 1: "explicit"}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", type=Path, default=DEFAULT_CASE)
    p.add_argument("--rtols", default="1e-8,1e-9,1e-10", help="the last is the reference")
    p.add_argument("--explicit", default="", help="tolerances to run with Dormand-Prince alone too")
    p.add_argument("--out", type=Path, default=HERE / "results" / "tolerance.json")
    a = p.parse_args(argv)
    rtols = [float(r) for r in a.rtols.split(",")]
    if len(rtols) < 2:
        p.error("--rtols: at least two tolerances (the last is the reference)")
    # (rtol, solver.method): 0 automatic, the default; 1 Dormand-Prince alone
    runs = [(r, 0) for r in rtols] + [(float(r), 1) for r in a.explicit.split(",") if r]
    case = read_case(a.case)
    measured = {n: bundle_features(b)[1] for n, b in case.bundles.items()}
    metas = {n: b.meta for n, b in case.bundles.items()}
    feats, wall = {}, {}
    for rtol, method in tqdm(runs, desc="tolerances"):
        sim = default_simulator(case, rtol=rtol)
        t0 = time.perf_counter()
        out = sim({"solver.method": method})
        wall[rtol, method] = time.perf_counter() - t0
        feats[rtol, method] = {n: simulated_bundle(o, metas[n])[1] for n, o in out.items()}
    ref = feats[rtols[-1], 0]
    sig = sigmas(measured, ref)
    t_ref = localise(measured, ref, sig)
    se_ref = {b: standard_errors(f) for b, f in ref.items()}
    rows = []
    for rtol, method in [r for r in runs if r != (rtols[-1], 0)]:
        se = {b: standard_errors(f) for b, f in feats[rtol, method].items()}
        j = localise(measured, feats[rtol, method], sig).merge(t_ref, on=["bundle", "state", "feature"],
                                                       suffixes=("", "_ref"))
        j["dz"] = (j.simulated - j.simulated_ref).astype(float) / j.sigma.astype(float)
        j["draw"] = [(se[b].get((s, f), np.nan) ** 2 + se_ref[b].get((s, f), np.nan) ** 2) / g ** 2
                     for b, s, f, g in zip(j.bundle, j.state, j.feature, j.sigma.astype(float))]
        j = j[np.isfinite(j.dz) & np.isfinite(j.draw)]
        for b, g in j.groupby("bundle"):
            worst = g.loc[g.dz.abs().idxmax()]
            rows.append({"bundle": b, "rtol": rtol, "method": METHODS[method], "rows": len(g),
                         "chi2_per_row": float(np.mean(g.dz ** 2)),
                         "new_draw_chi2_per_row": float(g.draw.mean()),
                         "worst": {"state": worst.state, "feature": worst.feature, "dz": float(worst.dz)}})
    res = {"case": a.case.name, "reference_rtol": rtols[-1], "parameters": "FMU defaults",
           "simulation_wall_s": {f"{r:g} {METHODS[m]}": w for (r, m), w in wall.items()}, "bundles": rows}
    write_text(a.out, json.dumps(res, indent=1) + "\n")
    for r in rows:
        print(f"{r['bundle']:10s} rtol {r['rtol']:g} {r['method']:9s}: chi²/N {r['chi2_per_row']:.3f} "
              f"(a new draw {r['new_draw_chi2_per_row']:.3f}), worst {r['worst']['state']}/"
              f"{r['worst']['feature']} {r['worst']['dz']:+.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
