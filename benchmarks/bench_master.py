"""Co-simulation master benchmark on the product's FMUs (fmus/ from `make fmus`):
HammerMechanism + HopkinsonBar (medium speed, Table 1 bar test) and HammerMechanism +
BoltedJoint (tightening to 25 kN).

- wall time of a 1 s simulated bar test at default settings (floor: <= 10 s on 2 cores);
- wall time of a tightening to 25 kN preload (stop_when joint.preload >= 25000);
- fixed step (Jacobi, linear extrapolation) vs adaptive communication step at equal accuracy:
  accuracy = largest relative error of the individual peak torques against the strong-coupling
  reference (all FMUs as one ODE, DOP853 rtol 1e-10, sampled every 5 us); the equal-accuracy
  fixed step is interpolated on the measured error-vs-step line (log-log) and bracketed by the
  measured runs (floor: adaptive >= 5x fewer macro steps);
- ours vs libcosim (libcosimpy) at the same fixed step, same FMI 2 CS FMUs, same exchange
  (outputs passed on as read after the step, inputs held): wall-time ratio and the accuracy of
  both vs the reference (floor: ours <= 1.5x libcosim).

Writes benchmarks/results/master.json (atomically). Run: .venv/bin/python benchmarks/bench_master.py
Wall times depend on the machine's load, which is recorded (os.getloadavg) with the results.
"""

from __future__ import annotations

import json
import os
import platform
import sys
import time

import numpy as np

from impactsim.master import Connection, Settings, StopCondition, SystemSpec, run
from impactsim.master.certificate import compare_peaks
from impactsim.paths import FMUS, REPO
from impactsim.pulses import detect_pulses

OUT = REPO / "benchmarks" / "results" / "master.json"
TORQUE = "joint.measured_torque"
STOP = 0.2  # 8 impacts: 2 run-up, 6 full
CONNECTIONS = [Connection.of("hammer.socket_tau", "joint.drive_tau"),
               Connection.of("joint.drive_phi", "hammer.socket_phi"),
               Connection.of("joint.drive_w", "hammer.socket_w")]
MEDIUM = {"motor.n0_rpm": 12000.0}


def system(joint: str, algorithm: str | None = None, stop_time: float = STOP,
           **settings: object) -> SystemSpec:
    kw = {} if algorithm is None else {"algorithm": algorithm}  # None: the default algorithm
    return SystemSpec(fmus={"hammer": FMUS / "HammerMechanism.fmu", "joint": FMUS / joint},
                      parameters={"hammer": MEDIUM}, connections=CONNECTIONS,
                      stop_time=stop_time, settings=Settings(**settings), outputs=[TORQUE],
                      **kw)


def accuracy(res, ref) -> dict[str, float]:  # noqa: ANN001
    peaks, unmatched = compare_peaks(res, ref, TORQUE, 20.0, 2e-3)
    p = detect_pulses(res.time, res[TORQUE])
    pr = detect_pulses(ref.time, ref[TORQUE])
    rel = [abs(x.error) / x.reference for x in peaks]
    return {"max_rel_peak_error": max(rel) if rel else float("nan"),
            "mean_peak_rel_error": float(p.peak.mean() / pr.peak.mean() - 1.0),
            "peaks": len(peaks), "unmatched_peaks": unmatched}


def best_of(n: int, f):  # noqa: ANN001, ANN201 - wall times are noisy on a shared machine
    return min((f() for _ in range(n)), key=lambda r: r.wall_time)


def log(msg: str) -> None:
    print(msg, flush=True)


