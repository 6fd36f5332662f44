"""Loading one FMU through fmpy (FMI 2 or 3, Co-Simulation or Model Exchange interface), with
what every slave needs: variables by name, parameters, logging captured for error messages,
FMU state, and FMI errors turned into CoSimulationError naming the FMU, time and variable."""

from __future__ import annotations

import ctypes
import itertools
import math
import re
import weakref
from collections import deque
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
from fmpy import read_model_description

from ..cs_recording import extracted, loading
from .errors import CoSimulationError

_DOUBLE_P = ctypes.POINTER(ctypes.c_double)

# fmpy's FMI 2 logger proxy (fmpy.logging.addLoggerProxy) keeps ONE process-global pointer to the
# Python logger of the last struct registered with it and sends every FMI 2 FMU's messages there.
# So there is one logger for the whole process, alive as long as the process, that dispatches on
# componentEnvironment (the runtime passes back the one given at instantiation). A per-instance
# logger would receive other instances' messages and, once collected, leave the global dangling:
# the next FMI 2 error of any FMU in the process then segfaults (issue #2).
_FMI2_INSTANCES: dict[int, weakref.ReferenceType] = {}
_FMI2_KEYS = itertools.count(1)


def _fmi2_log(env: Any, inst: bytes, status: int, category: bytes, message: bytes) -> None:
    ref = _FMI2_INSTANCES.get(env or 0)
    owner = ref() if ref is not None else None
    if owner is None:  # an FMU instantiated with fmpy's default callbacks
        from fmpy.fmi1 import printLogMessage
        printLogMessage(env, inst, status, category, message)
    else:
        owner._log_message(status, category, message)


_FMI2_LOGGER: Any = None


def _fmi2_logger() -> Any:
    global _FMI2_LOGGER
    if _FMI2_LOGGER is None:
        from fmpy.fmi2 import fmi2CallbackLoggerTYPE
        _FMI2_LOGGER = fmi2CallbackLoggerTYPE(_fmi2_log)
    return _FMI2_LOGGER


class VrBuffer:
    """Value references and a value buffer allocated once: fmpy's getReal/setReal build ctypes
    arrays on every call, which costs more than the FMU's own work for small models."""

    def __init__(self, vrs: Sequence[int]) -> None:
        self.n = len(vrs)
        self.vr = (ctypes.c_uint32 * max(1, self.n))(*vrs)
        self.values = np.zeros(max(1, self.n))
        self.ptr = self.values.ctypes.data_as(_DOUBLE_P)


def array_ptr(a: np.ndarray) -> Any:
    return a.ctypes.data_as(_DOUBLE_P)


