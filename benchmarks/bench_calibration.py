"""Benchmark: wall time of the medium calibration (default configuration, Table 1 targets) and
of a 300-impact Monte Carlo at medium on 1 vs 2 Dask workers (LocalCluster, processes).

Writes benchmarks/results/calibration.json (atomically). Reproduce: .venv/bin/python
benchmarks/bench_calibration.py [--skip-calibration]
"""

from __future__ import annotations

import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

from impactsim.calibration import Runner, calibrate, load_config, table1_targets
from impactsim.calibration.scatter import monte_carlo
from impactsim.calibration.steps import base_values

RESULTS = Path(__file__).parent / "results"


def _mc(workers: int, cfg, values) -> dict:  # noqa: ANN001
    # ~11 impacts per 0.45 s run at medium: 28 runs ~ 300 impacts
    with Runner(cfg.make_engine(), scheduler="local", workers=workers, progress=False) as r:
        r._ensure_client()  # start the cluster outside the timing
        t0 = time.perf_counter()
        peaks, _, evals = monte_carlo(r, values, "medium", cfg.runs.duration, 28, uniform=cfg.uniform())
        wall = time.perf_counter() - t0
    return {"workers": workers, "runs": len(evals), "impacts": int(peaks.size), "wall_time_s": round(wall, 2),
            "failed": sum(not e.ok for e in evals)}


def main() -> int:
    cfg = load_config()
    values = base_values(cfg, cfg.make_engine().parameters())
    out = {"machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                       "load_before": os.getloadavg()}}
    out["monte_carlo_300_impacts"] = [_mc(1, cfg, values), _mc(2, cfg, values)]
    m1, m2 = (x["wall_time_s"] for x in out["monte_carlo_300_impacts"])
    out["monte_carlo_speedup_2_vs_1"] = round(m1 / m2, 2)
    if "--skip-calibration" not in sys.argv:
        with tempfile.TemporaryDirectory() as tmp, \
                Runner(cfg.make_engine(), checkpoint=Path(tmp) / "ck.json", scheduler="local",
                       workers=2, progress=False) as r:
            t0 = time.perf_counter()
            res = calibrate(cfg, table1_targets("medium"), "medium", r)
            out["medium_calibration"] = {"wall_time_s": round(time.perf_counter() - t0, 1),
                                         "simulated_runs": res.simulated, "batches": r.batches,
                                         "values": res.values,
                                         "peak_mean": res.features.get("peak_mean"),
                                         "peak_std": res.features.get("peak_std")}
    RESULTS.mkdir(exist_ok=True)
    tmp = RESULTS / "calibration.json.tmp"
    tmp.write_text(json.dumps(out, indent=2))
    os.replace(tmp, RESULTS / "calibration.json")
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
