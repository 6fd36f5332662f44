"""Benchmark: build time of every FMU of the manifest, one by one and all together (2 jobs).

Writes benchmarks/results/build.json. Floor (issue #2): all FMUs built in < 60 s on 2 cores.
"""

from __future__ import annotations

import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

from impactsim.build import DEFAULT_MANIFEST, build_all, build_one, load_manifest

RESULTS = Path(__file__).parent / "results"


def main() -> int:
    entries = load_manifest(DEFAULT_MANIFEST)
    load_before = os.getloadavg()
    per_fmu = {}
    with tempfile.TemporaryDirectory() as tmp:
        for e in entries:
            t0 = time.perf_counter()
            build_one((DEFAULT_MANIFEST.parent / e.library).resolve(), e.model, e.fmu, e.fmi,
                      Path(tmp) / "single")
            per_fmu[e.fmu] = round(time.perf_counter() - t0, 3)
        t0 = time.perf_counter()
        build_all(DEFAULT_MANIFEST, Path(tmp) / "all", force=True, jobs=2)
        total = time.perf_counter() - t0
    result = {
        "benchmark": "build",
        "machine": {"cpus": os.cpu_count(), "python": sys.version.split()[0],
                    "platform": platform.platform()},
        # other work on the machine inflates the times; a load above the core count means the
        # numbers are upper bounds
        "load_average_1min_before_after": [round(load_before[0], 2), round(os.getloadavg()[0], 2)],
        "n_fmus": len(entries),
        "seconds_per_fmu": per_fmu,
        "seconds_all_2_jobs": round(total, 3),
        "floor_seconds_all": 60.0,
        "floor_met": total < 60.0,
    }
    RESULTS.mkdir(exist_ok=True)
    tmp_out = RESULTS / "build.json.tmp"
    tmp_out.write_text(json.dumps(result, indent=2) + "\n")
    tmp_out.replace(RESULTS / "build.json")
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
