"""Recording a standalone FMI 2 Co-Simulation FMU at a fixed output interval, without fmpy's
per-step Python.

`fmpy.simulate_fmu` spends about 13 us of Python per communication step (argument conversion,
logging wrappers, a tuple per recorded row): at the 4 us output interval the diagnosis and the
calibration need (the 20 kHz Bessel filter of the measurement chain is applied to the simulated
signal before it is sampled), that is 3.4 s per simulated second, nearly all of it overhead.
Here the same FMI calls go through the raw ctypes function pointers into a preallocated block.

The call sequence and the time arithmetic are fmpy's (simulateCS for FMI 2 without inputs:
setupExperiment, start values in the same two passes, communication points start + (n + 1) *
interval with math.isclose, the last step clipped to the stop time), so the results are bit for
bit those of `fmpy.simulate_fmu` (tested) - only faster.

The loop itself runs in C (cs_recording.c, compiled with gcc on first use, `clib.py`):
as one foreign call it releases the GIL once per run, so runs in threads overlap; a loop of
two ctypes calls per step hands the GIL over a million times per simulated second, and two
threads then ran slower than one. Without gcc the same loop runs in Python (identical results,
tested).
"""

from __future__ import annotations

import ctypes
import math
import os
import threading
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import clib


class RecordingError(RuntimeError):
    """An FMI call failed; names the FMU, the call and the simulation time."""


@dataclass(frozen=True)
class StopAt:
    """End the run `margin_s` after output `name` first reaches `level` (e.g. a rig that stops
    the tool at a preload), as fmpy's step_finished would: the row at that time is the last."""

    name: str
    level: float
    margin_s: float = 0.0


def record_cs(unpacked: str, model_description, *, stop_time: float, output_interval: float,  # noqa: ANN001
              outputs: Sequence[str], start_values: Mapping[str, object] | None = None,
              stop_at: StopAt | None = None, use_c: bool = True) -> dict[str, np.ndarray]:
    """Simulate the extracted FMU `unpacked` (fmpy.extract) from 0 to `stop_time`; returns
    {"time": ..., output: ...} sampled after every communication step (and at t = 0).
    `use_c=False`: the Python loop (the reference; also used when gcc is missing)."""
    from fmpy import instantiate_fmu
    from fmpy.simulation import (
        apply_start_values,
        settable_in_initialization_mode,
        settable_in_instantiated,
    )

    md = model_description
    if md.fmiVersion != "2.0" or md.coSimulation is None:
        raise RecordingError(f"{md.modelName}: record_cs needs an FMI 2 Co-Simulation FMU")
    var = {v.name: v for v in md.modelVariables}
    missing = [o for o in outputs if o not in var]
    if missing:
        raise RecordingError(f"{md.modelName}: no variable(s) {missing}")
    if stop_at is not None and stop_at.name not in outputs:
        raise RecordingError(f"{md.modelName}: stop_at.name {stop_at.name!r} must be among the outputs")
    with loading():
        fmu = instantiate_fmu(unpacked, md, fmi_type="CoSimulation")
    try:
        start = dict(start_values or {})
        fmu.setupExperiment(tolerance=None, startTime=0.0, stopTime=stop_time)
        start = apply_start_values(fmu, md, start, settable=settable_in_instantiated)
        fmu.enterInitializationMode()
        start = apply_start_values(fmu, md, start, settable=settable_in_initialization_mode)
        fmu.exitInitializationMode()
        if start:  # as fmpy's validate: a misspelt parameter must not be dropped silently
            raise RecordingError(f"{md.modelName}: the start values for {sorted(start)} could not be "
                                 "set (no such variable, or not settable)")
        return _loop(fmu, md, [var[o].valueReference for o in outputs], list(outputs),
                     float(stop_time), float(output_interval), stop_at, use_c)
    finally:
        try:
            fmu.terminate()
        except Exception:  # noqa: BLE001 - a failed instance may refuse terminate; free it anyway
            pass
        fmu.freeInstance()


_EXTRACTED: dict[str, tuple[str, object]] = {}
_EXTRACT_LOCK = threading.Lock()


def extracted(fmu: Path | str) -> tuple[str, object]:
    """(unzipped folder, model description) of an FMU file, unzipped once per process and
    version of the file (fmpy.simulate_fmu unzips on every call)."""
    import fmpy

    key = f"{fmu}:{os.path.getmtime(fmu)}"
    with _EXTRACT_LOCK:
        if key not in _EXTRACTED:
            _EXTRACTED[key] = (fmpy.extract(str(fmu)), fmpy.read_model_description(str(fmu)))
        return _EXTRACTED[key]


_SOURCE = Path(__file__).with_name("cs_recording.c")
# fmpy loads a shared library by chdir to its folder and back: two threads loading at once can
# leave the process in the FMU's temporary binaries folder (a diagnosis then wrote its report
# there), or find the working directory gone once another run removed that folder; loads are
# serialised and the working directory restored
_LOAD_LOCK = threading.Lock()


