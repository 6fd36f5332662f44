"""Co-simulation master benchmark on the stiff hammer/socket contact model
(tests/master/models/MasterTests: Hammer + Socket, impacts of ~0.2 ms, ~190 N.m, 40/s).

- accuracy: peak contact torques of each run against the strong-coupling reference (all FMUs as
  one ODE, DOP853 rtol 1e-10, sampled every 2 us), as the coupling-error certificate reports it;
- fixed (Jacobi, ZOH and linear extrapolation) vs adaptive communication steps: macro steps and
  wall time at equal accuracy;
- wall time of our Jacobi vs libcosim at the same fixed step (same FMI 2 CS FMUs, same exchange).

Writes benchmarks/results/master.json.  Run: .venv/bin/python benchmarks/bench_master.py
"""

from __future__ import annotations

import json
import platform
import tempfile
from pathlib import Path

import numpy as np

from impactsim.build import build_one
from impactsim.master import Connection, Settings, SystemSpec, run
from impactsim.master.certificate import compare_peaks
from impactsim.master.libcosim_runner import run_libcosim

ROOT = Path(__file__).resolve().parents[1]
LIB = ROOT / "tests" / "master" / "models" / "MasterTests"
OUT = ROOT / "benchmarks" / "results" / "master.json"
SIG = "h.socket_tau"
STOP = 0.1  # the forced impact oscillator is chaotic: round-off grows ~10x per 15 ms
THRESHOLD = 100.0
CONNECTIONS = [Connection.of("h.socket_tau", "s.drive_tau"),
               Connection.of("s.drive_phi", "h.socket_phi"),
               Connection.of("s.drive_w", "h.socket_w")]


def spec(fmus: dict[str, Path], algorithm: str, **settings: object) -> SystemSpec:
    return SystemSpec(fmus=fmus, connections=CONNECTIONS, algorithm=algorithm, stop_time=STOP,
                      settings=Settings(**settings), outputs=[SIG, "s.measured_torque"])


def peak_error(res, ref) -> tuple[float, int, int]:  # noqa: ANN001
    peaks, unmatched = compare_peaks(res, ref, SIG, THRESHOLD, 2e-3)
    rel = max(abs(p.error) / p.reference for p in peaks) if peaks else float("nan")
    return rel, len(peaks), unmatched


def best_of(n: int, f):  # noqa: ANN001, ANN201 - wall times are noisy on a shared machine
    results = [f() for _ in range(n)]
    return min(results, key=lambda r: r.wall_time)


def main() -> None:
    tmp = Path(tempfile.mkdtemp(prefix="bench-master-"))
    fmus = {"h": build_one(LIB, "MasterTests.Hammer", "Hammer", 2, tmp),
            "s": build_one(LIB, "MasterTests.Socket", "Socket", 2, tmp)}
    ref = run(spec(fmus, "strong", output_interval=2e-6, solver_rtol=1e-10))
    ref_peaks = compare_peaks(ref, ref, SIG, THRESHOLD, 2e-3)[0]
    rows = []

    def record(label: str, algorithm: str, res, **settings: object) -> None:  # noqa: ANN001
        rel, n, unmatched = peak_error(res, ref)
        rows.append({"label": label, "algorithm": algorithm, "settings": settings,
                     "macro_steps": res.macro_steps, "rejected_steps": res.rejected_steps,
                     "wall_time_s": round(res.wall_time, 4), "max_rel_peak_error": rel,
                     "peaks": n, "unmatched_peaks": unmatched})
        print(f"{label:38s} steps {res.macro_steps:7d} (+{res.rejected_steps:4d} rejected)  "
              f"wall {res.wall_time:7.3f} s  peak error {100 * rel:6.2f} %  "
              f"({n} peaks, {unmatched} unmatched)")

    for order in (0, 1):
        for h in (2e-5, 1e-5, 5e-6, 2.5e-6):
            st = {"step": h, "extrapolation": order}
            record(f"jacobi h={h:g} extrapolation={order}", "jacobi",
                   run(spec(fmus, "jacobi", **st)), **st)
    for order in (0, 1):
        for rtol in (1e-3, 3e-4, 1e-4):
            st = {"step": 1e-5, "rtol": rtol, "h_max": 5e-5, "extrapolation": order}
            record(f"adaptive rtol={rtol:g} extrapolation={order}", "adaptive",
                   run(spec(fmus, "adaptive", **st)), **st)

    # equal accuracy: for each adaptive run, the cheapest fixed-step run at least as accurate
    equal = []
    for a in (r for r in rows if r["algorithm"] == "adaptive"):
        ok = [f for f in rows if f["algorithm"] == "jacobi"
              and f["settings"]["extrapolation"] == a["settings"]["extrapolation"]
              and f["max_rel_peak_error"] <= a["max_rel_peak_error"]]
        if ok:
            f = min(ok, key=lambda r: r["wall_time_s"])
            equal.append({"adaptive": a["label"], "fixed": f["label"],
                          "adaptive_error": a["max_rel_peak_error"],
                          "fixed_error": f["max_rel_peak_error"],
                          "macro_steps_ratio_fixed_over_adaptive":
                              f["macro_steps"] / a["macro_steps"],
                          "wall_time_ratio_fixed_over_adaptive":
                              f["wall_time_s"] / a["wall_time_s"]})

    # ours vs libcosim at the same fixed step and the same exchange semantics
    lc = []
    for h in (1e-5, 2e-6):
        s = spec(fmus, "jacobi", step=h, exchange="after_step")
        ours = best_of(3, lambda s=s: run(s))
        theirs = best_of(3, lambda s=s: run_libcosim(s))
        diff = float(np.max(np.abs(ours[SIG] - theirs[SIG])))
        lc.append({"step": h, "macro_steps": ours.macro_steps,
                   "ours_wall_time_s": round(ours.wall_time, 4),
                   "libcosim_wall_time_s": round(theirs.wall_time, 4),
                   "libcosim_simulate_only_s": round(theirs.info["simulate_wall_time"], 4),
                   "ours_us_per_macro_step": 1e6 * ours.wall_time / ours.macro_steps,
                   "libcosim_us_per_macro_step": 1e6 * theirs.wall_time / ours.macro_steps,
                   "max_abs_difference_torque_Nm": diff})
        print(f"h={h:g}: ours {ours.wall_time:.3f} s, libcosim {theirs.wall_time:.3f} s "
              f"(simulate {theirs.info['simulate_wall_time']:.3f} s), max |diff| {diff:.2e} N.m")

    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps({
        "model": "MasterTests.Hammer + MasterTests.Socket (FMI 2 CS), stop time "
                 f"{STOP} s", "machine": platform.platform(),
        "reference": {"algorithm": "strong coupling, DOP853 rtol 1e-10, output every 2 us",
                      "wall_time_s": round(ref.wall_time, 3), "events": ref.info.get("events"),
                      "peaks_N_m": [round(p.reference, 3) for p in ref_peaks]},
        "runs": rows, "equal_accuracy": equal, "libcosim": lc}, indent=2))
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
