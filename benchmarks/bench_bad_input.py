"""Benchmark: how fast bad input stops a command, on the full-size example case ex_stribeck
(five bundles, 6.5 MB of signals): each class of corruption applied to a fresh copy, then
`impactsim diagnose` (or `impactsim simulate`) run as a new user runs it, in a new process. Each
row records the exit code, the wall time (process start to exit, imports included), and every
file the run left under its output folder (only the error record may be there).

Writes benchmarks/results/bad_input.json (atomically)."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from impactsim.atomic import write_text
from impactsim.paths import REPO, shared_dir

RESULTS = Path(__file__).parent / "results"
CASE = "ex_stribeck"
CLI = [sys.executable, "-m", "impactsim.cli"]
SHARED_DIR = shared_dir() or REPO.parent / "shared"


def _sub(path: Path, pattern: str, repl: str, count: int = 1) -> None:
    text, n = re.subn(pattern, repl, path.read_text(), count=count, flags=re.M)
    assert n, f"{pattern!r} not in {path}"
    path.write_text(text)


def _line(path: Path, index: int, change: Callable[[list[str]], None]) -> None:
    lines = path.read_text().split("\n")
    cells = lines[index].split(",")
    change(cells)
    lines[index] = ",".join(cells)
    path.write_text("\n".join(lines))


def _cell(value: str, column: int) -> Callable[[list[str]], None]:
    return lambda cells: cells.__setitem__(column, value)


BUNDLE_CLASSES: dict[str, Callable[[Path], None]] = {
    "non-number cell": lambda c: _line(c / "hb_fast/signals.csv", 1234, _cell("1,2x", 1)),
    "NaN cell": lambda c: _line(c / "bj_medium/signals.csv", 500, _cell("nan", 2)),
    "inf cell": lambda c: _line(c / "hb_medium/signals.csv", 77, _cell("inf", 1)),
    "time step backwards": lambda c: _line(c / "hb_slow/signals.csv", 2000, _cell("0.001", 0)),
    "declared column missing": lambda c: _sub(c / "bj_fast/signals.csv", r",thread_torque_Nm$", ""),
    "missing meta.yaml": lambda c: (c / "hb_fast/meta.yaml").unlink(),
    "wrong format": lambda c: _sub(c / "hb_slow/meta.yaml", "impact-measurement/1", "impact-measurement/3"),
    "sample rate off by 5 %": lambda c: _sub(c / "bj_fast/meta.yaml", "150000", "157500"),
    "only calibrate bundle bad": lambda c: _line(c / "hb_medium/signals.csv", 9, _cell("", 1)),
    "missing case.yaml": lambda c: (c / "case.yaml").unlink(),
    "broken case.yaml": lambda c: _sub(c / "case.yaml", r"^holdout:", "holdout: [\n  "),
    "listed bundle missing": lambda c: shutil.rmtree(c / "bj_fast"),
}
SIMULATE_CLASSES: dict[str, list[str]] = {
    "joint FMU path missing": ["--joint", "fmus/NoSuchJoint.fmu"],
    "NaN parameter": ["--set", "hammer.jaws.k=nan"],
    "infinite duration": ["--joint", "bar", "--set", "duration=inf"],
    "parameter below its minimum": ["--set", "hammer.motor.n0_rpm=-1"],
}


def _timed(args: list[str], out: Path) -> dict:
    t0 = time.perf_counter()
    p = subprocess.run(args, capture_output=True, text=True, cwd=REPO, timeout=600)
    seconds = time.perf_counter() - t0
    left = sorted(str(f.relative_to(out)) for f in out.rglob("*") if f.is_file()) if out.exists() else []
    first = next((line for line in p.stderr.splitlines() if line.startswith(("error", "  -"))), "")
    return {"exit_code": p.returncode, "wall_time_s": round(seconds, 2), "files_written": left,
            "message": first[:300]}


def main() -> int:
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, breaker in BUNDLE_CLASSES.items():
            work = Path(tmp) / re.sub(r"\W+", "_", name)
            case = work / CASE
            shutil.copytree(SHARED_DIR / "data" / "examples" / CASE, case)
            breaker(case)
            out = work / "results"
            rows[f"diagnose: {name}"] = _timed([*CLI, "diagnose", str(case), "--out", str(out / CASE),
                                                "--no-progress"], out)
        for name, args in SIMULATE_CLASSES.items():
            out = Path(tmp) / re.sub(r"\W+", "_", name)
            rows[f"simulate: {name}"] = _timed([*CLI, "simulate", *args, "--out", str(out),
                                                "--no-progress", "--no-build"], out)
    for name, r in rows.items():
        print(f"{name:<40} exit {r['exit_code']}  {r['wall_time_s']:5.2f} s  left {r['files_written']}")
    ok = all(r["exit_code"] != 0 and r["wall_time_s"] <= 10 and
             r["files_written"] in ([], [f"failed/{CASE}.json"]) for r in rows.values())
    result = {"benchmark": "bad_input", "case": CASE, "cpus": os.cpu_count(),
              "load_before": os.getloadavg(), "all_within_10_s_and_clean": ok, "rows": rows}
    write_text(RESULTS / "bad_input.json", json.dumps(result, indent=2) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
