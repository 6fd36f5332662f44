"""A co-simulation slave: any FMU behind one API (set inputs, do_step, get outputs, get/set
state, input derivatives). Co-Simulation FMUs step with their own solver; Model Exchange FMUs
are stepped by a local scipy solver with state-event location (`integrator`)."""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from .fmu_base import FmuBase, array_ptr
from .integrator import Problem, integrate
from .me_model import MeModel


class Slave(Protocol):
    name: str
    inputs: list[str]
    outputs: list[str]
    feedthrough: dict[str, set[str]]
    time: float

    @property
    def can_extrapolate(self) -> bool: ...
    def set_inputs(self, u: np.ndarray, du: np.ndarray | None = None) -> None: ...
    def do_step(self, t: float, h: float) -> None: ...
    def get_outputs(self) -> np.ndarray: ...
    def get_real(self, vrs: list[int]) -> list[float]: ...
    def vr(self, var: str) -> int: ...
    def get_state(self) -> Any: ...
    def set_state(self, state: Any) -> None: ...
    def free_state(self, state: Any) -> None: ...
    def close(self) -> None: ...


class CsSlave(FmuBase):
    """A Co-Simulation FMU. Input derivatives (order 1) are passed on if the FMU can interpolate
    inputs (FMI 2 `canInterpolateInputs`); FMI 3 has no such call, so inputs are held."""

    def __init__(self, name: str, path: Path, parameters: dict[str, float], start_time: float,
                 stop_time: float) -> None:
        super().__init__(name, path, "cs", parameters, start_time, stop_time)
        self._order = (ctypes.c_int * max(1, len(self.inputs)))(*([1] * len(self.inputs)))
        self._du = np.zeros(max(1, len(self.inputs)))
        self._du_ptr = array_ptr(self._du)
        self._eps = 1e-12

    @property
    def can_extrapolate(self) -> bool:
        return not self.fmi3 and bool(getattr(self.iface, "canInterpolateInputs", False))

    def set_inputs(self, u: np.ndarray, du: np.ndarray | None = None) -> None:
        with self.guard("setting inputs"):
            self._set_buf(self._in, u)
            if du is not None and self.can_extrapolate and self._in.n:
                self._du[:self._in.n] = du
                self.fmu.fmi2SetRealInputDerivatives(self.fmu.component, self._in.vr, self._in.n,
                                                     self._order, self._du_ptr)

    def do_step(self, t: float, h: float) -> None:
        with self.guard(f"doStep(t={t:.9g}, h={h:.3g})"):
            res = self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h,
                                  noSetFMUStatePriorToCurrentPoint=False)
        if self.fmi3 and res is not None and res[1]:
            raise self.fail("the FMU requested to terminate the simulation", time=t + h)
        self.time = t + h

    def get_state(self) -> Any:
        return (self.get_fmu_state(), self.time)

    def set_state(self, state: Any) -> None:
        self.set_fmu_state(state[0])
        self.time = state[1]

    def free_state(self, state: Any) -> None:
        self.free_fmu_state(state[0])


@dataclass
class _MeSnapshot:
    fmu_state: Any
    time: float
    h_last: float
    u0: np.ndarray
    du: np.ndarray
    t_u: float


class MeSlave(MeModel):
    """A Model Exchange FMU stepped by a local solver. Inputs are u0 + du*(t - t_step) inside a
    step, so order-1 extrapolation is always available."""

    def __init__(self, name: str, path: Path, parameters: dict[str, float], start_time: float,
                 stop_time: float, rtol: float = 1e-8, atol: float = 1e-10,
                 method: str = "RK45") -> None:
        super().__init__(name, path, parameters, start_time, stop_time)
        self.rtol, self.atol, self.method = rtol, atol, method
        self._u0 = np.zeros(len(self.inputs))
        self._du = np.zeros(len(self.inputs))
        self._t_u = start_time
        self._h_last = 0.0
        with self.guard("reading nominals"):
            nom = np.ones(self.nx)
            if self.nx:
                f = self.fmu.fmi3GetNominalsOfContinuousStates if self.fmi3 \
                    else self.fmu.fmi2GetNominalsOfContinuousStates
                f(self.fmu.component, array_ptr(nom), self.nx)
        self._atol = atol * np.abs(nom)
        self._problem = Problem(rhs=self._rhs, indicators=self._ind if self.nz else None,
                                on_event=self._event)

    can_extrapolate = True

    def set_inputs(self, u: np.ndarray, du: np.ndarray | None = None) -> None:
        self._u0 = np.array(u, dtype=float)
        self._du = np.zeros(len(self.inputs)) if du is None else np.array(du, dtype=float)
        self._t_u = self.time
        MeModel.set_inputs(self, self._u0)

    def _at(self, t: float, x: np.ndarray) -> None:
        self.set_time(t)
        if self._du.any():
            MeModel.set_inputs(self, self._u0 + self._du * (t - self._t_u))
        self.set_x(x)

    def _rhs(self, t: float, x: np.ndarray) -> np.ndarray:
        self._at(t, x)
        return self.get_dx()

    def _ind(self, t: float, x: np.ndarray) -> np.ndarray:
        self._at(t, x)
        return self.get_z()

    def _event(self, t: float, x: np.ndarray) -> np.ndarray:
        self._at(t, x)
        self.event_iteration()
        return self.get_x()

    def do_step(self, t: float, h: float) -> None:
        x = self.get_x()
        # new inputs may have moved an indicator across zero: settle the modes first; the
        # FMU's relations see the current inputs, so an event iteration is all it takes
        if self.nz:
            self._at(t, x)
            self.event_iteration()
        try:
            out = integrate(self._problem, t, x, t + h, method=self.method, rtol=self.rtol,
                            atol=self._atol[:self.nx] if self.nx else self.atol,
                            first_step=self._h_last or None)
        except FloatingPointError as e:
            raise self.fail(f"local solver: {e}", time=t) from e
        self._h_last = out.h_last
        self._at(t + h, out.y)
        self.time = t + h

    def get_state(self) -> _MeSnapshot:
        return _MeSnapshot(self.get_fmu_state(), self.time, self._h_last, self._u0.copy(),
                           self._du.copy(), self._t_u)

    def set_state(self, state: _MeSnapshot) -> None:
        self.set_fmu_state(state.fmu_state)
        self.time, self._h_last = state.time, state.h_last
        self._u0, self._du = state.u0.copy(), state.du.copy()
        self._t_u = state.t_u

    def free_state(self, state: _MeSnapshot) -> None:
        self.free_fmu_state(state.fmu_state)


def load_slave(name: str, path: Path, kind: str, parameters: dict[str, float], start_time: float,
               stop_time: float, rtol: float = 1e-8, atol: float = 1e-10) -> CsSlave | MeSlave:
    if kind == "me":
        return MeSlave(name, path, parameters, start_time, stop_time, rtol=rtol, atol=atol)
    return CsSlave(name, path, parameters, start_time, stop_time)
