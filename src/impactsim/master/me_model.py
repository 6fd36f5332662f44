"""The Model Exchange calls of one FMU (FMI 2 or 3) under one API, for the master's own solvers:
Model Exchange slaves and strong coupling."""

from __future__ import annotations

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
        f = self.fmu
        if self.fmi3:
            self._set_time, self._set_x = f.fmi3SetTime, f.fmi3SetContinuousStates
            self._get_dx = f.fmi3GetContinuousStateDerivatives
            self._get_z = f.fmi3GetEventIndicators
            self._get_x = f.fmi3GetContinuousStates
        else:
            self._set_time, self._set_x = f.fmi2SetTime, f.fmi2SetContinuousStates
            self._get_dx, self._get_z = f.fmi2GetDerivatives, f.fmi2GetEventIndicators
            self._get_x = f.fmi2GetContinuousStates
        # initialization ends in event mode: settle the modes, then integrate
        self.update_discrete()
        self.enter_continuous()

    # the calls below are the inner loop of every ODE solve: raw ctypes, no extra checks
    def set_time(self, t: float) -> None:
        self.time = t
        with self.guard("setting the time"):
            self._set_time(self.fmu.component, t)

    def set_x(self, x: np.ndarray) -> None:
        if self.nx:
            self._x[:self.nx] = x
            with self.guard("setting the states"):
                self._set_x(self.fmu.component, self._xp, self.nx)

    def get_x(self) -> np.ndarray:
        if not self.nx:
            return np.zeros(0)
        with self.guard("reading the states"):
            self._get_x(self.fmu.component, self._xp, self.nx)
        return self._x[:self.nx].copy()

    def get_dx(self) -> np.ndarray:
        if not self.nx:
            return np.zeros(0)
        with self.guard("evaluating the derivatives"):
            self._get_dx(self.fmu.component, self._dxp, self.nx)
        return self.checked([f"der({s})" for s in self._states] or ["der(x)"] * self.nx,
                            self._dx[:self.nx].copy(), "derivative")

    def get_z(self) -> np.ndarray:
        if not self.nz:
            return np.zeros(0)
        with self.guard("evaluating the event indicators"):
            self._get_z(self.fmu.component, self._zp, self.nz)
        return self._z[:self.nz].copy()

    def set_inputs(self, u: np.ndarray) -> None:
        with self.guard("setting inputs"):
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
