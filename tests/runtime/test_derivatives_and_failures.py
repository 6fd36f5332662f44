"""Directional and output derivatives against finite differences; failures are clean errors."""

from __future__ import annotations

import ctypes
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.logging import addLoggerProxy
from fmu_driver import get_real, open_fmu, vrs

STATES = ["phi1", "w1", "phi2", "w2", "phi3", "w3"]
UNKNOWNS = [f"der({s})" for s in STATES] + ["contact.tau", "J3.phi", "J3.w"]


def _me_in_contact(path: Path, version: int):
    """ME instance in continuous-time mode at a state where the contact is closed."""
    fmu = open_fmu(path, version, cs=False)
    x = np.array([0.02, 1.5, 0.0102, 2.0, 0.0001, -0.5])  # d = 1e-4 > 0
    fmu.enterContinuousTimeMode()
    fmu.setContinuousStates(x.ctypes.data_as(fmpy.fmi2.POINTER(fmpy.fmi2.fmi2Real)), 6)
    fmu.enterEventMode()
    while (fmu.newDiscreteStates() if version == 2 else fmu.updateDiscreteStates())[0]:
        pass
    fmu.enterContinuousTimeMode()
    return fmu, x


def test_directional_derivatives_equal_finite_differences(fmu_any: tuple[int, Path]) -> None:
    version, path = fmu_any
    refs = vrs(path)
    fmu, x0 = _me_in_contact(path, version)
    unknowns = [refs[n] for n in UNKNOWNS]
    assert get_real(fmu, [refs["contact.tau"]])[0] > 0  # the contact terms are exercised
    for known in STATES + ["tau_in"]:
        vr = refs[known]
        jvp = np.array(fmu.getDirectionalDerivative(unknowns, [vr], [1.0]))
        base = get_real(fmu, [vr])[0]
        eps = 1e-6 * max(1.0, abs(base))
        vals = []
        for sign in (1, -1):
            if known == "tau_in":
                (fmu.setReal if version == 2 else fmu.setFloat64)([vr], [base + sign * eps])
            else:
                x = x0.copy()
                x[STATES.index(known)] += sign * eps
                fmu.setContinuousStates(x.ctypes.data_as(fmpy.fmi2.POINTER(fmpy.fmi2.fmi2Real)), 6)
            vals.append(np.array(get_real(fmu, unknowns)))
        if known == "tau_in":
            (fmu.setReal if version == 2 else fmu.setFloat64)([vr], [base])
        fd = (vals[0] - vals[1]) / (2 * eps)
        scale = np.maximum(1.0, np.abs(fd))
        assert np.all(np.abs(jvp - fd) <= 1e-6 * scale), (known, jvp, fd)
        fmu.setContinuousStates(x0.ctypes.data_as(fmpy.fmi2.POINTER(fmpy.fmi2.fmi2Real)), 6)


def test_output_derivatives_fmi2(fmu2: Path) -> None:
    refs = vrs(fmu2)
    fmu = open_fmu(fmu2, 2, cs=True)
    for i in range(420):  # into the first contact
        fmu.doStep(i * 1e-5, 1e-5)
    out = [refs["J3.phi"], refs["J3.w"], refs["contact.tau"]]
    dy = fmu.getRealOutputDerivatives(out, [1, 1, 1])
    w3, dw3 = get_real(fmu, [refs["w3"], refs["der(w3)"]])
    assert dy[0] == w3 and dy[1] == pytest.approx(dw3, rel=1e-14, abs=1e-12)
    # d(tau)/dt by finite differences of the trajectory
    state = fmu.getFMUstate()
    t, h = 420 * 1e-5, 1e-8
    tau0 = get_real(fmu, [refs["contact.tau"]])[0]
    fmu.doStep(t, h)
    tau1 = get_real(fmu, [refs["contact.tau"]])[0]
    fmu.setFMUstate(state)
    assert tau0 > 0
    assert dy[2] == pytest.approx((tau1 - tau0) / h, rel=1e-4)


# fmpy's CVode right-hand side callback raises inside ctypes before CVode reports the failure
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
@pytest.mark.parametrize("fail_kind", [1, 2], ids=["nan", "error_code"])
def test_model_failure_is_a_clean_error(fmu_any: tuple[int, Path], fmi_type: str,
                                        fail_kind: int, capsys: pytest.CaptureFixture) -> None:
    with pytest.raises((FMICallException, RuntimeError)):
        fmpy.simulate_fmu(str(fmu_any[1]), fmi_type=fmi_type, stop_time=0.01,
                          start_values={"fail_kind": fail_kind, "t_fail": 0.002})
    log = capsys.readouterr().out
    assert "t=0.00" in log, log  # the message says when it failed
    assert ("NaN" in log or "nan" in log) if fail_kind == 1 else "failed" in log


def test_cs_failure_reports_last_successful_time(fmu2: Path) -> None:
    fmu = open_fmu(fmu2, 2, cs=True, start={"t_fail": 0.00123})
    fmu.setInteger([vrs(fmu2)["fail_kind"]], [2])
    with pytest.raises(FMICallException):
        for i in range(100):
            fmu.doStep(i * 1e-4, 1e-4)
    last = fmu.getRealStatus(fmpy.fmi2.fmi2LastSuccessfulTime)
    assert 0.0012 <= last <= 0.00123


_RECEIVED: list[tuple[int | None, bytes, int, bytes, bytes]] = []
# module level: fmpy's logger proxy keeps a process-global pointer to the last registered logger
_RECORDING_LOGGER = fmi2CallbackLoggerTYPE(
    lambda env, name, status, category, message: _RECEIVED.append(
        (env, name, status, category, message)))


def test_fmi2_error_message_reaches_the_instance_logger(fmu2: Path, tmp_path: Path) -> None:
    """The logger gets the componentEnvironment given at instantiation (so an importer with one
    logger for many instances can tell them apart) and the formatted message text."""
    md = read_model_description(str(fmu2))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu2), unzipdir=str(tmp_path)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="inst-A")
    cb = fmi2CallbackFunctions()
    cb.logger = _RECORDING_LOGGER
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    cb.componentEnvironment = ctypes.c_void_p(0xC0FFEE)
    addLoggerProxy(ctypes.byref(cb))  # formats the variadic message, as for any fmpy FMU
    _RECEIVED.clear()
    fmu.instantiate(callbacks=cb, loggingOn=False)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    with pytest.raises(FMICallException):
        fmu.setReal([vrs(fmu2)["der(w1)"]], [1.0])
    assert _RECEIVED == [(0xC0FFEE, b"inst-A", 3, b"logStatusError",
                          f"variable vr {vrs(fmu2)['der(w1)']} cannot be set".encode())]
    fmu.freeInstance()
