"""Benchmark: what each level law of the C motor/battery key element can give across the three
power levels, as evidence for the Table 1 floors.

The peak ratios slow/medium and fast/medium are what a calibration on medium cannot change
(it sets the absolute level through the contact stiffness); Table 1 has 115.5/192.2 = 0.601 and
209.0/192.2 = 1.087. For each level law (`motor.speed_control` false: open-loop PWM duty;
true: speed control with the full-duty line and current limit as ceiling) the script runs the
validated point (`results/validation/summary.json`, else the calibration defaults) and a sweep
of the mechanism's timing parameters (each ×0.5 and ×2, and a grid of spring preload × rate),
each point as `impactsim validate` predicts a level: the same Monte-Carlo runs and main-impact
rule. `--fit`: instead, for each law, a global search (differential evolution) of the shared
constants of motor, spring, jaws and socket for the set that best meets all three Table 1
rows at once (in units of the floors: mean within 5 %, std within 25 %; a cost <= 6 meets every
floor); the best point is run again with 30 Monte-Carlo runs per level. That is more than
either validation protocol may use (it sees every level), so a law that misses here cannot meet
the floors by calibration. `--loo`: the same search on two levels only, the third predicted
(leave one out, with those constants free), for the law that can fit all three. Writes
benchmarks/results/levels.json (levels_fit.json with --fit, levels_loo.json with --loo),
atomically, and prints the table.

    .venv/bin/python benchmarks/bench_levels.py [--runs 6] [--quick | --fit | --loo]
                                                [--generations 2 --popsize 3]
"""

from __future__ import annotations

import argparse
import itertools
import json
import time
from typing import Any

import numpy as np
from scipy import optimize

from impactsim.atomic import write_text
from impactsim.calibration.config import load_config
from impactsim.calibration.execution import Runner
from impactsim.calibration.reference import SPEEDS, load_table1
from impactsim.calibration.scatter import monte_carlo
from impactsim.paths import REPO, RESULTS

OUT = REPO / "benchmarks" / "results" / "levels.json"
OUT_FIT = REPO / "benchmarks" / "results" / "levels_fit.json"
OUT_LOO = REPO / "benchmarks" / "results" / "levels_loo.json"
CONFIRM_RUNS = 30  # Monte-Carlo runs per level of a search's best point, as `impactsim validate` predicts
# the searched constants (log-scaled bounds), the same at every level
SEARCH = {"socket.k": (6000.0, 40000.0), "spring.F0": (80.0, 400.0), "spring.k": (15000.0, 1.0e5),
          "jaws.h": (2.0e-3, 8.0e-3), "motor.d_m": (6.0e-4, 5.0e-3)}
LAWS = {"pwm": {"motor.speed_control": False}, "speed_control": {"motor.speed_control": True}}
ONE_AT_A_TIME = ["motor.d_m", "motor.n_full_rpm", "motor.tau_max", "spring.F0", "spring.k", "cam.lead",
                 "hammer.J", "hammer.m", "jaws.h", "jaws.phi_gap0", "rotor.J", "gear.ratio"]
GRID = {"spring.F0": [80.0, 140.0, 200.0, 300.0], "spring.k": [15000.0, 25000.0, 40000.0, 70000.0]}


def validated_values(cfg: Any) -> dict[str, float]:
    path = RESULTS / "validation" / "summary.json"
    if path.is_file():
        return dict(json.loads(path.read_text())["values"])
    return {n: p.start for n, p in cfg.parameters.items()}


def point(runner: Runner, values: dict[str, float], cfg: Any, runs: int,
          speeds: tuple[str, ...] = SPEEDS) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for speed in speeds:
        peaks, feats, evals = monte_carlo(runner, values, speed, cfg.runs.duration, runs,
                                          seed0=cfg.runs.seed0 + 50000, uniform=cfg.uniform())
        out[speed] = {"mean": float(peaks.mean()) if peaks.size else float("nan"),
                      "std": float(peaks.std(ddof=1)) if peaks.size > 1 else float("nan"),
                      "n": int(peaks.size), "motor_rpm": float(feats.get("motor_rpm_mean", float("nan"))),
                      "failed": sum(not e.ok for e in evals)}
    if len(speeds) == len(SPEEDS):
        m = out["medium"]["mean"]
        out["ratio_slow"] = out["slow"]["mean"] / m
        out["ratio_fast"] = out["fast"]["mean"] / m
    return out


