"""Runtime cost through fmpy's Python API: one right-hand-side evaluation (setTime +
setContinuousStates + getDerivatives) and one 10 us Co-Simulation doStep.

Writes benchmarks/results/runtime.json. `fmi2`/`fmi3` use the hand-written contact oscillator
test model (the runtime and the Python/ctypes call overhead, not generated code); `repository`
measures the FMI 2 FMUs of the manifest (`make fmus`) at their start values with default inputs.
"""

from __future__ import annotations

import ctypes
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from impactsim.paths import REPO as ROOT

sys.path.insert(0, str(ROOT / "tests" / "fmu" / "fixtures" / "contact_oscillator"))
sys.path.insert(0, str(ROOT / "tests" / "fmu"))

from contact_model import contact_oscillator  # noqa: E402
from fmu_driver import open_fmu  # noqa: E402

from impactsim.build import DEFAULT_MANIFEST, DEFAULT_OUT, load_manifest  # noqa: E402
from impactsim.fmu.packaging import build_fmu  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "runtime.json"


def _best_per_call(fn, n: int, repeats: int = 5) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(n)
        best = min(best, (time.perf_counter() - t0) / n)
    return best


def bench(version: int, fmu: Path) -> dict[str, float]:
    me = open_fmu(fmu, version, cs=False)
    me.enterContinuousTimeMode()
    x = np.array([0.02, 1.5, 0.005, 2.0, 0.0, 0.0])
    dx = np.zeros(6)
    px = x.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
    pdx = dx.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
    get_dx = me.getDerivatives if version == 2 else me.getContinuousStateDerivatives

    def rhs(n: int) -> None:
        for i in range(n):
            me.setTime(1e-6 * i)
            me.setContinuousStates(px, 6)
            get_dx(pdx, 6)

    cs = open_fmu(fmu, version, cs=True)
    start = cs.getFMUstate() if version == 2 else cs.getFMUState()

    def do_step(n: int) -> None:
        # 10 us steps from t = 0 through free flight and impacts (first impact at ~4 ms);
        # every repeat rewinds to t = 0 so all repeats do the same work
        (cs.setFMUstate if version == 2 else cs.setFMUState)(start)
        for i in range(n):
            cs.doStep(i * 1e-5, 1e-5)

    return {
        "rhs_eval_us": 1e6 * _best_per_call(rhs, 20000),
        "cs_do_step_10us_us": 1e6 * _best_per_call(do_step, 1000),  # 0..10 ms
    }


def bench_repository_fmu(path: Path) -> dict[str, float]:
    """RHS evaluation at the start state and 10 us doSteps from t = 0 of one manifest FMU."""
    from fmpy import read_model_description

    nx = read_model_description(str(path)).numberOfContinuousStates
    me = open_fmu(path, 2, cs=False)
    me.enterContinuousTimeMode()
    x, dx = np.zeros(max(nx, 1)), np.zeros(max(nx, 1))
    px = x.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
    pdx = dx.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
    me.getContinuousStates(px, nx)

    def rhs(n: int) -> None:
        for _ in range(n):
            me.setTime(0.0)
            me.setContinuousStates(px, nx)
            me.getDerivatives(pdx, nx)

    cs = open_fmu(path, 2, cs=True)
    start = cs.getFMUstate()

    def do_step(n: int) -> None:
        cs.setFMUstate(start)
        for i in range(n):
            cs.doStep(i * 1e-5, 1e-5)

    out = {"n_states": nx, "rhs_eval_us": 1e6 * _best_per_call(rhs, 5000, repeats=3),
           "cs_do_step_10us_us": 1e6 * _best_per_call(do_step, 200, repeats=3)}  # 0..2 ms
    if path.stem in RECORDED:
        out["recorded_0_5s_s"] = recorded(path, RECORDED[path.stem])
    if path.stem in STIFF:
        # the same run where the bolted joint is stiffest, by the solver's method
        out["recorded_0_5s_stiff_s"] = {
            label: recorded(path, RECORDED[path.stem], {**STIFF[path.stem], "solver.method": method})
            for label, method in (("automatic", 0), ("explicit", 1))}
    return out


# the combined FMUs as the diagnosis and the calibration run them, with these outputs
RECORDED = {"HammerOnBar": ["measured_torque"],
            "HammerOnBoltedJoint": ["socket_tau", "preload", "thread_torque"]}
# the diagnosis' re-fit corner where the examples' candidates sit (effects.py BASE_REFIT): the
# bolt-head inertia at its lower bound, the sticking friction's mode at -1e7 1/s
STIFF = {"HammerOnBoltedJoint": {"boltHead.J": 3e-5, "socket.k": 94900.0, "solver.rtol": 1e-8}}


def recorded(path: Path, outputs: list[str], start: dict[str, float] | None = None) -> float:
    """Best of three wall times of 0.5 s simulated at the 4 us output interval through
    cs_recording (doStep and an output read per step, the diagnosis' and calibration's runs)."""
    from impactsim.cs_recording import extracted, record_cs

    unpacked, md = extracted(str(path))
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        record_cs(unpacked, md, stop_time=0.5, output_interval=4e-6, outputs=outputs,
                  start_values={"motor.n0_rpm": 12000.0, **(start or {})})
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    results: dict[str, object] = {"benchmark": "runtime", "python": platform.python_version(),
                                  "machine": platform.machine(), "cpus": os.cpu_count(),
                                  "load_average_1min_before": round(os.getloadavg()[0], 2)}
    with tempfile.TemporaryDirectory() as tmp:
        for version in (2, 3):
            fmu = build_fmu(contact_oscillator(), version, Path(tmp) / f"co{version}.fmu")
            results[f"fmi{version}"] = bench(version, fmu)
    repo: dict[str, object] = {}
    for entry in load_manifest(DEFAULT_MANIFEST):
        path = DEFAULT_OUT / f"{entry.fmu}.fmu"
        if entry.fmi != 2:
            continue
        if not path.is_file():
            raise SystemExit(f"{path} missing: run `make fmus` first")
        repo[entry.fmu] = bench_repository_fmu(path)
    results["repository"] = repo
    OUT.parent.mkdir(parents=True, exist_ok=True)
    tmp_out = OUT.with_suffix(".json.tmp")
    tmp_out.write_text(json.dumps(results, indent=2) + "\n")
    tmp_out.replace(OUT)
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
