"""Co-simulation master: couples FMUs by Jacobi, Gauss-Seidel or an adaptive communication step
with rollback, or integrates them as one ODE (strong coupling, the reference).

    from impactsim.master import SystemSpec, Connection, StopCondition, run
    result = run(SystemSpec(fmus={...}, connections=[Connection.of("a.y", "b.u")],
                            algorithm="adaptive", stop_time=5.0,
                            stop_when=StopCondition(signal="joint.preload", op=">=",
                                                    value=25000.0)))
    result.info["stop_reason"]  # "stop_time" or "condition"; result.info["stopped_at"] [s]

Defaults (Settings) are sized for the impact wrench at medium speed (~0.3 ms pulses through a
stiff socket contact): algorithm 'adaptive' with the input-prediction error estimate, rtol 1e-4,
linear input extrapolation, h_max 0.5 ms; fixed-step algorithms use 5 us. Each mode at its
defaults is within 0.5 % of the strong-coupling mean peak torque (tests/master/test_hammer_bar).
Systems of Co-Simulation FMUs run on `flat_coupler` (raw ctypes, flat arrays), bit for bit the
same as the generic `Coupler` path that Model Exchange slaves and power-bond monitoring use.
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from . import cosim_loop, flat_coupler
from .adaptive import PulseTrigger, run_adaptive
from .certificate import Certificate, LocalCheck, certify, certify_local
from .connections import build_wiring
from .coupling import Coupler
from .errors import CoSimulationError
from .fixed_step import Progress, run_fixed
from .fmu_base import FmuBase
from .fmu_slave import load_slave
from .gauss_seidel import gauss_seidel_step
from .jacobi import jacobi_step
from .me_model import MeModel
from .result import Recorder, Result
from .spec import Connection, PowerBond, Settings, StopCondition, SystemSpec
from .strong_coupling import StrongSystem, run_strong

__all__ = ["Certificate", "CoSimulationError", "Connection", "LocalCheck", "PowerBond", "Result",
           "Settings", "StopCondition", "SystemSpec", "certify", "run"]

OnRecorded = Callable[[np.ndarray, dict[str, np.ndarray]], None]
_STEPPERS = {"jacobi": jacobi_step, "gauss_seidel": gauss_seidel_step}


def _recorder(system: SystemSpec, fmus: dict[str, FmuBase]) -> Recorder:
    refs = system.outputs or [f"{n}.{o}" for n, f in fmus.items() for o in f.outputs]
    return Recorder(refs, {n: f.outputs for n, f in fmus.items()},
                    read=lambda inst, vrs: fmus[inst].get_real(vrs),
                    vr_of=lambda inst, var: fmus[inst].vr(var), stop=system.stop_when)


def _flat_loop(fc: flat_coupler.FlatCoupler, st: Settings) -> Any:
    """The adaptive loop over `fc`: in C where it covers the system, else in Python."""
    compiled = cosim_loop.covers(fc, st)

    def loop(rec: Recorder, t1: float, settings: Settings, bar: Progress, **kw: Any
             ) -> dict[str, Any]:
        if compiled:
            return cosim_loop.run_adaptive_compiled(fc, rec, t1, settings, bar, **kw)
        return run_adaptive(fc, rec, t1, settings, flat_coupler.flat_step, bar, **kw)
    return loop


def _adaptive_flat(system: SystemSpec, fmus: dict[str, Any], fc: flat_coupler.FlatCoupler,
                   rec: Recorder, bar: Progress, local: LocalCheck | None, wall0: float,
                   on_recorded: OnRecorded | None) -> dict[str, Any]:
    """The adaptive run over a FlatCoupler, with the local certificate when asked for."""
    st, t1 = system.settings, system.stop_time
    loop = _flat_loop(fc, st)
    if local is None:
        return loop(rec, t1, st, bar)
    if local.signal not in rec.refs:
        raise CoSimulationError(None, None, f"local certificate: {local.signal!r} is not "
                                f"recorded (outputs: {rec.refs})")
    kept: list[tuple[float, Any, Any]] = []

    def keep(t: float, u_scale: Any) -> None:
        if local.max_impacts is None or len(kept) < local.max_impacts:
            kept.append((t, fc.keep(), u_scale.copy()))

    # a window ends where its pulse does: the signal back below the threshold
    window = system.model_copy(update={"outputs": [local.signal], "stop_when": StopCondition(
        signal=local.signal, op="<", value=local.threshold)})

    def run_window(snap: Any, t_end: float, settings: Settings, u_scale: Any) -> Any:
        fc.restore(snap)
        wrec = _recorder(window, fmus)
        loop(wrec, t_end, settings, Progress(False, snap.t, t_end, ""), u_scale0=u_scale)
        t, sig = wrec.arrays()
        return t, sig[local.signal]

    try:
        info = loop(rec, t1, st, bar, trigger=PulseTrigger(rec.refs.index(local.signal),
                                                            local.threshold), on_pulse=keep)
        t, sig = rec.arrays()
        if on_recorded is not None:  # the caller starts on the run while its impacts re-run
            on_recorded(t, sig)
        info["local_certificate"] = certify_local(local, kept, st, run_window, t,
                                                  sig[local.signal], _time.perf_counter() - wall0)
    finally:
        for _, snap, _ in kept:
            fc.release(snap)
    return info


def run(system: SystemSpec, *, progress: bool = False, local: LocalCheck | None = None,
        on_recorded: OnRecorded | None = None) -> Result:
    """Simulate `system` from start_time to stop_time. Raises CoSimulationError if an FMU fails
    (FMI error status, NaN/Inf), naming the FMU, the time and, where known, the variable.
    `local`: the local certificate of the impacts (adaptive runs; certificate.py), in
    `info["local_certificate"]`. `on_recorded(time, signals)`: called once with the recorded
    run as soon as the coupled run ends, before the local certificate re-runs its impacts (the
    caller can start on the results meanwhile)."""
    st = system.settings
    wall0 = _time.perf_counter()
    t0, t1 = system.start_time, system.stop_time
    fmus: dict[str, Any] = {}
    bar = Progress(progress, t0, t1, f"co-simulation ({system.algorithm})")
    try:
        for name, path in system.fmus.items():
            params = system.parameters.get(name, {})
            if system.algorithm == "strong":
                fmus[name] = MeModel(name, Path(path), params, t0, t1)
            else:
                fmus[name] = load_slave(name, Path(path), system.kind(name), params, t0, t1,
                                        rtol=st.solver_rtol, atol=st.solver_atol)
        order = st.order if system.algorithm in ("gauss_seidel", "adaptive") else None
        wiring = build_wiring(fmus, system.connections, order)
        rec = _recorder(system, fmus)
        if system.algorithm == "strong":
            info = run_strong(StrongSystem(fmus, wiring), rec, t0, t1,
                              st.output_interval or st.step, st.method, st.solver_rtol,
                              st.solver_atol, bar)
        else:
            coupler = Coupler(fmus, wiring, t0, st.extrapolation, st.exchange == "consistent")
            flat = flat_coupler.usable(coupler) and not st.power_bonds
            if system.algorithm == "adaptive" and flat:
                fc = flat_coupler.FlatCoupler(coupler, st.base)
                try:
                    info = _adaptive_flat(system, fmus, fc, rec, bar, local, wall0, on_recorded)
                finally:
                    fc.free_states()
            elif system.algorithm == "adaptive":
                info = run_adaptive(coupler, rec, t1, st, _STEPPERS[st.base], bar)
            elif flat:
                info = flat_coupler.run_flat_fixed(
                    flat_coupler.FlatCoupler(coupler, system.algorithm), rec, t1, st.step, bar)
            else:
                info = run_fixed(coupler, rec, t1, st.step, _STEPPERS[system.algorithm],
                                 st.power_bonds, bar)
    finally:
        bar.close()
        for f in fmus.values():
            f.close()
    t, signals = rec.arrays()
    if on_recorded is not None and "local_certificate" not in info:
        on_recorded(t, signals)
    extra = {k: v for k, v in info.items() if k not in ("macro_steps", "rejected_steps",
                                                         "step_sizes", "error_estimates",
                                                         "energy_residual")}
    return Result(time=t, signals=signals, algorithm=system.algorithm,
                  macro_steps=info["macro_steps"], wall_time=_time.perf_counter() - wall0,
                  rejected_steps=info.get("rejected_steps", 0),
                  step_sizes=info.get("step_sizes", t[1:] - t[:-1]),
                  error_estimates=info.get("error_estimates", t[:0]),
                  energy_residual=info.get("energy_residual", {}),
                  info={**extra, **rec.stop_info(float(t[-1]))})