def sweep(runner: Runner, cfg: Any, base: dict[str, float], defaults: dict[str, float], runs: int,
          quick: bool) -> list[dict[str, Any]]:
    rows = []
    for law, switch in LAWS.items():
        at = {**base, **switch}
        rows.append({"law": law, "change": {}, **point(runner, at, cfg, runs)})
        names = ONE_AT_A_TIME[:3] if quick else ONE_AT_A_TIME
        for name, f in itertools.product(names, (0.5, 2.0)):
            v0 = at.get(name, defaults[name])
            change = {name: v0 * f}
            if name == "motor.tau_max" and v0 >= 10:  # inactive default: try limits that act
                change = {name: 0.12 * f}
            if name == "motor.n_full_rpm":
                change = {name: max(16000.0, v0 * f)}
            rows.append({"law": law, "change": change, **point(runner, {**at, **change}, cfg, runs)})
        if not quick:
            for F0, k in itertools.product(GRID["spring.F0"], GRID["spring.k"]):
                change = {"spring.F0": F0, "spring.k": k}
                rows.append({"law": law, "change": change, **point(runner, {**at, **change}, cfg, runs)})
    return rows


def _cost(pt: dict[str, Any], table: Any, speeds: tuple[str, ...] = SPEEDS) -> float:
    c = 0.0
    for speed in speeds:
        row = table.speeds[speed]
        m, sd = pt[speed]["mean"], pt[speed]["std"]
        if not (np.isfinite(m) and np.isfinite(sd)):
            return 1e6
        c += ((m - row.mean) / (0.05 * row.mean)) ** 2 + ((sd - row.std) / (0.25 * row.std)) ** 2
    return float(c)


def fit_law(runner: Runner, cfg: Any, base: dict[str, float], switch: dict[str, bool], table: Any,
            runs: int, generations: int, popsize: int, seed: int,
            speeds: tuple[str, ...] = SPEEDS) -> dict[str, Any]:
    """The search on the rows of `speeds` only; the best point then run again with
    `CONFIRM_RUNS` Monte-Carlo runs at every level (the others predicted)."""
    names = list(SEARCH)
    lo = np.log([SEARCH[n][0] for n in names])
    hi = np.log([SEARCH[n][1] for n in names])
    seen: list[dict[str, Any]] = []

    def costs(xs: np.ndarray) -> np.ndarray:  # one column per member: the whole population at once
        out = []
        for x in xs.T:
            vals = {**base, **switch, **{n: float(np.exp(v)) for n, v in zip(names, x)}}
            pt = point(runner, vals, cfg, runs, speeds)
            seen.append({"values": {n: vals[n] for n in names}, "cost": _cost(pt, table, speeds), **pt})
            out.append(seen[-1]["cost"])
        return np.array(out)

    res = optimize.differential_evolution(costs, list(zip(lo, hi)), maxiter=generations, popsize=popsize,
                                          seed=seed, vectorized=True, polish=False, tol=0,
                                          updating="deferred")
    best = min(seen, key=lambda r: r["cost"])
    confirmed = point(runner, {**base, **switch, **best["values"]}, cfg, CONFIRM_RUNS)
    confirmed["rel_error"] = {sp: {"mean": confirmed[sp]["mean"] / table.speeds[sp].mean - 1,
                                   "std": confirmed[sp]["std"] / table.speeds[sp].std - 1} for sp in SPEEDS}
    return {"fitted_on": list(speeds), "best": best, "confirmed": confirmed, "evaluations": len(seen),
            "message": str(res.message), "all": seen}


def main_fit(args: argparse.Namespace) -> None:
    cfg = load_config()
    table = load_table1()
    base = validated_values(cfg)
    t0 = time.perf_counter()
    out: dict[str, Any] = {"search": {n: list(b) for n, b in SEARCH.items()}, "runs_per_level": args.runs,
                           "generations": args.generations, "popsize": args.popsize, "laws": {}}
    with Runner(cfg.make_engine(), scheduler="local", workers=2, progress=True) as runner:
        for law, switch in LAWS.items():
            out["laws"][law] = fit_law(runner, cfg, base, switch, table, args.runs, args.generations,
                                         args.popsize, seed=1)
            write_text(OUT_FIT, json.dumps(out, indent=1, default=float))
    out["wall_s"] = round(time.perf_counter() - t0, 1)
    write_text(OUT_FIT, json.dumps(out, indent=1, default=float))
    for law, r in out["laws"].items():
        b, c = r["best"], r["confirmed"]
        print(f"{law}: best cost {b['cost']:.1f} of {r['evaluations']} points (<= 6 meets every floor); "
              + "  ".join(f"{s} {c[s]['mean']:.1f} ± {c[s]['std']:.1f}" for s in SPEEDS)
              + "  at " + json.dumps({k: float(f"{v:.4g}") for k, v in b["values"].items()}))
    print(f"wrote {OUT_FIT}")


