"""Benchmark: wall time of `make simulate SPEED=medium` (hammer + bolted joint until 25 kN) and
of `JOINT=bar` (the 1 s Hopkinson-bar test of Table 1), end to end through `simulate()`:
configuration, co-simulation, certificate, states, pulses, Parquet and plots.

Writes benchmarks/results/simulate.json (atomically). The co-simulation's own floor (1 s bar
test in <= 10 s on 2 cores, issue #4) is reported beside the end-to-end time.
"""

from __future__ import annotations

import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

from impactsim.simulate import simulate

RESULTS = Path(__file__).parent / "results"


def main() -> int:
    load_before = os.getloadavg()
    cases = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, joint in (("medium_bolted_25kN", "bolted"), ("medium_bar_1s", "bar")):
            t0 = time.perf_counter()
            s = simulate("medium", joint, out_dir=Path(tmp), progress=False, quiet=True)
            cases[name] = {
                "wall_time_s": round(time.perf_counter() - t0, 3),
                "cosimulation_wall_time_s": round(s.cosim_wall_time, 3),
                "certificate_wall_time_s": round(s.certificate_wall_time, 3),
                "simulated_time_s": s.simulated_time, "stop_reason": s.stop_reason,
                "time_to_25kN_s": s.time_to_target, "impacts": s.impacts,
                "peak_mean_Nm": round(s.peak_mean, 2), "peak_std_Nm": round(s.peak_std, 2),
                "impact_rate_per_s": round(s.impact_rate, 2),
                # the local certificate has no unmatched peaks but a replay difference
                "certificate": {k: s.certificate[k] for k in (
                    "method", "max_rel_error", "n_peaks", "unmatched", "max_rel_replay_difference")
                    if k in s.certificate},
            }
            print(f"{name}: {cases[name]['wall_time_s']:.1f} s wall "
                  f"(co-simulation {s.cosim_wall_time:.1f} s)", flush=True)
    bar = cases["medium_bar_1s"]
    result = {
        "benchmark": "simulate",
        "machine": {"cpus": os.cpu_count(), "python": sys.version.split()[0],
                    "platform": platform.platform()},
        # other work on the machine inflates the times; a load above the core count means the
        # numbers are upper bounds
        "load_average_1min_before_after": [round(load_before[0], 2), round(os.getloadavg()[0], 2)],
        "cases": cases,
        "floor_bar_1s_cosimulation_le_10s": {"value_s": bar["cosimulation_wall_time_s"],
                                             "met": bar["cosimulation_wall_time_s"] <= 10.0},
    }
    RESULTS.mkdir(exist_ok=True)
    tmp_json = RESULTS / ".simulate.json.tmp"
    tmp_json.write_text(json.dumps(result, indent=2) + "\n")
    os.replace(tmp_json, RESULTS / "simulate.json")
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