@contextmanager
def loading() -> Iterator[None]:
    """Around every fmpy FMU instantiation in the process (this module's and the master's)."""
    with _LOAD_LOCK:
        cwd = os.getcwd()
        try:
            yield
        finally:
            os.chdir(cwd)


def c_loop() -> object | None:
    """The compiled cs_record function, None without gcc."""
    lib = clib.load(_SOURCE)
    if lib is None:
        return None
    vp = ctypes.c_void_p
    fn = lib.cs_record
    fn.restype = ctypes.c_int
    fn.argtypes = [vp, vp, vp, vp, ctypes.c_size_t, ctypes.c_double, ctypes.c_double, ctypes.c_int,
                   ctypes.c_long, ctypes.c_double, ctypes.c_double, vp, ctypes.c_size_t,
                   ctypes.POINTER(ctypes.c_size_t)]
    return fn


def _loop(fmu, md, vrs: list[int], names: list[str], stop_time: float, h: float,  # noqa: ANN001
          stop_at: StopAt | None, use_c: bool = True) -> dict[str, np.ndarray]:
    vp, cd = ctypes.c_void_p, ctypes.c_double
    p_step = ctypes.cast(fmu.dll.fmi2DoStep, vp).value
    p_get = ctypes.cast(fmu.dll.fmi2GetReal, vp).value
    comp = fmu.component
    n = len(vrs)
    vr_arr = (ctypes.c_uint * max(1, n))(*vrs)
    vr = ctypes.addressof(vr_arr)
    rows = int(math.ceil(stop_time / h)) + 2
    out = np.empty((rows, n + 1))
    base, stride = out.ctypes.data + 8, 8 * (n + 1)
    variable_step = bool(md.coSimulation.canHandleVariableCommunicationStepSize)
    k_stop = names.index(stop_at.name) + 1 if stop_at is not None else 0
    get_real = ctypes.CFUNCTYPE(ctypes.c_int, vp, vp, ctypes.c_size_t, vp)(p_get)
    if get_real(comp, vr, n, base) > 1:
        raise RecordingError(f"{md.modelName}: fmi2GetReal failed at t = 0")
    out[0, 0] = 0.0
    fn = c_loop() if use_c else None
    if fn is not None:
        used = ctypes.c_size_t(0)
        rc = fn(comp, p_step, p_get, vr, n, h, stop_time, int(variable_step), k_stop,
                stop_at.level if stop_at else 0.0, stop_at.margin_s if stop_at else 0.0,
                out.ctypes.data, rows, ctypes.byref(used))
        i = int(used.value) - 1
        if rc > 0:
            raise RecordingError(f"{md.modelName}: fmi2DoStep returned status {rc - 1} "
                                 f"at t = {out[i, 0]:.9g}")
        if rc < 0:
            raise RecordingError(f"{md.modelName}: fmi2GetReal failed at t = {out[i, 0]:.9g}")
    else:
        i = _python_loop(comp, ctypes.CFUNCTYPE(ctypes.c_int, vp, cd, cd, ctypes.c_int)(p_step), get_real,
                         vr, n, out, base, stride, stop_time, h, variable_step, k_stop, stop_at, md.modelName)
    block = out[: i + 1]
    return {"time": block[:, 0].copy(), **{nm: block[:, j + 1].copy() for j, nm in enumerate(names)}}


def _python_loop(comp, do_step, get_real, vr: int, n: int, out: np.ndarray, base: int,  # noqa: ANN001
                 stride: int, stop_time: float, h: float, variable_step: bool, k_stop: int,
                 stop_at: StopAt | None, model: str) -> int:
    """The reference loop (fmpy's arithmetic); cs_recording.c is its translation."""
    isclose = math.isclose
    reached = math.inf
    time, steps, i = 0.0, 0, 0
    while True:
        if time > stop_time or isclose(time, stop_time):
            break
        regular = (steps + 1) * h
        point = regular
        if point > stop_time and not isclose(point, stop_time):
            if not variable_step:
                break
            point = stop_time
        if i + 1 >= out.shape[0]:
            break
        status = do_step(comp, time, point - time, 1)
        if status > 1:
            raise RecordingError(f"{model}: fmi2DoStep returned status {status} at t = {time:.9g}")
        time = point
        i += 1
        if get_real(comp, vr, n, base + i * stride) > 1:
            raise RecordingError(f"{model}: fmi2GetReal failed at t = {time:.9g}")
        out[i, 0] = time
        if isclose(time, regular):
            steps += 1
        if stop_at is not None:
            if reached == math.inf and out[i, k_stop] >= stop_at.level:
                reached = time
            if time >= reached + stop_at.margin_s:
                break
    return i
