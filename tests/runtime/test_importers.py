"""The FMUs in importers other than fmpy's simulate_fmu: libcosim, and a process without casadi."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmu_driver import vrs

SIGNALS = ["contact.tau", "phi3", "w3", "phi1"]


def test_fmi2_cs_in_libcosim_matches_fmpy(fmu2: Path) -> None:
    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    step_ns, n_steps = 10_000, 800  # 10 us steps to 8 ms: two impacts
    ex = CosimExecution.from_step_size(step_ns)
    idx = ex.add_local_slave(CosimLocalSlave(fmu_path=str(fmu2), instance_name="osc"))
    assert idx >= 0
    obs = CosimObserver.create_time_series(buffer_size=n_steps + 10)
    ex.add_observer(obs)
    refs = vrs(fmu2)
    for name in SIGNALS:
        obs.start_time_series(idx, refs[name], CosimVariableType.REAL)
    assert ex.simulate_until(n_steps * step_ns)

    ours = fmpy.simulate_fmu(str(fmu2), fmi_type="CoSimulation", stop_time=n_steps * 1e-5,
                             output_interval=1e-5, output=SIGNALS)
    for name in SIGNALS:
        # from step 1: libcosimpy's sample read drops a sample when step 0 is included
        t_ns, _, vals = obs.time_series_real_samples(idx, refs[name], from_step=1,
                                                     sample_count=n_steps)
        t = np.array(t_ns) * 1e-9
        assert len(t) == n_steps
        expected = np.interp(t, ours["time"], ours[name])
        scale = np.max(np.abs(ours[name]))
        assert scale > 0
        assert np.max(np.abs(np.array(vals) - expected)) <= 1e-9 * scale, name


_NO_CASADI = """
import sys
sys.modules["casadi"] = None  # any import of casadi now raises ImportError
import fmpy
for fmi_type in ("ModelExchange", "CoSimulation"):
    r = fmpy.simulate_fmu(sys.argv[1], fmi_type=fmi_type, stop_time=0.006, output=["J3.phi"])
    assert r["J3.phi"][-1] > 0.0, r["J3.phi"][-1]
try:
    import casadi  # noqa: F401
except ImportError:
    print("ok")
"""


def test_runs_without_casadi(fmu_any: tuple[int, Path]) -> None:
    proc = subprocess.run([sys.executable, "-c", _NO_CASADI, str(fmu_any[1])],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().endswith("ok")
