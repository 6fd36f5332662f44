"""`make bench`: run every benchmark script of this folder; each writes results/<name>.json.

bench_diagnosis.py (all eight effects + control, hours on 2 cores) and the benchmarks that
analyse its cases or the diagnosis' statistics (bench_at_truth.py, bench_scatter.py,
bench_tolerance.py) have their own targets, so `make bench` stays a coffee-break job."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).parent
SEPARATE = {"bench_diagnosis.py", "bench_at_truth.py", "bench_scatter.py", "bench_tolerance.py"}


def main() -> int:
    failed = []
    for script in sorted(p for p in HERE.glob("bench_*.py") if p.name not in SEPARATE):
        print(f"== {script.name}", flush=True)
        if subprocess.call([sys.executable, str(script)]) != 0:
            failed.append(script.name)
    if failed:
        print(f"failed: {failed}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
