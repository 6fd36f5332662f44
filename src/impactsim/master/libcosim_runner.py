"""The same system co-simulated by libcosim (Open Simulation Platform, via libcosimpy): an
independent fixed-step master to check ours against and to compare wall times with.

libcosim's fixed-step algorithm steps all slaves from the same point and transfers outputs read
right after the step; our Jacobi with `exchange='after_step'` does the same. Only FMI 1/2
Co-Simulation FMUs, start time 0, times on a nanosecond grid."""

from __future__ import annotations

import time as _time

import numpy as np
from fmpy import read_model_description

from .errors import CoSimulationError
from .result import Result
from .spec import SystemSpec, split_ref


def run_libcosim(system: SystemSpec) -> Result:
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    if system.start_time != 0.0:
        raise CoSimulationError(None, None, "libcosim runner: start_time must be 0")
    log_output_level(CosimLogLevel.WARNING)  # its debug log prints every FMI call
    wall0 = _time.perf_counter()
    step_ns = int(round(system.settings.step * 1e9))
    stop_ns = int(round(system.stop_time * 1e9))
    n_steps = int(np.ceil(stop_ns / step_ns - 1e-9))
    ex = CosimExecution.from_step_size(step_ns)
    idx: dict[str, int] = {}
    vrs: dict[str, dict[str, int]] = {}
    outputs: dict[str, list[str]] = {}
    for name, path in system.fmus.items():
        md = read_model_description(str(path))
        if not md.fmiVersion.startswith("2") or md.coSimulation is None:
            raise CoSimulationError(name, None, "libcosim runner: needs FMI 2 Co-Simulation")
        vrs[name] = {v.name: v.valueReference for v in md.modelVariables}
        outputs[name] = [v.name for v in md.modelVariables if v.causality == "output"]
        idx[name] = ex.add_local_slave(CosimLocalSlave(fmu_path=str(path), instance_name=name))
        if idx[name] < 0:
            raise CoSimulationError(name, None, f"libcosim could not load {path}")
    for name, params in system.parameters.items():
        for p, v in params.items():
            ex.real_initial_value(idx[name], vrs[name][p], float(v))
    for c in system.connections:
        ok = ex.connect_real_variables(idx[c.src_fmu], vrs[c.src_fmu][c.src_var],
                                       idx[c.dst_fmu], vrs[c.dst_fmu][c.dst_var])
        if ok != 0:  # a status code here, not a bool as for initial values
            raise CoSimulationError(None, None, f"libcosim: cannot connect {c.src} -> {c.dst}")
    refs = system.outputs or [f"{n}.{o}" for n, outs in outputs.items() for o in outs]
    obs = CosimObserver.create_time_series(buffer_size=n_steps + 10)
    ex.add_observer(obs)
    for ref in refs:
        inst, var = split_ref(ref)
        obs.start_time_series(idx[inst], vrs[inst][var], CosimVariableType.REAL)
    t_sim = _time.perf_counter()
    if not ex.simulate_until(stop_ns):
        raise CoSimulationError(None, None, "libcosim: simulation failed")
    t_sim = _time.perf_counter() - t_sim
    signals: dict[str, np.ndarray] = {}
    time = np.zeros(0)
    for ref in refs:
        inst, var = split_ref(ref)
        # libcosimpy trims its sample arrays by the number of zero step numbers, so a read
        # that includes step 0 loses the last sample: read the final one separately
        t_ns, _, vals = obs.time_series_real_samples(idx[inst], vrs[inst][var], from_step=0,
                                                     sample_count=n_steps + 1)
        t_last, _, v_last = obs.time_series_real_samples(idx[inst], vrs[inst][var],
                                                         from_step=n_steps, sample_count=1)
        time = np.array([*t_ns, *t_last][:n_steps + 1], dtype=float) * 1e-9
        signals[ref] = np.array([*vals, *v_last][:n_steps + 1])
    return Result(time=time, signals=signals, algorithm="libcosim", macro_steps=n_steps,
                  wall_time=_time.perf_counter() - wall0, info={"simulate_wall_time": t_sim})
