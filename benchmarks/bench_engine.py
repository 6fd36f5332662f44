"""Benchmark: the co-simulation master against the monolithic reference FMU, side by side in
one process: the 1 s medium-speed Hopkinson-bar test of Table 1 through the configured system
(hammer FMU + bar FMU, `load_system(joint="bar")`, the adaptive loop in C and in Python) and
through `HammerOnBar.fmu` recorded every 4 us by `cs_recording` (how calibration and diagnosis
run it), each at the FMUs' solver tolerance `solver.rtol` 1e-10 and 1e-8; best of three each.
Peak mean and std of the main impacts (t > 0.1 s) beside the wall times. The 1 s run holds 35
impacts, too few to compare statistics of a chaotic sequence (the std's own standard error is
12 %), so a 5 s run of each (~190 impacts) gives them with their standard errors and the
differences in units of their combined standard error.

Writes benchmarks/results/engine.json (atomically)."""

from __future__ import annotations

import json
import os
import sys
import time

import numpy as np

from impactsim.atomic import write_text
from impactsim.config import load_system
from impactsim.cs_recording import extracted, record_cs
from impactsim.master import run
from impactsim.paths import FMUS, REPO
from impactsim.pulses import detect_pulses

OUT = REPO / "benchmarks" / "results" / "engine.json"
REPEAT = 3


STATS_S = 5.0


def peaks(t: np.ndarray, y: np.ndarray) -> dict[str, float]:
    p = detect_pulses(t, y, t_min=0.1)
    n, std = len(p), float(p.peak.std(ddof=1))
    return {"impacts": n, "peak_mean_Nm": round(float(p.peak.mean()), 2),
            "peak_std_Nm": round(std, 2), "se_mean_Nm": round(std / np.sqrt(n), 2),
            "se_std_Nm": round(std / np.sqrt(2 * (n - 1)), 2)}


def statistics(rtol: float) -> dict:
    """Peak statistics of 5 s runs through the master and the monolithic FMU, compared."""
    cs = load_system(joint="bar", overrides={"hammer.solver.rtol": rtol, "joint.solver.rtol": rtol})
    res = run(cs.spec.model_copy(update={"stop_time": STATS_S}))
    m = peaks(res.time, res[cs.signals["torque"]])
    unpacked, md = extracted(FMUS / "HammerOnBar.fmu")
    out = record_cs(unpacked, md, stop_time=STATS_S, output_interval=4e-6,
                    outputs=["measured_torque"], start_values={"motor.n0_rpm": 12000.0,
                                                               "solver.rtol": rtol})
    r = peaks(out["time"], out["measured_torque"])
    diff = {}
    for key, se in (("peak_mean_Nm", "se_mean_Nm"), ("peak_std_Nm", "se_std_Nm")):
        d = m[key] - r[key]
        diff[key] = {"relative": round(d / r[key], 4),
                     "in_standard_errors": round(d / float(np.hypot(m[se], r[se])), 2)}
    return {"duration_s": STATS_S, "master_compiled": m, "monolithic_4us": r,
            "master_minus_monolithic": diff}


def master(rtol: float, compiled: bool) -> dict:
    cs = load_system(joint="bar", overrides={"hammer.solver.rtol": rtol, "joint.solver.rtol": rtol})
    spec = cs.spec.model_copy(update={"settings": cs.spec.settings.model_copy(update={"compiled": compiled})})
    best = None
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        res = run(spec)
        wall = time.perf_counter() - t0
        if best is None or wall < best[0]:
            best = (wall, res)
    wall, res = best
    return {"wall_time_s": round(wall, 3), "macro_steps": res.macro_steps,
            "rejected_steps": res.rejected_steps, **peaks(res.time, res[cs.signals["torque"]])}


def monolithic(rtol: float) -> dict:
    unpacked, md = extracted(FMUS / "HammerOnBar.fmu")
    best = None
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        out = record_cs(unpacked, md, stop_time=1.0, output_interval=4e-6, outputs=["measured_torque"],
                        start_values={"motor.n0_rpm": 12000.0, "solver.rtol": rtol})
        wall = time.perf_counter() - t0
        if best is None or wall < best[0]:
            best = (wall, out)
    wall, out = best
    return {"wall_time_s": round(wall, 3), "output_interval_s": 4e-6,
            **peaks(out["time"], out["measured_torque"])}


def main() -> int:
    load0 = os.getloadavg()
    rows = {}
    for rtol in (1e-10, 1e-8):
        row = {"master_compiled": master(rtol, True), "master_python": master(rtol, False),
               "monolithic_4us": monolithic(rtol)}
        row["ratio_master_compiled_over_monolithic"] = round(
            row["master_compiled"]["wall_time_s"] / row["monolithic_4us"]["wall_time_s"], 2)
        row["speedup_compiled_over_python"] = round(
            row["master_python"]["wall_time_s"] / row["master_compiled"]["wall_time_s"], 2)
        rows[f"solver.rtol {rtol:g}"] = row
        print(f"rtol {rtol:g}: " + ", ".join(f"{k} {v['wall_time_s']:.2f} s ({v['peak_mean_Nm']} ± "
                                             f"{v['peak_std_Nm']} N.m)" for k, v in row.items()
                                             if isinstance(v, dict)), flush=True)
    stats = statistics(1e-10)
    print(f"{STATS_S:g} s at rtol 1e-10: {stats['master_minus_monolithic']}", flush=True)
    result = {"benchmark": "engine", "case": "1 s medium bar, Table 1 test", "cpus": os.cpu_count(),
              "python": sys.version.split()[0], "load_before_after": [load0[0], os.getloadavg()[0]],
              "rows": rows, "statistics": stats}
    write_text(OUT, json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
