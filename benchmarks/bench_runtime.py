"""Runtime cost through fmpy's Python API: one right-hand-side evaluation (setTime +
setContinuousStates + getDerivatives) and one 10 us Co-Simulation doStep.

Writes benchmarks/results/runtime.json. Uses the hand-written contact oscillator test model, so
the numbers measure the runtime and the Python/ctypes call overhead, not generated code.
"""

from __future__ import annotations

import ctypes
import json
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests" / "fmu" / "fixtures" / "contact_oscillator"))
sys.path.insert(0, str(ROOT / "tests" / "fmu"))

from contact_model import contact_oscillator  # noqa: E402
from fmu_driver import open_fmu  # noqa: E402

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


def main() -> None:
    results: dict[str, object] = {"python": platform.python_version(),
                                  "machine": platform.machine()}
    with tempfile.TemporaryDirectory() as tmp:
        for version in (2, 3):
            fmu = build_fmu(contact_oscillator(), version, Path(tmp) / f"co{version}.fmu")
            results[f"fmi{version}"] = bench(version, fmu)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(results, indent=2) + "\n")
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
