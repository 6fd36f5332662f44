"""Diagnosis benchmark: cases from the project's own models with a withheld effect (all eight and
the control by default), each diagnosed blind; writes the confusion table, the holdout reduction
of the true effect, ambiguity (runner-up within the significance margin), the truths the report
states not identifiable from the case's signals, and run times to
benchmarks/results/diagnosis.json. Resumable: a case whose diagnosis.json exists is not redone.

    .venv/bin/python benchmarks/bench_diagnosis.py                       # full (25-45 min on 2 cores)
    .venv/bin/python benchmarks/bench_diagnosis.py --truths none,anvil_torsion_mode \
        --candidates anvil_torsion_mode,battery_sag --duration-scale 0.5 --max-evaluations 4
    .venv/bin/python benchmarks/bench_diagnosis.py --seed 2000 --work results/bench_seed2000 \
        --out benchmarks/results/diagnosis_seed2000.json           # a second set of cases
    .venv/bin/python benchmarks/bench_diagnosis.py --structure foreign --seed 6000 \
        --work results/bench_foreign6000 --out benchmarks/results/diagnosis_foreign6000.json  # tuning set
    .venv/bin/python benchmarks/bench_diagnosis.py --scheduler tcp://host:8786   # on a cluster
    .venv/bin/python benchmarks/bench_diagnosis.py --reaction --truths none,hand_reaction \
        --work results/bench_reaction --out benchmarks/results/diagnosis_reaction.json
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from functools import partial
from pathlib import Path

from impactsim.atomic import write_text
from impactsim.cluster import Cluster
from impactsim.diagnosis.base_calibration import BaseCalibrator
from impactsim.diagnosis.effects import EFFECTS
from impactsim.diagnosis.generator import STRUCTURES, answer_path, generate_case
from impactsim.diagnosis.replicates import options_error
from impactsim.diagnosis.run import default_simulator, diagnose
from impactsim.diagnosis.simulation import DEFAULT_ENGINE, ENGINES, RTOL, rtol_error

HERE = Path(__file__).resolve().parent


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--truths", default="none," + ",".join(EFFECTS))
    p.add_argument("--candidates", default=",".join(EFFECTS))
    p.add_argument("--duration-scale", type=float, default=1.0)
    add_run_options(p)
    p.add_argument("--seed", type=int, default=1000,
                   help="first case seed (the case of truth i gets seed + i): another set of cases, "
                        "to see whether the verdicts hold beyond one draw of the scatter")
    p.add_argument("--jaw-scatter", type=float, default=0.0, help="as impactsim diagnose --jaw-scatter")
    p.add_argument("--replicates", type=int, default=1, help="as impactsim diagnose --replicates")
    p.add_argument("--rtol", type=float, default=RTOL, help="as impactsim diagnose --rtol")
    p.add_argument("--no-calibrate", action="store_true", help="FMU defaults as the base")
    p.add_argument("--engine", choices=ENGINES, default=DEFAULT_ENGINE,
                   help="as impactsim diagnose --engine; the cases are made by the same engine")
    p.add_argument("--structure", choices=sorted(STRUCTURES), default="own",
                   help="the cases' truth besides the effect: own (the base model's laws) or foreign "
                        "(other laws, generator.STRUCTURES): structure the diagnosis was not built from")
    p.add_argument("--reaction", action="store_true",
                   help="every bundle of every case carries the reaction torque at the grip "
                        "(reaction_torque_Nm): rigs with a reaction-torque sensor")
    p.add_argument("--work", type=Path, default=HERE.parent / "results" / "bench_diagnosis")
    p.add_argument("--out", type=Path, default=HERE / "results" / "diagnosis.json")
    p.add_argument("--scheduler", help="run the cases as tasks on this Dask cluster (local: a "
                   "LocalCluster of --workers processes; or a scheduler's tcp://host:port), their "
                   "candidate fits too; default: one case after the other")
    p.add_argument("--workers", type=int, default=2, help="processes of a local cluster")
    a = p.parse_args(argv)
    truths = [t.strip() for t in a.truths.split(",") if t.strip()]
    cands = [c.strip() for c in a.candidates.split(",") if c.strip()]
    rows = []
    every = ["none", *EFFECTS]
    bad = [t for t in truths + cands if t not in every]
    if bad:
        p.error(f"unknown effect(s) {bad}; expected none or one of {list(EFFECTS)}")
    wrong = options_error(a.jaw_scatter, a.replicates) or rtol_error(a.rtol)
    if wrong:
        p.error(wrong)
    for truth in truths:
        made_by = _made_by(a.work / "cases" / f"case_{truth}")
        if made_by not in (None, (a.engine, a.structure, a.reaction)):
            p.error(f"{a.work}: case_{truth} was made by engine, structure and reaction {made_by}, "
                    f"not {(a.engine, a.structure, a.reaction)}; use another --work")
    if a.scheduler is None:  # one case after the other, each fitting on its own local cluster
        rows = [_case(a, truth, every, cands) for truth in truths]
    else:  # the cases are tasks on the cluster, and their candidate fits too (cluster.py)
        with Cluster(a.scheduler, a.workers) as cluster:
            futures = [cluster.client.submit(_case, a, t, every, cands, pure=False) for t in truths]
            rows = [f.result() for f in futures]
    result = {"machine": machine_gauge(), "truths": truths, "candidates": cands,
              "duration_scale": a.duration_scale,
              "max_evaluations": a.max_evaluations, "calibrated_base": not a.no_calibrate,
              "jaw_scatter": a.jaw_scatter, "replicates": a.replicates, "rtol": a.rtol,
              "engine": a.engine, "structure": a.structure, "reaction": a.reaction, "cases": rows,
              "confusion": {r["truth"]: r["verdict"] for r in rows},
              "correct": sum(r["correct"] for r in rows),
              "stated_not_identifiable": [r["truth"] for r in rows if r["stated_not_identifiable"]],
              "n": len(rows)}
    a.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = a.out.with_name(a.out.name + ".tmp")
    tmp.write_text(json.dumps(result, indent=2))
    os.replace(tmp, a.out)
    unseen = result["stated_not_identifiable"]
    print(f"{result['correct']}/{result['n']} correct"
          + (f"; stated not identifiable from these signals: {', '.join(unseen)}" if unseen else "")
          + f"; wrote {a.out}")
    return 0


def _case(a: argparse.Namespace, truth: str, every: list[str], cands: list[str]) -> dict:
    """One case: made (unless it exists), diagnosed blind (unless diagnosed before), its row."""
    case = a.work / "cases" / f"case_{truth}"
    out = a.work / "diagnoses" / f"case_{truth}"
    t0 = time.perf_counter()
    if not (case / "case.yaml").exists():
        # the seed follows the truth, not its position, so a subset run makes the same cases
        generate_case(case, None if truth == "none" else truth, seed=a.seed + every.index(truth),
                      duration_scale=a.duration_scale, engine=a.engine, structure=a.structure,
                      reaction=a.reaction)
    t_gen = time.perf_counter() - t0
    timing = out / "bench_timing.json"
    if not (out / "diagnosis.json").exists():
        diagnose_case(case, out, cands, max_evaluations=a.max_evaluations, boot=a.boot,
                      calibration_evaluations=None if a.no_calibrate else a.calibration_evaluations,
                      jaw_scatter=a.jaw_scatter, replicates=a.replicates, rtol=a.rtol,
                      engine=a.engine)
        t_diag = time.perf_counter() - t0 - t_gen
        write_text(timing, json.dumps({"diagnose_s": t_diag}))
    else:  # resumed: the time of the run that made it, if it was recorded
        t_diag = json.loads(timing.read_text())["diagnose_s"] if timing.exists() else None
    d = json.loads((out / "diagnosis.json").read_text())
    right = next((r for r in d["ranking"] if r["effect"] == truth), {})  # the truth's candidate
    # the drawn magnitudes beside the fit, so a set's JSON shows a search miss on its own
    answer = json.loads(answer_path(case).read_text())
    row = {"truth": truth, "verdict": d["verdict"], "correct": d["verdict"] == truth,
           # no verdict, and the report says these signals cannot show the truth (identifiability
           # first): not found, but not a guess either
           "stated_not_identifiable": d["verdict"] == "none" and right.get("identifiable") is False,
           "truth_reduction": right.get("reduction"),
           "truth_delta_chi2": right.get("delta_chi2"),
           "truth_delta_chi2_signature": right.get("delta_chi2_signature"),
           "truth_delta_chi2_lower": right.get("delta_chi2_lower"),
           "within_margin": [r["effect"] for r in d["ranking"] if r.get("within_margin")],
           "ranking": [r["effect"] for r in d["ranking"]],
           "truth_parameters": answer["parameters"],
           "truth_fitted": right.get("parameters"),
           # the best candidate's holdout drawn again (stability.py), in brief
           "stability": {k: d["stability"][k] for k in
                         ("effect", "significant_in", "of", "reduction_range")}
           if d.get("stability") else None,
           "gap": d["baseline"]["gap"], "base_parameters": d["baseline"]["parameters"],
           "generate_s": t_gen, "diagnose_s": t_diag,
           "missing": d["missing"]}
    took = f"{t_diag:.0f} s" if t_diag is not None else "resumed, not timed"
    print(f"{truth:>24s} -> {d['verdict']:<24s} ({took})", flush=True)
    return row


def _made_by(case: Path) -> tuple[str, str, bool] | None:
    """The engine, the structure and whether the bundles carry the reaction torque, of an
    existing case (its answer's; "fmu", "own" and False before they were recorded), None if
    the case is not there yet."""
    if not (case / "case.yaml").exists() or not answer_path(case).exists():
        return None
    answer = json.loads(answer_path(case).read_text())
    return answer.get("engine", "fmu"), answer.get("structure", "own"), bool(answer.get("reaction"))


def add_run_options(p: argparse.ArgumentParser) -> None:
    """The options of diagnose_case with the benchmark's defaults: bench_at_truth.py and
    trace_search.py take them from here, so that their runs are the blind run's unless told."""
    p.add_argument("--max-evaluations", type=int, default=6)
    p.add_argument("--boot", type=int, default=200)
    p.add_argument("--calibration-evaluations", type=int, default=3)


def diagnose_case(case: Path, out: Path, effects: list[str], *, max_evaluations: int, boot: int,
                  calibration_evaluations: int | None, jaw_scatter: float = 0.0, replicates: int = 1,
                  rtol: float = RTOL, engine: str = DEFAULT_ENGINE, scheduler: str = "local") -> None:
    """One benchmark diagnosis with the benchmark's options (`calibration_evaluations` None: no
    base calibration); bench_at_truth.py runs its pinned cases through this too, so that they
    differ from the blind run in the pinned candidate only. `scheduler` "threads": the
    candidate fits in this process, where a caller's changes to the modules reach them."""
    cal = None if calibration_evaluations is None else BaseCalibrator(max_nfev=calibration_evaluations,
                                                                      engine=engine)
    diagnose(case, out, effects=effects, max_evaluations=max_evaluations, n_boot=boot, calibrator=cal,
             scheduler=scheduler,
             simulator_factory=partial(default_simulator, jaw_scatter=jaw_scatter, replicates=replicates,
                                       rtol=rtol, engine=engine))


def machine_gauge() -> dict[str, object]:
    """What the run times were taken on: the CPU, bench_runtime's gauge (0.5 s of the bar rig
    recorded, best of three; runtime.json holds the same figure) and a gauge no change of the
    project moves (a plain Python loop, best of three), measured when the JSON is written.
    Machines of the same kind have differed by 4x in them; the FMUs got 1.4-1.7x faster in
    commit 2bb2a7c, which moved the first gauge but not the second."""
    from bench_runtime import RECORDED, recorded

    def python_loop() -> float:
        best = float("inf")
        for _ in range(3):
            t0 = time.perf_counter()
            sum(i * i for i in range(10**7))
            best = min(best, time.perf_counter() - t0)
        return best

    cpu = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                if line.startswith("model name")), "") if Path("/proc/cpuinfo").is_file() else ""
    fmu = HERE.parent / "fmus" / "HammerOnBar.fmu"
    return {"cpu": cpu, "cpus": os.cpu_count(),
            "HammerOnBar_recorded_0_5s_s": recorded(fmu, RECORDED["HammerOnBar"]) if fmu.is_file() else None,
            "python_loop_1e7_s": python_loop()}


if __name__ == "__main__":
    sys.exit(main())
