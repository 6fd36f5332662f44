"""The Model Exchange calls of one FMU (FMI 2 or 3) under one API, for the master's own solvers:
Model Exchange slaves and strong coupling."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .fmu_base import FmuBase, array_ptr


class MeModel(FmuBase):
    """An FMU instantiated for Model Exchange, left in continuous-time mode after init."""

    def __init__(self, name: str, path: Path, parameters: dict[str, float], start_time: float,
                 stop_time: float, tolerance: float | None = None) -> None:
        super().__init__(name, path, "me", parameters, start_time, stop_time, tolerance)
        self.nx = int(self.md.numberOfContinuousStates)
        self.nz = int(self.md.numberOfEventIndicators)
        self._x = np.zeros(max(1, self.nx))
        self._dx = np.zeros(max(1, self.nx))
        self._z = np.zeros(max(1, self.nz))
        self._xp, self._dxp, self._zp = (array_ptr(a) for a in (self._x, self._dx, self._z))
        # raw ctypes functions: these calls are the inner loop of every ODE solve, and fmpy's
        # wrappers (argument logging, exceptions) cost more than the model evaluation
        f = self.fmu._functions
        p = "fmi3" if self.fmi3 else "fmi2"
        self._set_time = f[f"{p}SetTime"]
        self._set_x = f[f"{p}SetContinuousStates"]
        self._get_dx = f["fmi3GetContinuousStateDerivatives" if self.fmi3 else "fmi2GetDerivatives"]
        self._get_z = f[f"{p}GetEventIndicators"]
        self._get_x = f[f"{p}GetContinuousStates"]
        self._comp = self.fmu.component
        self._dx_names = [f"der({s})" for s in self._states] or ["der(x)"] * self.nx
        # initialization ends in event mode: settle the modes, then integrate
        self.update_discrete()
        self.enter_continuous()

    def set_time(self, t: float) -> None:
        self.time = t
        if self._set_time(self._comp, t) > 1:
            raise self.fail("setting the time")

    def set_x(self, x: np.ndarray) -> None:
        if self.nx:
            self._x[:self.nx] = x
            if self._set_x(self._comp, self._xp, self.nx) > 1:
                raise self.fail("setting the states")

    def get_x(self) -> np.ndarray:
        if not self.nx:
            return np.zeros(0)
        if self._get_x(self._comp, self._xp, self.nx) > 1:
            raise self.fail("reading the states")
        return self._x[:self.nx].copy()

    def get_dx(self) -> np.ndarray:
        if not self.nx:
            return np.zeros(0)
        if self._get_dx(self._comp, self._dxp, self.nx) > 1:
            raise self.fail("evaluating the derivatives")
        dx = self._dx[:self.nx].copy()
        if not math.isfinite(sum(dx.tolist())):
            self.checked(self._dx_names, dx, "derivative")
        return dx

    def get_z(self) -> np.ndarray:
        if not self.nz:
            return np.zeros(0)
        if self._get_z(self._comp, self._zp, self.nz) > 1:
            raise self.fail("evaluating the event indicators")
        return self._z[:self.nz].copy()

    def set_inputs(self, u: np.ndarray) -> None:
        self._set_buf(self._in, u)

    # ---- events ------------------------------------------------------------------------------
    def enter_event_mode(self) -> None:
        with self.guard("entering event mode"):
            self.fmu.enterEventMode()

    def update_discrete(self) -> bool:
        """One discrete update; True if the FMU asks for another (modes still moving)."""
        with self.guard("event iteration"):
            if self.fmi3:
                need, terminate, *_ = self.fmu.updateDiscreteStates()
            else:
                need, terminate, *_ = self.fmu.newDiscreteStates()
        if terminate:
            raise self.fail("the FMU requested to terminate the simulation")
        return bool(need)

    def enter_continuous(self) -> None:
        with self.guard("entering continuous-time mode"):
            self.fmu.enterContinuousTimeMode()

    def event_iteration(self, max_iter: int = 100) -> None:
        self.enter_event_mode()
        for _ in range(max_iter):
            if not self.update_discrete():
                break
        else:
            raise self.fail(f"event iteration did not converge in {max_iter} iterations")
        self.enter_continuous()
