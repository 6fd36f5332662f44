"""Benchmark of the diagnosis' standard errors: K independent records of the same tool (the base
model with the generator's jaw-contact scatter, K draws of its phases, the full measurement
chain), each measured like a case's bundle. Per bundle: for every feature the spread of its value
across the records against the sigma one record gives it (stats.sigmas without the base term;
ratio 1 = honest), and chi²/N of every record against the mean of the others
(stats.leave_one_out_chi2; honest sigmas scatter about 1). With --case DIR (repeatable) each
bundle of that case is placed among the records: its chi²/N against their mean and the fraction
of records with a larger one. A bundle that none of the case's effects acts on (the bar bundles
of a bolted-joint effect, every bundle of the control) is a record of the same tool and should
look like one of them.

Writes benchmarks/results/scatter.json (atomically). Resumable: every record's features are kept
in --work.

    .venv/bin/python benchmarks/bench_scatter.py [--draws 40] \
        [--case results/bench_diagnosis/cases/case_head_misalignment]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm import tqdm

from impactsim.atomic import write_text
from impactsim.diagnosis.features import compute_features
from impactsim.diagnosis.generator import LAYOUT, record_bundles
from impactsim.diagnosis.pipeline import bundle_features
from impactsim.diagnosis.segmentation import segment
from impactsim.diagnosis.stats import leave_one_out_chi2, sigmas
from impactsim.measurement import read_case

HERE = Path(__file__).resolve().parent
SEED0 = 5000  # apart from the diagnosis benchmark's case seeds (1000 + i, 2000 + i)


def _record(k: int, work: Path) -> pd.DataFrame:
    path = work / f"record_{k:03d}.csv"
    if path.is_file():
        return pd.read_csv(path, dtype={"state": str})
    _, signals = record_bundles({}, seed=SEED0 + k)
    rows = []
    for b, (t, sig) in signals.items():
        rig, _, fs, _ = LAYOUT[b]
        f = compute_features(segment(t, sig, rig), fs, seed=k)
        sg = sigmas({b: f}, {})[b]
        s = f.summary
        rows += [(b, st, ft, float(s.at[(st, ft), "value"]), float(sg[(st, ft)]),
                  bool(s.at[(st, ft), "censored"])) for st, ft in s.index]
    df = pd.DataFrame(rows, columns=["bundle", "state", "feature", "value", "sigma", "censored"])
    write_text(path, df.to_csv(index=False))
    return df


def _wide(records: list[pd.DataFrame], bundle: str, col: str) -> pd.DataFrame:
    return pd.DataFrame([r[(r.bundle == bundle) & ~r.censored].set_index(["state", "feature"])[col]
                         for r in records]).reset_index(drop=True)


def _stats(x: np.ndarray) -> dict:
    x = x[np.isfinite(x)]
    return {"mean": round(float(np.mean(x)), 3), "median": round(float(np.median(x)), 3),
            "q90": round(float(np.quantile(x, 0.9)), 3), "max": round(float(np.max(x)), 3)}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--draws", type=int, default=40)
    p.add_argument("--case", type=Path, action="append", default=[],
                   help="a case folder to place among the records")
    p.add_argument("--work", type=Path, default=HERE.parent / "results" / "bench_scatter")
    p.add_argument("--out", type=Path, default=HERE / "results" / "scatter.json")
    a = p.parse_args(argv)
    a.work.mkdir(parents=True, exist_ok=True)
    records = [_record(k, a.work) for k in tqdm(range(a.draws), desc="records", unit="record")]
    out: dict = {"draws": a.draws, "seeds": f"{SEED0}..{SEED0 + a.draws - 1}", "bundles": {}, "cases": {}}
    values = {b: _wide(records, b, "value") for b in LAYOUT}
    sigma = {b: _wide(records, b, "sigma").reindex(columns=values[b].columns) for b in LAYOUT}
    for b in LAYOUT:
        v, s = values[b], sigma[b]
        ok = v.notna().sum() >= a.draws / 2
        v, s = v.loc[:, ok], s.loc[:, ok]
        ratio = v.std(ddof=1) / np.sqrt((s ** 2).mean())
        chi = leave_one_out_chi2(v.to_numpy(), s.to_numpy())
        out["bundles"][b] = {"rows": int(ok.sum()), "chi2_per_n": _stats(chi),
                             "spread_over_sigma_median": round(float(ratio.median()), 3),
                             "spread_over_sigma": {f"{st}/{ft}": round(float(r), 3)
                                                   for (st, ft), r in ratio.items()}}
    for case_dir in a.case:
        case = read_case(case_dir)
        placed = {}
        for b in case.bundles:
            if b not in values:
                continue
            f = bundle_features(case.bundles[b])[1]
            sg = sigmas({b: f}, {})[b]
            v = values[b]
            keys = [k for k in v.columns if k in f.summary.index and not f.summary.at[k, "censored"]]
            m = np.array([[f.summary.at[k, "value"] for k in keys]])
            # the case as one more record, against all the others
            s_case = sg[keys].to_numpy()[None]
            x = float(leave_one_out_chi2(np.vstack([v[keys].to_numpy(), m]),
                                         np.vstack([sigma[b][keys].to_numpy(), s_case]))[-1])
            chi = leave_one_out_chi2(v[keys].to_numpy(), sigma[b][keys].to_numpy())
            placed[b] = {"chi2_per_n": round(x, 3),
                         "fraction_of_records_above": round(float(np.mean(chi > x)), 3)}
        out["cases"][str(case_dir)] = placed
    write_text(a.out, json.dumps(out, indent=2))
    for b, r in out["bundles"].items():
        print(f"{b:10s} {r['rows']:3d} rows  chi2/N {r['chi2_per_n']}  spread/sigma median "
              f"{r['spread_over_sigma_median']}")
    for c, placed in out["cases"].items():
        print(c, placed)
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
