"""Where a benchmark miss comes from: each case of a bench_diagnosis work folder diagnosed again
with its true effect's candidate pinned at the true parameters (read from the case's answer
file, which only benchmarks read), beside what the blind diagnosis fitted. A candidate that is
significant at the truth but not at its fit is a search miss; one that is not significant even
at the truth is a miss of the significance rule's power on that draw (or of the base
calibration, which the pinned candidate still re-fits through its profile).

    .venv/bin/python benchmarks/bench_at_truth.py --work results/bench_seed3000 \
        --truths socket_backlash --out results/at_truth_seed3000.json

`--scales 1,1.0001,0.8` pins the candidate at the true parameters times each factor in turn (one
entry per factor under "pinned"): how far a verdict at the truth survives a change of the
parameters far below anything a fit resolves (the impact regimes are chaotic), and how the
candidate fares along its own axis.

The pinned candidate keeps everything else of the blind diagnosis: the base calibration, the
control, the re-fitted base parameters and the profile of its calibrated ones; only its own
parameters' ranges shrink to the true value (a relative width of PIN_WIDTH, so that the fit's
unit box stays defined). Its magnitude-0 reference (ranking.py) is then the truth too, so only
the rule's main test is read here: the credited delta chi² and its 5 % bootstrap quantile.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

from bench_diagnosis import add_run_options, diagnose_case

from impactsim.atomic import write_text
from impactsim.diagnosis.effects import EFFECTS
from impactsim.diagnosis.generator import answer_path
from impactsim.diagnosis.replicates import options_error

PIN_WIDTH = 1e-6
KEYS = ("reduction", "gap_diagnose_after", "delta_chi2", "delta_chi2_signature", "delta_chi2_lower",
        "delta_chi2_threshold", "chi2_signature_before", "chi2_critical", "significant")


@contextmanager
def pinned(name: str, truth: Mapping[str, float], scale: float = 1.0) -> Iterator[None]:
    """EFFECTS[name] with its own parameters that `truth` names held at their true values times
    `scale`, for the duration of the block (the vocabulary is module state that run.py and
    ranking.py read)."""
    eff = EFFECTS[name]
    params = {}
    for p, (default, lo, hi) in eff.parameters.items():
        if p in truth:
            v = float(truth[p]) * scale
            if not lo <= v <= hi or v == 0.0:
                raise ValueError(f"{name}: pinned {p} = {v} (truth x {scale:g}) outside its range "
                                 f"[{lo}, {hi}] or 0")
            params[p] = (v, v * (1 - PIN_WIDTH), v * (1 + PIN_WIDTH))
        else:
            params[p] = (default, lo, hi)
    EFFECTS[name] = replace(eff, parameters=params)
    try:
        yield
    finally:
        EFFECTS[name] = eff


def row_of(diagnosis: Mapping, effect: str) -> dict[str, object]:
    r = next((r for r in diagnosis["ranking"] if r["effect"] == effect), None)
    if r is None:
        return {"ranked": False}
    return {"parameters": r["parameters"], **{k: r.get(k) for k in KEYS}, "verdict": diagnosis["verdict"]}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--work", type=Path, required=True, help="a bench_diagnosis.py --work folder")
    p.add_argument("--truths", default=",".join(EFFECTS), help="cases by their true effect")
    add_run_options(p)
    p.add_argument("--jaw-scatter", type=float, default=0.0, help="as impactsim diagnose --jaw-scatter")
    p.add_argument("--replicates", type=int, default=1, help="as impactsim diagnose --replicates")
    p.add_argument("--scales", default="1", help="pin at the truth times each of these factors")
    p.add_argument("--out", type=Path, required=True)
    a = p.parse_args(argv)
    wrong = options_error(a.jaw_scatter, a.replicates)
    if wrong:
        p.error(wrong)
    try:
        scales = [float(x) for x in a.scales.split(",") if x.strip()]
        if not scales or min(scales) <= 0:
            raise ValueError(a.scales)
    except ValueError:
        p.error(f"--scales: expected comma-separated positive numbers, got {a.scales!r}")
    # the simulation options name the output folder: runs with other options never mix
    tag = "at_truth" if a.jaw_scatter == 0 else f"at_truth_scatter{a.jaw_scatter:g}x{a.replicates}"
    rows = []
    for truth in [t.strip() for t in a.truths.split(",") if t.strip()]:
        if truth not in EFFECTS:
            p.error(f"unknown effect {truth!r}; expected one of {list(EFFECTS)}")
        case = a.work / "cases" / f"case_{truth}"
        answer_file = answer_path(case)
        blind = a.work / "diagnoses" / f"case_{truth}" / "diagnosis.json"
        if not answer_file.is_file() or not blind.is_file():
            p.error(f"{truth}: needs {answer_file} and {blind} (run bench_diagnosis.py first)")
        answer = json.loads(answer_file.read_text())
        t0 = time.perf_counter()
        pins = []
        for scale in scales:
            out = a.work / (tag if scale == 1 else f"{tag}_x{scale:g}") / f"case_{truth}"
            if not (out / "diagnosis.json").exists():
                with pinned(truth, answer["parameters"], scale):
                    # in this process (threads): the pinned vocabulary is module state
                    diagnose_case(case, out, [truth], max_evaluations=a.max_evaluations, boot=a.boot,
                                  calibration_evaluations=a.calibration_evaluations,
                                  jaw_scatter=a.jaw_scatter, replicates=a.replicates,
                                  scheduler="threads")
            pins.append({"scale": scale, **row_of(json.loads((out / "diagnosis.json").read_text()), truth)})
            t = pins[-1]
            print(f"{truth:>24s} x {scale:g}: q05 {t.get('delta_chi2_lower')} (credited "
                  f"{t.get('delta_chi2_signature')}, reduction {t.get('reduction')})", flush=True)
        row = {"truth": truth, "true_parameters": answer["parameters"],
               "blind": row_of(json.loads(blind.read_text()), truth)}
        # the first factor-1 pin keeps the key earlier files have; the others are listed
        at = next((x for x in pins if x["scale"] == 1), None)
        if at is not None:
            row["at_truth"] = {k: v for k, v in at.items() if k != "scale"}
        if len(pins) > 1 or at is None:
            row["pinned"] = pins
        rows.append({**row, "diagnose_s": time.perf_counter() - t0})
        print(f"{truth:>24s}: blind q05 {row['blind'].get('delta_chi2_lower')}", flush=True)
    write_text(a.out, json.dumps({"work": str(a.work), "pin_width": PIN_WIDTH, "scales": scales,
                                  "jaw_scatter": a.jaw_scatter, "replicates": a.replicates, "cases": rows},
                                 indent=2))
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