class FmuBase:
    """One FMU instance. `interface` is 'cs' or 'me'."""

    def __init__(self, name: str, path: Path, interface: str, parameters: dict[str, float],
                 start_time: float, stop_time: float, tolerance: float | None = None) -> None:
        self.name = name
        self.path = Path(path)
        self.interface = interface
        self.time = start_time
        self._log: deque[str] = deque(maxlen=20)
        if not self.path.is_file():
            raise CoSimulationError(name, None, f"FMU file not found: {self.path}")
        try:
            self.md = read_model_description(str(self.path))
        except Exception as e:
            raise CoSimulationError(name, None, f"cannot read {self.path}: {e}") from e
        self.fmi3 = self.md.fmiVersion.startswith("3")
        iface = self.md.coSimulation if interface == "cs" else self.md.modelExchange
        if iface is None:
            raise CoSimulationError(name, None, f"{self.path.name} has no "
                                    f"{'Co-Simulation' if interface == 'cs' else 'Model Exchange'}"
                                    " interface")
        self.iface = iface
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.inputs = [v.name for v in self.md.modelVariables if v.causality == "input"]
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output"]
        self._by_vr = {v.valueReference: v.name for v in self.md.modelVariables}
        self._states = [d.variable.name for d in self.md.derivatives] if self.md.derivatives \
            else []
        self.feedthrough = self._feedthrough()
        self._unzipdir = extracted(self.path)[0]  # once per process: runs may be many, in threads
        self.fmu = self._instantiate()
        self._in = VrBuffer([self.vr(n) for n in self.inputs])
        self._out = VrBuffer([self.vr(n) for n in self.outputs])
        self._initialize(parameters, start_time, stop_time, tolerance)

    # ---- variables ---------------------------------------------------------------------------
    def vr(self, var: str) -> int:
        try:
            return self.variables[var].valueReference
        except KeyError:
            raise CoSimulationError(self.name, None, f"no variable {var!r} in "
                                    f"{self.path.name}") from None

    def _feedthrough(self) -> dict[str, set[str]]:
        """Output -> inputs it depends on directly. Missing dependency information counts as
        depending on every input, the safe assumption for ordering and loop detection."""
        inputs = set(self.inputs)
        deps: dict[str, set[str]] = {}
        for u in self.md.outputs:
            if u.dependencies is None:
                deps[u.variable.name] = set(inputs)
            else:
                deps[u.variable.name] = {d.name for d in u.dependencies if d.name in inputs}
        return deps

    # ---- errors and logging ------------------------------------------------------------------
    def _variable_in_log(self) -> str | None:
        """Our runtime names the failing quantity by index or value reference in its log."""
        for msg in reversed(self._log):
            m = re.search(r"\(vr (\d+)\)", msg)
            if m and int(m.group(1)) in self._by_vr:
                return self._by_vr[int(m.group(1))]
            m = re.search(r"\boutput (\d+)\b", msg)
            if m and int(m.group(1)) < len(self.outputs):
                return self.outputs[int(m.group(1))]
            m = re.search(r"derivative of state (\d+)", msg)
            if m and int(m.group(1)) < len(self._states):
                return f"der({self._states[int(m.group(1))]})"
        return None

    def fail(self, what: str, exc: BaseException | None = None, variable: str | None = None,
             time: float | None = None) -> CoSimulationError:
        log = [m for m in self._log if "[OK]" not in m]
        detail = f"{what}" + (f": {exc}" if exc is not None else "")
        if log:
            detail += " | FMU log: " + " / ".join(log[-3:])
        var = variable or self._variable_in_log()
        return CoSimulationError(self.name, self.time if time is None else time, detail, var)

    @contextmanager
    def guard(self, what: str) -> Iterator[None]:
        try:
            yield
        except CoSimulationError:
            raise
        except Exception as e:
            raise self.fail(what, e) from e

    def _log_message(self, status: int, category: bytes | None, message: bytes | None) -> None:
        label = ["OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING"][min(int(status), 5)]
        text = message.decode("utf-8", "replace") if message else ""
        self._log.append(f"[{label}] {text}")

    # ---- life cycle --------------------------------------------------------------------------
    def _instantiate(self) -> Any:
        from fmpy.fmi2 import FMU2Model, FMU2Slave
        from fmpy.fmi3 import FMU3Model, FMU3Slave

        cls = {(False, "cs"): FMU2Slave, (False, "me"): FMU2Model,
               (True, "cs"): FMU3Slave, (True, "me"): FMU3Model}[(self.fmi3, self.interface)]
        with loading():  # fmpy loads the library by chdir: one load at a time in the process
            fmu = cls(guid=self.md.guid, unzipDirectory=self._unzipdir,
                      modelIdentifier=self.iface.modelIdentifier, instanceName=self.name)
        with self.guard("instantiate"):
            if self.fmi3:
                def log3(env: Any, status: int, category: bytes, message: bytes) -> None:
                    self._log_message(status, category, message)
                fmu.instantiate(loggingOn=False, logMessage=log3)
            else:
                from fmpy import calloc, free
                from fmpy.fmi2 import (
                    fmi2CallbackAllocateMemoryTYPE,
                    fmi2CallbackFreeMemoryTYPE,
                    fmi2CallbackFunctions,
                )
                from fmpy.logging import addLoggerProxy

                self._fmi2_key = next(_FMI2_KEYS)
                _FMI2_INSTANCES[self._fmi2_key] = weakref.ref(self)
                cb = fmi2CallbackFunctions()
                cb.logger = _fmi2_logger()
                cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
                cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
                cb.componentEnvironment = ctypes.c_void_p(self._fmi2_key)
                addLoggerProxy(ctypes.byref(cb))
                self._callbacks = cb  # the FMU keeps a pointer: keep it alive
                fmu.instantiate(callbacks=cb, loggingOn=False)
        return fmu

    def set_parameters(self, parameters: dict[str, float]) -> None:
        for pname, value in parameters.items():
            var = self.variables.get(pname)
            if var is None:
                raise CoSimulationError(self.name, None, f"no parameter {pname!r} in "
                                        f"{self.path.name}", pname)
            with self.guard(f"setting {pname}"):
                if var.type in ("Real", "Float64", "Float32"):
                    self.set_real([var.valueReference], [float(value)])
                elif var.type == "Boolean":
                    (self.fmu.setBoolean)([var.valueReference], [bool(value)])
                elif self.fmi3:
                    self.fmu.setInt32([var.valueReference], [int(value)])
                else:
                    self.fmu.setInteger([var.valueReference], [int(value)])

    def _initialize(self, parameters: dict[str, float], t0: float, t1: float,
                    tolerance: float | None) -> None:
        with self.guard("initialization"):
            if not self.fmi3:
                self.fmu.setupExperiment(tolerance=tolerance, startTime=t0, stopTime=t1)
            self.set_parameters(parameters)
            if self.fmi3:
                self.fmu.enterInitializationMode(tolerance=tolerance, startTime=t0, stopTime=t1)
            else:
                self.fmu.enterInitializationMode()
            self.fmu.exitInitializationMode()

    def close(self) -> None:
        try:
            self.fmu.terminate()
            self.fmu.freeInstance()
        except Exception:  # noqa: S110 - closing after a failure must not mask it
            pass
        _FMI2_INSTANCES.pop(getattr(self, "_fmi2_key", 0), None)

    # ---- values ------------------------------------------------------------------------------
    def set_real(self, vrs: Sequence[int], values: Sequence[float]) -> None:
        if self.fmi3:
            self.fmu.setFloat64(list(vrs), list(values))
        else:
            self.fmu.setReal(list(vrs), list(values))

    def get_real(self, vrs: Sequence[int]) -> list[float]:
        with self.guard("reading variables"):
            return self.fmu.getFloat64(list(vrs)) if self.fmi3 else self.fmu.getReal(list(vrs))

    # raw ctypes calls with the status checked here: these run several times per macro step
    def _get_buf(self, buf: VrBuffer) -> np.ndarray:
        if buf.n:
            f = self.fmu._functions["fmi3GetFloat64" if self.fmi3 else "fmi2GetReal"]
            args = (buf.n,) if self.fmi3 else ()
            if f(self.fmu.component, buf.vr, buf.n, buf.ptr, *args) > 1:
                raise self.fail("reading variables")
        return buf.values[:buf.n]

    def _set_buf(self, buf: VrBuffer, values: np.ndarray) -> None:
        if buf.n:
            buf.values[:buf.n] = values
            f = self.fmu._functions["fmi3SetFloat64" if self.fmi3 else "fmi2SetReal"]
            args = (buf.n,) if self.fmi3 else ()
            if f(self.fmu.component, buf.vr, buf.n, buf.ptr, *args) > 1:
                raise self.fail("setting inputs")

    def checked(self, names: Sequence[str], values: np.ndarray, what: str) -> np.ndarray:
        if math.isfinite(sum(values.tolist())):  # one NaN/Inf makes the sum non-finite
            return values
        bad = ~np.isfinite(values)
        if np.any(bad):
            k = int(np.argmax(bad))
            raise self.fail(f"{what} {names[k]} is {values[k]}", variable=names[k])
        return values

    def get_outputs(self) -> np.ndarray:
        """All outputs (in `self.outputs` order), checked finite."""
        return self.checked(self.outputs, self._get_buf(self._out).copy(), "output")

    # ---- FMU state ---------------------------------------------------------------------------
    def get_fmu_state(self) -> Any:
        with self.guard("getting the FMU state"):
            return self.fmu.getFMUState() if self.fmi3 else self.fmu.getFMUstate()

    def set_fmu_state(self, state: Any) -> None:
        with self.guard("setting the FMU state"):
            if self.fmi3:
                self.fmu.setFMUState(state)
            else:
                self.fmu.setFMUstate(state)

    def free_fmu_state(self, state: Any) -> None:
        with self.guard("freeing an FMU state"):
            if self.fmi3:
                self.fmu.freeFMUState(state)
            else:
                self.fmu.freeFMUstate(state)