def main() -> int:
    if not (FMUS / "HammerMechanism.fmu").is_file():
        print("needs `make fmus`", file=sys.stderr)
        return 1
    t_start = time.perf_counter()
    load0 = os.getloadavg()
    ref = run(system("HopkinsonBar.fmu", "strong", output_interval=5e-6, solver_rtol=1e-10))
    pr = detect_pulses(ref.time, ref[TORQUE])
    log(f"reference: {len(pr)} impacts, mean peak {pr.peak.mean():.3f} N.m, "
        f"wall {ref.wall_time:.1f} s")

    # ---- fixed vs adaptive at equal accuracy ----------------------------------------------
    rows = []

    def record(label: str, res, **settings: object) -> dict:  # noqa: ANN001
        row = {"label": label, "algorithm": res.algorithm, "settings": settings,
               "macro_steps": res.macro_steps, "rejected_steps": res.rejected_steps,
               "wall_time_s": round(res.wall_time, 3), **accuracy(res, ref)}
        rows.append(row)
        log(f"{label:34s} steps {res.macro_steps:7d} (+{res.rejected_steps:5d} rejected) wall "
            f"{res.wall_time:6.2f} s  max peak error {100 * row['max_rel_peak_error']:.3f} %  "
            f"mean peak {100 * row['mean_peak_rel_error']:+.3f} %")
        return row

    fixed = [record(f"jacobi h={h:g} extrapolation=1",
                    run(system("HopkinsonBar.fmu", "jacobi", step=h, extrapolation=1)),
                    step=h, extrapolation=1) for h in (5e-6, 2.5e-6, 1.25e-6)]
    adaptive = [record(f"adaptive rtol={rt:g} (prediction)",
                       run(system("HopkinsonBar.fmu", "adaptive", rtol=rt)), rtol=rt)
                for rt in (3e-4, 1e-4, 3e-5)]
    hs = np.log([r["settings"]["step"] for r in fixed])
    es = np.log([r["max_rel_peak_error"] for r in fixed])
    slope, icpt = np.polyfit(hs, es, 1)
    equal = []
    for a in adaptive:
        h_eq = float(np.exp((np.log(a["max_rel_peak_error"]) - icpt) / slope))
        steps_eq = STOP / h_eq
        as_good = [f for f in fixed if f["max_rel_peak_error"] <= a["max_rel_peak_error"]]
        equal.append({
            "adaptive": a["label"], "adaptive_error": a["max_rel_peak_error"],
            "adaptive_macro_steps": a["macro_steps"],
            "adaptive_trial_steps": a["macro_steps"] + a["rejected_steps"],
            "fixed_step_for_equal_error": h_eq, "fixed_macro_steps_for_equal_error": steps_eq,
            "macro_steps_ratio_fixed_over_adaptive": steps_eq / a["macro_steps"],
            "cheapest_measured_fixed_as_accurate": as_good[0]["label"] if as_good else None,
            "measured_macro_steps_ratio": (as_good[0]["macro_steps"] / a["macro_steps"]
                                           if as_good else None),
            "measured_wall_time_ratio": (as_good[0]["wall_time_s"] / a["wall_time_s"]
                                         if as_good else None)})
    log(f"fixed-step error ~ h^{slope:.2f}; equal accuracy ratios: "
        + ", ".join(f"{e['macro_steps_ratio_fixed_over_adaptive']:.1f}x" for e in equal))
    default_eq = next(e for e in equal if "rtol=0.0001" in e["adaptive"])

    # ---- 1 s bar test and tightening at default settings ----------------------------------
    bar = run(system("HopkinsonBar.fmu", stop_time=1.0))
    nb = len(detect_pulses(bar.time, bar[TORQUE]))
    log(f"1 s bar test (defaults, {bar.algorithm}): wall {bar.wall_time:.2f} s, {nb} impacts, "
        f"{bar.macro_steps} macro steps")
    tight = system("BoltedJoint.fmu", stop_time=8.0).model_copy(update={
        "stop_when": StopCondition(signal="joint.preload", op=">=", value=25000.0),
        "outputs": [TORQUE, "joint.preload"]})
    tr = run(tight)
    nt = len(detect_pulses(tr.time, tr[TORQUE]))
    log(f"tightening to 25 kN: {tr.info['stop_reason']} at {tr.info['stopped_at']:.3f} s "
        f"simulated, wall {tr.wall_time:.2f} s, {nt} impacts")

    # ---- libcosim side by side -------------------------------------------------------------
    lc = []
    try:
        from impactsim.master.libcosim_runner import run_libcosim
    except ImportError as e:  # pragma: no cover - libcosimpy is a pinned dependency
        log(f"libcosim unavailable: {e}")
        run_libcosim = None
    if run_libcosim is not None:
        for h in (5e-6, 2.5e-6):
            s = system("HopkinsonBar.fmu", "jacobi", step=h, extrapolation=0,
                       exchange="after_step")
            ours = best_of(3, lambda s=s: run(s))
            theirs = best_of(3, lambda s=s: run_libcosim(s))
            a_o, a_l = accuracy(ours, ref), accuracy(theirs, ref)
            lc.append({"step": h, "macro_steps": ours.macro_steps,
                       "ours_wall_time_s": round(ours.wall_time, 3),
                       "libcosim_wall_time_s": round(theirs.wall_time, 3),
                       "libcosim_simulate_only_s": round(theirs.info["simulate_wall_time"], 3),
                       "wall_time_ratio_ours_over_libcosim": ours.wall_time / theirs.wall_time,
                       "ours_us_per_macro_step": 1e6 * ours.wall_time / ours.macro_steps,
                       "libcosim_us_per_macro_step": 1e6 * theirs.wall_time / ours.macro_steps,
                       "ours_accuracy": a_o, "libcosim_accuracy": a_l,
                       "max_abs_difference_torque_Nm":
                           float(np.max(np.abs(ours[TORQUE] - theirs[TORQUE])))})
            log(f"h={h:g}: ours {ours.wall_time:.3f} s, libcosim {theirs.wall_time:.3f} s "
                f"(ratio {ours.wall_time / theirs.wall_time:.2f}); max peak error ours "
                f"{100 * a_o['max_rel_peak_error']:.2f} %, libcosim "
                f"{100 * a_l['max_rel_peak_error']:.2f} %")

    worst_ratio = max((r["wall_time_ratio_ours_over_libcosim"] for r in lc), default=None)
    floors = {
        "bar_1s_wall_time_le_10s": {"value": bar.wall_time, "limit": 10.0,
                                    "pass": bar.wall_time <= 10.0},
        "adaptive_ge_5x_fewer_macro_steps_at_equal_accuracy": {
            "value": default_eq["macro_steps_ratio_fixed_over_adaptive"], "limit": 5.0,
            "pass": default_eq["macro_steps_ratio_fixed_over_adaptive"] >= 5.0},
        "wall_time_le_1.5x_libcosim": {"value": worst_ratio, "limit": 1.5,
                                       "pass": worst_ratio is not None and worst_ratio <= 1.5},
    }
    out = {
        "model": "HammerMechanism.fmu + HopkinsonBar.fmu / BoltedJoint.fmu (FMI 2 CS), "
                 "motor.n0_rpm 12000 (medium)",
        "machine": platform.platform(), "cpus": os.cpu_count(),
        "load_average_start_end": [load0, os.getloadavg()],
        "defaults": Settings().model_dump(mode="json"),
        "default_algorithm": SystemSpec.model_fields["algorithm"].default,
        "reference": {"algorithm": "strong coupling, DOP853 rtol 1e-10, output every 5 us",
                      "stop_time_s": STOP, "wall_time_s": round(ref.wall_time, 2),
                      "impacts": len(pr), "mean_peak_N_m": float(pr.peak.mean()),
                      "peaks_N_m": [round(float(x), 3) for x in pr.peak]},
        "bar_1s": {"algorithm": bar.algorithm, "wall_time_s": round(bar.wall_time, 3),
                   "macro_steps": bar.macro_steps, "rejected_steps": bar.rejected_steps,
                   "impacts": nb},
        "tightening_25kN": {"algorithm": tr.algorithm, "stop_reason": tr.info["stop_reason"],
                            "time_to_25kN_s": tr.info["stopped_at"],
                            "wall_time_s": round(tr.wall_time, 3), "impacts": nt,
                            "macro_steps": tr.macro_steps},
        "fixed_vs_adaptive": {"runs": rows, "fixed_error_exponent": slope,
                              "equal_accuracy": equal},
        "libcosim": lc, "floors": floors,
        "benchmark_wall_time_s": round(time.perf_counter() - t_start, 1)}
    OUT.parent.mkdir(parents=True, exist_ok=True)
    tmp = OUT.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(out, indent=2))
    os.replace(tmp, OUT)
    for k, v in floors.items():
        log(f"floor {k}: {v['value']} (limit {v['limit']}) {'PASS' if v['pass'] else 'FAIL'}")
    log(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