def main_loo(args: argparse.Namespace) -> None:
    """The search on two levels, the third predicted: the leave-one-out protocol with the
    level-shaping constants free (speed control, the law that can fit all three)."""
    cfg = load_config()
    table = load_table1()
    base = validated_values(cfg)
    t0 = time.perf_counter()
    out: dict[str, Any] = {"law": "speed_control", "search": {n: list(b) for n, b in SEARCH.items()},
                           "runs_per_level": args.runs, "generations": args.generations,
                           "popsize": args.popsize, "held_out": {}}
    with Runner(cfg.make_engine(), scheduler="local", workers=2, progress=True) as runner:
        for held in SPEEDS:
            on = tuple(s for s in SPEEDS if s != held)
            out["held_out"][held] = fit_law(runner, cfg, base, LAWS["speed_control"], table, args.runs,
                                            args.generations, args.popsize, seed=1, speeds=on)
            write_text(OUT_LOO, json.dumps(out, indent=1, default=float))
    out["wall_s"] = round(time.perf_counter() - t0, 1)
    write_text(OUT_LOO, json.dumps(out, indent=1, default=float))
    for held, r in out["held_out"].items():
        c = r["confirmed"]
        print(f"{held} predicted from {'+'.join(r['fitted_on'])}: " + "  ".join(
            f"{sp} {c[sp]['mean']:.1f} ± {c[sp]['std']:.1f} ({100 * c['rel_error'][sp]['mean']:+.1f} %, "
            f"{100 * c['rel_error'][sp]['std']:+.1f} %)" for sp in SPEEDS))
    print(f"wrote {OUT_LOO}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=6, help="Monte-Carlo runs per level and point")
    ap.add_argument("--quick", action="store_true", help="three parameters, no grid")
    ap.add_argument("--fit", action="store_true", help="global search of the shared constants per law")
    ap.add_argument("--loo", action="store_true", help="the search on two levels, the third predicted")
    ap.add_argument("--generations", type=int, default=2, help="with --fit: evolution generations")
    ap.add_argument("--popsize", type=int, default=3, help="with --fit: population per parameter")
    args = ap.parse_args()
    if args.fit:
        return main_fit(args)
    if args.loo:
        return main_loo(args)
    cfg = load_config()
    table = load_table1()
    target = {"slow": table.speeds["slow"].mean / table.speeds["medium"].mean,
              "fast": table.speeds["fast"].mean / table.speeds["medium"].mean}
    engine = cfg.make_engine()
    defaults = {k: float(v) for k, v in engine.parameters().items()}
    base = validated_values(cfg)
    t0 = time.perf_counter()
    with Runner(engine, scheduler="local", workers=2, progress=True) as runner:
        rows = sweep(runner, cfg, base, defaults, args.runs, args.quick)
    def off(r: dict[str, Any]) -> float:
        return (r["ratio_slow"] - target["slow"]) ** 2 + (r["ratio_fast"] - target["fast"]) ** 2

    best = {law: min((r for r in rows if r["law"] == law), key=off) for law in LAWS}
    result = {"target_ratio": target, "runs_per_level": args.runs, "base": base, "rows": rows,
              "closest": best, "wall_s": round(time.perf_counter() - t0, 1)}
    write_text(OUT, json.dumps(result, indent=1, default=float))
    print(f"Table 1 ratios: slow/medium {target['slow']:.3f}, fast/medium {target['fast']:.3f}")
    for r in rows:
        print(f"{r['law']:<14} {json.dumps(r['change']):<46} medium {r['medium']['mean']:6.1f}  "
              f"slow/medium {r['ratio_slow']:.3f}  fast/medium {r['ratio_fast']:.3f}  "
              f"rpm {r['slow']['motor_rpm']:.0f}/{r['medium']['motor_rpm']:.0f}/{r['fast']['motor_rpm']:.0f}")
    ratios = np.array([[r["ratio_slow"], r["ratio_fast"]] for r in rows])
    print(f"slow/medium over all points: {ratios[:, 0].min():.3f} .. {ratios[:, 0].max():.3f}")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
